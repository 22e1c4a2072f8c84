# dabbing: GS, Gaussian + Gumbel-Softmax categorical per group, no weak labels (paper: Hristov & Ramamoorthy 2021, appendix "Architecture Details")
# Paper settings: 100 epochs, batch 8, Adam lr 1e-3 betas (0.9, 0.999), |c| = 8, alpha 1, beta 0.1, gamma 0.0.
# The paper's loss, weights and architecture exactly, kept for comparison; recipes/gs.yaml is the project's default.
#   weaklfd fit --config recipes/paper/gs.yaml
seed_everything: 0
run_name: paper-gs  # runs/paper-gs/version_N
trainer: ../shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  network:
    latent_dim: 8
    regularizer:
      class_path: weaklfd.nn.GumbelSoftmaxGroups
      init_args: {label_logits: false}
  losses:
    - class_path: weaklfd.losses.Reconstruction  # alpha
      init_args: {weight: 1.0}
    - class_path: weaklfd.losses.LatentRegularization  # beta
      init_args: {weight: 0.1}
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
