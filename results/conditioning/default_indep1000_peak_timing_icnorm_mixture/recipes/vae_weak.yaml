# Re-evaluation (2026-12-21, session 30) of default_indep1000_peak_timing_icnorm's checkpoints (seeds 0 1 2) with every sampler, the mixture one
# included: each last.ckpt copied with the demonstration codes its label-Gaussian fit would have kept
#   python results/conditioning/diagnosis/add_demo_codes.py results/conditioning/default_indep1000_peak_timing_icnorm/runs/vae_weak/seed_S/checkpoints/last.ckpt \
#     results/conditioning/default_indep1000_peak_timing_icnorm_mixture/runs/vae_weak/seed_S/checkpoints/last.ckpt --data weak-label-lfd
# (the refitted label Gaussians equal the stored ones: largest difference 0), then
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_icnorm_mixture --recipes results/conditioning/default_indep1000_peak_timing_icnorm_mixture/recipes \
#     --variants vae_weak --seeds 0 1 2 --epochs 100 --num 200 --data weak-label-lfd --jobs 1 --threads 1 --no-train
# No training. The training recipe, as it was:
# Experiment (2026-12-21, session 29): default_indep1000_peak_timing's recipe (the best measured on the realistic build,
# 0.67 (0.11)) with image_code_norm true, whose evaluation statistics are now the code's over the training samples
# (commit "image_code_norm: evaluation statistics..."): before, BatchNorm's moving average put the validation scene
# loss at 0.01-4.9 epoch to epoch. image_code_norm made the scene loss start by epoch 2-4 in every seed (section 13),
# and scene-loss stalls cost seeds scene following (clean seed 2: -0.03). 100 epochs, seeds 0-2.
# Run in session 29 (AVX512, training split bc98a92e), two fits at a time.
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_icnorm --recipes results/conditioning/default_indep1000_peak_timing_icnorm/recipes \
#     --variants vae_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --jobs 1 --threads 1
seed_everything: 0
run_name: default_indep1000_peak_timing_icnorm-vae_weak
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
  image_code_norm: true  # i standardised over the batch, so it cannot shrink; evaluated with its training statistics (paper: none)
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
