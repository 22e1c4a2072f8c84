# Re-evaluation (2026-12-21, session 30) of default_indep1000_peak_timing_transport1000's checkpoints (seeds 0 1 2) with every sampler, the mixture one
# included: each last.ckpt copied with the demonstration codes its label-Gaussian fit would have kept
#   python results/conditioning/diagnosis/add_demo_codes.py results/conditioning/default_indep1000_peak_timing_transport1000/runs/vae_weak/seed_S/checkpoints/last.ckpt \
#     results/conditioning/default_indep1000_peak_timing_transport1000_mixture/runs/vae_weak/seed_S/checkpoints/last.ckpt --data weak-label-lfd
# (the refitted label Gaussians equal the stored ones: largest difference 0), then
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_transport1000_mixture --recipes results/conditioning/default_indep1000_peak_timing_transport1000_mixture/recipes \
#     --variants vae_weak --seeds 0 1 2 --epochs 100 --num 200 --data weak-label-lfd --jobs 1 --threads 1 --no-train
# No training. The training recipe, as it was:
# Experiment (2026-12-19, session 27): default_indep1000_peak_timing's recipe (the default with independence_weight 1000,
# peak_weight 100 and timing_weight 10; at 100 epochs it composed best, 0.67 (0.11), but lost the lateral side: `right` 0.62,
# lateral purity 0.68) with transport_weight 1000, at 100 epochs, seeds 0-2: the dab moved with the cube asks c to keep the
# side, which lateral_probe found the decoder taking from the scene instead (section 15).
# Run in session 28 (AVX512 machine, fresh venv, training split sha256 bc98a92e): seeds 0 and 1 beside each other and CI
# (fits 2756 and 2760 s), seed 2 beside the 100-epoch clean-build fits (2164 s).
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_transport1000 --recipes results/conditioning/default_indep1000_peak_timing_transport1000/recipes \
#     --variants vae_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --jobs 1 --threads 1
seed_everything: 0
run_name: default_indep1000_peak_timing_transport1000-vae_weak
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
  transport_weight: 1000.0  # the dab decoded from c in another scene keeps its place relative to the cube (paper: none)
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
