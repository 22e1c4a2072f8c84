# Re-evaluation (2026-12-21, session 30) of default_indep1000_peak_timing_icnorm_transport1000b_press10's checkpoints (seeds 0 1, and seed 2) with every sampler, the mixture one
# included: each last.ckpt copied with the demonstration codes its label-Gaussian fit would have kept
#   python results/conditioning/diagnosis/add_demo_codes.py results/conditioning/default_indep1000_peak_timing_icnorm_transport1000b_press10/runs/vae_weak/seed_S/checkpoints/last.ckpt \
#     results/conditioning/default_indep1000_peak_timing_icnorm_transport1000b_press10_mixture/runs/vae_weak/seed_S/checkpoints/last.ckpt --data weak-label-lfd
# (the refitted label Gaussians equal the stored ones: largest difference 0), then
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_icnorm_transport1000b_press10_mixture --recipes results/conditioning/default_indep1000_peak_timing_icnorm_transport1000b_press10_mixture/recipes \
#     --variants vae_weak --seeds 0 1 --epochs 100 --num 200 --data weak-label-lfd --jobs 1 --threads 1 --no-train
# No training. Seed 2 (trained in session 30, its checkpoint keeps the codes itself) is a copy of the source study's
# run and evaluation; the summary then ran with --seeds 0 1 2. The training recipe, as it was:
# Experiment (2026-12-21, session 29): default_indep1000_peak_timing_icnorm's recipe (the best recipe with image_code_norm)
# with transport_weight 1000 (the dab moved with the cube, second form) and press_transport_weight 10 (new: the trajectory
# decoded from c in another scene must apply the demonstration's own force, solved from its efforts through the PR2 torque
# model), at 100 epochs, seeds 0 and 1 (seed 2 not run, for time). At 30 epochs, seed 0: compositions 0.61 against 0.26
# without the press term (default_indep1000_peak_timing_icnorm_transport1000b_30epochs) and 0.50 at weight 1.
# Run in session 29 (AVX512, training split bc98a92e), two fits at a time (fits 4125 and 4111 s, beside a CI run and tests for ~35 min).
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_icnorm_transport1000b_press10 --recipes results/conditioning/default_indep1000_peak_timing_icnorm_transport1000b_press10/recipes \
#     --variants vae_weak --seeds 0 1 --num 200 --data weak-label-lfd --jobs 1 --threads 1
seed_everything: 0
run_name: default_indep1000_peak_timing_icnorm_transport1000b_press10-vae_weak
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
