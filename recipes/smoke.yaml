# A tiny fit for tests and a first look: VAE-weak, 2 short epochs.
#   weaklfd fit --config recipes/smoke.yaml
seed_everything: 0
trainer:
  max_epochs: 2
  limit_train_batches: 4
  limit_val_batches: 2
  accelerator: auto
  devices: 1
  deterministic: true
  inference_mode: false  # validate/test: the loss terms run the arm's kinematics, which torch's inference mode refuses
  log_every_n_steps: 1
  enable_progress_bar: false
  logger:
    class_path: lightning.pytorch.loggers.CSVLogger
    init_args:
      save_dir: runs
      name: smoke
  callbacks:
    # best by val loss, and last.ckpt every epoch (a monitored ModelCheckpoint rewrites last.ckpt
    # only when the best improves); both after the label Gaussians are fitted, so they are in the files
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        monitor: val/loss
        mode: min
        save_on_train_epoch_end: true
        filename: "best-{epoch:03d}"
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        filename: last
        save_top_k: 1
        enable_version_counter: false
        save_on_train_epoch_end: true
    - class_path: weaklfd.callbacks.LabelGaussianCallback
      init_args:
        samples: 4
model:
  network:
    regularizer:
      class_path: weaklfd.nn.GaussianKL
  losses:
    - class_path: weaklfd.losses.Reconstruction  # alpha: the trajectory MSE, summed over 240 x 14 values
      init_args: {weight: 1.0}
    - class_path: weaklfd.losses.LatentRegularization  # beta
      init_args: {weight: 0.1}
    - class_path: weaklfd.losses.WeakLabels  # gamma
      init_args: {weight: 10.0}
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
