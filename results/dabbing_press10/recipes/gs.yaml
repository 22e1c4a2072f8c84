# dabbing, GS (Gaussian + Gumbel-Softmax per group), no weak labels: the six-variant study on the best VAE-weak recipe measured on the default build
# (results/conditioning/default_indep1000_peak_timing_icnorm_transport1000b_press10, "press10", sections 16-17 of
# results/conditioning/README.md). SIMULATED data: the default paper-sized build (`weaklfd data build`, realistic
# demonstrators, training split sha256 bc98a92e on this AVX512 machine). Every variant has press10's settings; only the
# regulariser, gamma (300 with weak labels, 0 without) and, for the AAEs, the position adversary (0, as in recipes/) differ.
# Started 2026-12-21, session 31; 100 epochs, seeds 0 1 2, two one-thread fits at a time:
#   weaklfd reproduce --task dabbing --out results/dabbing_press10 --recipes results/dabbing_press10/recipes \
#     --variants vae vae_weak aae aae_weak gs gs_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --jobs 2 --threads 1
# (README.md here says which runs are copies.)
seed_everything: 0
run_name: dabbing_press10-gs
trainer: ../../../recipes/shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  regularizer:
    class_path: weaklfd.nn.GumbelSoftmaxGroups
  latent_dim: 8
  image_code_dim: 2  # paper 4: i holds the cube's (u, v) and no more (results/conditioning/README.md, section 11)
  alpha: 1.0
  beta: 1.0  # paper 0.1: with the MSE summed over 240 x 14 values, 0.1 made every nat on c nearly free
  beta_unaligned: 3.0  # the axes tied to no group: a tighter bottleneck, so nothing is duplicated there
  gamma: 0.0  # no weak labels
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
  transport_weight: 1000.0  # the dab decoded from c in another scene keeps its place relative to the cube (paper: none)
  press_transport_weight: 10.0  # the trajectory decoded from c in another scene applies the demonstration's own force (paper: none)
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
