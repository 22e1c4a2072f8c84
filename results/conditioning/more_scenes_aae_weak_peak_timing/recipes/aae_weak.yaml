# Experiment (2026-12-17): ../more_scenes_aae_weak_peak (AAE-weak + the extremes loss) plus the timing loss at weight 10,
# temperature 0.02, the setting that on VAE-weak seed 0 (../more_scenes_wide_g100_peak_timing10_t002) kept `fast` in the
# reconstructions of long presses (lost 0.37 -> 0.22, ../diagnosis/fast_timing.txt). SIMULATED more-scenes build.
#   weaklfd reproduce --task dabbing --out results/conditioning/more_scenes_aae_weak_peak_timing \
#     --recipes results/conditioning/more_scenes_aae_weak_peak_timing/recipes --variants aae_weak --seeds 0 1 2 --num 200 \
#     --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_aae_weak_peak_timing-aae_weak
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
  timing_weight: 10.0  # paper: none; the squared error of each channel's peak and dip times (fractions of T); speed is when the press peaks
  timing_temperature: 0.02
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
