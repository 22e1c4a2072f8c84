# dabbing: VAE, Gaussian prior, weak labels: the project's default settings
# The paper's exact settings are recipes/paper/vae_weak.yaml; what differs here and why: docs/decisions.md.
#   weaklfd fit --config recipes/vae_weak.yaml
seed_everything: 0
run_name: vae_weak  # runs/vae_weak/version_N
trainer: shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  network:
    latent_dim: 8
    image_code_dim: 2  # paper 4: i holds the cube's (u, v) and no more
    image_encoder: keypoints  # paper: five stride-2 convolutions; a spatial softmax reads object positions
    keypoint_norm: true  # paper: none; group-normalised convolutions, so every initialisation finds the cube
    keypoint_pool: 2  # paper: none; the keypoints read the scene average-pooled to 64x64, a quarter of the convolutions' cost
    image_code_detached: true  # paper: none; i is learnt from the scene loss alone: where the cube is
    decoder_width: 32  # paper 20; the other dabbing recipes 64 (docs/decisions.md: 32 measured on VAE-weak only)
    time_features: 6  # Fourier features of time into the decoder (paper: none)
    regularizer:
      class_path: weaklfd.nn.GaussianKL
  losses:
    - class_path: weaklfd.losses.Reconstruction  # alpha: the trajectory MSE, summed over 240 x 14 values
      init_args: {weight: 1.0}
    - class_path: weaklfd.losses.LatentRegularization  # beta
      init_args: {unaligned: 3.0, weight: 1.0}
    - class_path: weaklfd.losses.WeakLabels  # gamma
      init_args: {weight: 300.0}
    - class_path: weaklfd.losses.SceneLandmarks  # paper: none; i predicts the segmented object positions
      init_args: {weight: 100.0}
    - class_path: weaklfd.losses.PositionAdversary  # paper: none; c must not predict the object positions
      init_args: {weight: 300.0}
    - class_path: weaklfd.losses.Extremes  # paper: none; each channel's max and min over time (the press's peak is the force label)
      init_args: {weight: 100.0}
    - class_path: weaklfd.losses.Timing  # paper: none; when each channel peaks and dips (speed is when the press peaks)
      init_args: {temperature: 0.02, weight: 10.0}
    - class_path: weaklfd.losses.Independence  # paper: none; the concept axes' dependence (normalised HSIC)
      init_args: {weight: 1000.0}
    - class_path: weaklfd.losses.Transport  # paper: none; c decoded in another scene, its effort axes each from another row, dabs at its own place relative to the cube (half the batch: rows 4)
      init_args: {weight: 1000.0, swap_efforts: each, rows: 4}
    - class_path: weaklfd.losses.PressTransport  # paper: none; ... and presses with each effort axis' row's peak force, held time and peak time
      init_args: {weight: 300.0, swap_efforts: each, rows: 4}
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (docs/decisions.md)
