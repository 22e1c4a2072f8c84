# Experiment (2026-12-17): ../more_scenes (the paper's loss plus the scene parts, 50 training demonstrations
# per label, copies 2) with gamma 100: seeds 1 and 2 first (under gamma 10 their lateral (1) and depth (2) heads
# stayed near chance on their training demonstrations), then seed 0.
#   weaklfd reproduce --task dabbing --out results/conditioning/more_scenes_g100 \
#     --recipes results/conditioning/more_scenes_g100/recipes --variants vae_weak --seeds 0 1 2 --num 200 \
#     --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_g100-vae_weak
trainer: ../../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.GaussianKL
  latent_dim: 8
  alpha: 1.0
  beta: 0.1
  gamma: 100.0  # paper 10: under it one concept head per seed stayed near chance in ../more_scenes (seed 1 lateral, seed 2 depth)
  image_encoder: keypoints
  scene_weight: 100.0
  position_adversary: 300.0
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
