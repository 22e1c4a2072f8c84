# Experiment (2026-12-17): AAE-weak, the best composer of the six-variant study (../../dabbing_more_scenes/recipes/aae_weak.yaml,
# SIMULATED more-scenes build), plus the extremes loss (peak_weight 100) that raised VAE-weak's `hard` 0.64 -> 0.73
# (../more_scenes_wide_g100_peak). AAE-weak's weakest compositions are the hard ones (hard long fast 0.74 at spread 0.25).
#   weaklfd reproduce --task dabbing --out results/conditioning/more_scenes_aae_weak_peak \
#     --recipes results/conditioning/more_scenes_aae_weak_peak/recipes --variants aae_weak --seeds 0 1 2 --num 200 \
#     --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_aae_weak_peak-aae_weak
trainer: ../../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.AdversarialUniform
  latent_dim: 8
  alpha: 1.0
  beta: 0.1
  gamma: 100.0  # paper 10: under it one concept's heads stayed at chance per seed (results/conditioning/more_scenes)
  image_encoder: keypoints
  scene_weight: 100.0
  position_adversary: 300.0
  decoder_width: 64  # paper 20
  time_features: 6
  peak_weight: 100.0  # paper: none; the squared error of each channel's max and min over time (the press's peak is the force label)
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
