# dabbing: AAE, uniform prior by an adversarial regulariser, no weak labels: the project's default settings
# (since 2026-12-22 with the loss terms of results/dabbing_press10, the best six-variant study on this build).
# The paper's exact settings are recipes/paper/aae.yaml; what differs here and why: README, "What the paper leaves
# unsaid, and what we chose" (measured in results/conditioning/).
#   weaklfd fit --config recipes/aae.yaml
seed_everything: 0
run_name: aae  # runs/aae/version_N
trainer: shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  regularizer:
    class_path: weaklfd.nn.AdversarialUniform
  latent_dim: 8
  image_code_dim: 2  # paper 4: i holds the cube's (u, v) and no more (results/conditioning/README.md, section 11)
  alpha: 1.0
  beta: 1.0  # paper 0.1: with the MSE summed over 240 x 14 values, 0.1 made every nat on c nearly free
  beta_unaligned: 3.0  # the axes tied to no group: a tighter bottleneck, so nothing is duplicated there
  gamma: 0.0  # paper 10 (weak variants): too weak against the summed MSE to put each concept on its axis
  image_encoder: keypoints  # paper: five stride-2 convolutions; a spatial softmax reads object positions
  scene_weight: 100.0  # auxiliary: i predicts the segmented object positions (paper: none; i was constant)
  position_adversary: 0.0  # paper: none; AAE-weak follows the scene only without it (3 seeds, README); VAE and GS keep 300
  decoder_width: 64  # paper 20
  time_features: 6  # Fourier features of time into the decoder (paper: none)
  independence_weight: 1000.0  # paper: none; the concept axes' dependence penalised (normalised HSIC)
  peak_weight: 100.0  # paper: none; the squared error of each channel's max and min over time (the press's peak is the force label)
  timing_weight: 10.0  # paper: none; the squared error of each channel's peak and dip times (fractions of T); speed is when the press peaks
  timing_temperature: 0.02  # the softmax over time that finds those peak times (0.05 did nothing)
  image_code_norm: true  # paper: none; i standardised over the batch, so it cannot shrink; evaluated with its training statistics
  transport_weight: 1000.0  # paper: none; the dab decoded from c in another scene keeps its place relative to the cube
  press_transport_weight: 10.0  # paper: none; the trajectory decoded from c in another scene applies the demonstration's own force
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
