# Experiment (2026-12-17): pouring with the paper's loss and decoder (recipes/paper/pouring/vae_weak.yaml)
# plus the scene parts (keypoint encoder, scene loss, capped position adversary), on a build with 100
# training demonstrations per label (600 scenes, 5x the paper's), copies 2 so an epoch has the same 1200
# samples. Question: does the cup label, at chance for every variant on the paper-sized build, follow the
# scene with the scene parts and more scenes, as dabbing's side did?
#   weaklfd data build --out /work/data-n100-pour --task pouring --demos-per-label 100
#   weaklfd reproduce --task pouring --out results/conditioning/more_scenes_pouring \
#     --recipes results/conditioning/more_scenes_pouring/recipes --variants vae_weak --seeds 0 --num 200 \
#     --data /work/data-n100-pour --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_pouring-vae_weak
trainer: ../../../../../recipes/shared/trainer.yaml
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
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: pouring
  batch_size: 8
  copies: 2
