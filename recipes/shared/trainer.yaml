# What every variant's recipe shares: the Trainer, the CSV logger and the callbacks.
# A recipe names it with `trainer: shared/trainer.yaml` (a path relative to the recipe) and its run
# folder with `run_name` (runs/<run_name>/version_N). Change training-wide settings here, once.
# The progress bar (rich, with the loss) is added by the CLI unless --trainer.enable_progress_bar false.
max_epochs: 100
accelerator: auto  # a GPU when there is one; --trainer.accelerator cpu to force the CPU
devices: 1
deterministic: true
inference_mode: false  # validate/test: the loss terms run the arm's kinematics, which torch's inference mode refuses
log_every_n_steps: 25
logger:
  class_path: lightning.pytorch.loggers.CSVLogger
  init_args:
    save_dir: runs  # name: the recipe's run_name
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
      samples: 10
