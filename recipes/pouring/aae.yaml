# pouring: AAE, uniform prior by an adversarial regulariser, no weak labels: the project's default settings.
# The paper's exact settings are recipes/paper/pouring/aae.yaml; what differs here and why: docs/decisions.md.
#   weaklfd fit --config recipes/pouring/aae.yaml
seed_everything: 0
run_name: pouring-aae  # runs/pouring-aae/version_N
trainer: ../shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  network:
    latent_dim: 8
    image_encoder: keypoints  # paper: five stride-2 convolutions; a spatial softmax reads object positions
    keypoint_norm: true  # paper: none; group-normalised convolutions, so every initialisation finds both cups
    image_code_detached: true  # paper: none; i is learnt from the scene loss alone: where the cups are
    decoder_width: 32  # paper 20 (docs/decisions.md)
    time_features: 6  # Fourier features of time into the decoder (paper: none)
    regularizer:
      class_path: weaklfd.nn.AdversarialUniform
  losses:
    - class_path: weaklfd.losses.Reconstruction  # alpha: the trajectory MSE, summed over 240 x 14 values
      init_args: {weight: 1.0}
    - class_path: weaklfd.losses.LatentRegularization  # beta
      init_args: {unaligned: 3.0, weight: 1.0}
    - class_path: weaklfd.losses.SceneLandmarks  # paper: none; i predicts the segmented object positions
      init_args: {weight: 100.0}
    - class_path: weaklfd.losses.PositionAdversary  # paper: none; c must not predict the object positions
      init_args: {weight: 300.0}
    - class_path: weaklfd.losses.PourTransport  # paper: none; c decoded in another scene, its side and amount axes each from another row, pours into the same-coloured cup with those rows' manner
      init_args: {weight: 1000.0, swap_manner: each, manner_weight: 100.0, upright_weight: 100.0, rows: 4}  # upright at both ends, as every demonstration; 4 of the 8 rows decoded in another scene
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: pouring
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (docs/decisions.md)
