# Experiment (2026-12-17): ../more_scenes_wide_g100_peak (the best recipe + the extremes loss) plus the timing loss
# (timing_weight 10, temperature 0.01): the extremes term matches each channel's peak height, not when it peaks, and
# the speed label is when the press peaks; the peak runs reconstructed fast demos fast only 0.73-0.79 against 0.92 for
# the demos themselves (../diagnosis/effort_groups.txt). Does matching each channel's peak and dip times keep `fast`?
#   weaklfd reproduce --task dabbing --out results/conditioning/more_scenes_wide_g100_peak_timing10_t001 \
#     --recipes results/conditioning/more_scenes_wide_g100_peak_timing10_t001/recipes --variants vae_weak --seeds 0 --num 200 \
#     --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_wide_g100_peak_timing10_t001-vae_weak
trainer: ../../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.GaussianKL
  latent_dim: 8
  alpha: 1.0
  beta: 0.1
  gamma: 100.0  # paper 10: under it seed 1 of ../more_scenes never put lateral on c0 (train/acc left 0.58, right 0.59)
  image_encoder: keypoints
  scene_weight: 100.0
  position_adversary: 300.0
  decoder_width: 64  # paper 20 (it lost `hard` in its reconstructions; the wider one did not cure that, see diagnosis/effort_groups.txt)
  time_features: 6
  peak_weight: 100.0  # paper: none; the squared error of each channel's max and min over time (the press's peak is the force label)
  timing_weight: 10.0  # paper: none; the squared error of each channel's peak and dip times (fractions of T); speed is when the press peaks
  timing_temperature: 0.01  # the sweep beside ../more_scenes_wide_g100_peak_timing10_t002 (weight 10, temperature 0.02)
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
