# Re-evaluation (2026-12-21, session 30) of default_indep1000_peak_timing_clean's checkpoints (seeds 0 1 2) with every sampler, the mixture one
# included: each last.ckpt copied with the demonstration codes its label-Gaussian fit would have kept
#   python results/conditioning/diagnosis/add_demo_codes.py results/conditioning/default_indep1000_peak_timing_clean/runs/vae_weak/seed_S/checkpoints/last.ckpt \
#     results/conditioning/default_indep1000_peak_timing_clean_mixture/runs/vae_weak/seed_S/checkpoints/last.ckpt --data /work/data-clean
# (the refitted label Gaussians equal the stored ones: largest difference 0), then
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_clean_mixture --recipes results/conditioning/default_indep1000_peak_timing_clean_mixture/recipes \
#     --variants vae_weak --seeds 0 1 2 --epochs 100 --num 200 --data /work/data-clean --jobs 1 --threads 1 --no-train
# No training. The training recipe, as it was:
# Experiment (2026-12-21, session 28): default_indep1000_peak_timing's recipe (the default with independence_weight 1000,
# peak_weight 100 and timing_weight 10; the best 100-epoch compositions on the realistic build, 0.67 (0.11)) on the CLEAN
# paper-sized build (demonstrators without the realistic variability, SIMULATED:
# `weaklfd data build --out /work/data-clean --variability clean --task dabbing`), 100 epochs, beside default_clean (the
# default recipe on that build): what the demonstrators' ambiguity costs the best recipe (section 15).
# Run in session 28 (AVX512 machine, fresh venv; clean training split sha256 e2712cdc): fits 1381, 1268 and 935 s, two at a time
# beside the transport studies.
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_clean --recipes results/conditioning/default_indep1000_peak_timing_clean/recipes \
#     --variants vae_weak --seeds 0 1 2 --num 200 --data /work/data-clean --jobs 1 --threads 1
seed_everything: 0
run_name: default_indep1000_peak_timing_clean-vae_weak
trainer: ../../../../recipes/shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  regularizer:
    class_path: weaklfd.nn.GaussianKL
  latent_dim: 8
  image_code_dim: 2  # paper 4: i holds the cube's (u, v) and no more (results/conditioning/README.md, section 11)
  alpha: 1.0
  beta: 1.0  # paper 0.1: with the MSE summed over 240 x 14 values, 0.1 made every nat on c nearly free
  beta_unaligned: 3.0  # the axes tied to no group: a tighter bottleneck, so nothing is duplicated there
  gamma: 300.0  # paper 10 (weak variants): too weak against the summed MSE to put each concept on its axis
  image_encoder: keypoints  # paper: five stride-2 convolutions; a spatial softmax reads object positions
  scene_weight: 100.0  # auxiliary: i predicts the segmented object positions (paper: none; i was constant)
  position_adversary: 300.0  # c must not predict the object positions (paper: none)
  decoder_width: 64  # paper 20
  time_features: 6  # Fourier features of time into the decoder (paper: none)
  independence_weight: 1000.0  # the concept axes' dependence penalised (paper: none)
  peak_weight: 100.0  # paper: none; the squared error of each channel's max and min over time (the press's peak is the force label)
  timing_weight: 10.0  # paper: none; the squared error of each channel's peak and dip times (fractions of T); speed is when the press peaks
  timing_temperature: 0.02
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd  # reproduce --data /work/data-clean replaces it
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
