# dabbing, VAE, weak labels: the six-variant study on the more-scenes build (SIMULATED data, 50 training
# demonstrations per label, 550 in all: `weaklfd data build --out /work/data-n50 --task dabbing --demos-per-label 50`).
# Every variant shares the settings of the best VAE-weak recipe, results/conditioning/more_scenes_wide_g100 (paper loss,
# gamma 100 for the weak variants, keypoint image encoder, scene loss 100, position adversary 300, 64-wide decoder
# with 6 time features, copies 2); only the regulariser and gamma differ between variants. vae_weak's three runs and
# gs_weak's seed 0 are those of more_scenes_wide_g100 and more_scenes_wide_g100_gs (the same recipes), copied here.
#   weaklfd reproduce --task dabbing --out results/dabbing_more_scenes --recipes results/dabbing_more_scenes/recipes \
#     --variants vae vae_weak aae aae_weak gs gs_weak --seeds 0 1 2 --num 200 --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: dabbing_more_scenes-vae_weak
trainer: ../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.GaussianKL
  latent_dim: 8
  alpha: 1.0
  beta: 0.1
  gamma: 100.0  # paper 10: under it one concept's heads stayed at chance per seed (results/conditioning/more_scenes)
  image_encoder: keypoints
  scene_weight: 100.0
  position_adversary: 300.0
  decoder_width: 64  # paper 20
  time_features: 6
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
