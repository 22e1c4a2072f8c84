# Experiment (2026-12-17): ../more_scenes (the paper's loss plus the scene parts, on the build with 50
# training demonstrations per label, copies 2) with the default recipe's decoder: 64 wide, Fourier
# features of time. diagnosis/effort_groups.py found `hard` lost in the 20-wide decoder.
#   weaklfd reproduce --task dabbing --out results/conditioning/more_scenes_wide \
#     --recipes results/conditioning/more_scenes_wide/recipes --variants vae_weak --seeds 0 --num 200 \
#     --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_wide-vae_weak
trainer: ../../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.GaussianKL
  latent_dim: 8
  alpha: 1.0
  beta: 0.1
  gamma: 10.0
  image_encoder: keypoints
  scene_weight: 100.0
  position_adversary: 300.0
  decoder_width: 64  # paper 20 (it lost `hard` in its reconstructions; the wider one did not cure that, see diagnosis/effort_groups.txt)
  time_features: 6
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
