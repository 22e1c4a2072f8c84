# lightning.pytorch==2.6.6
seed_everything: 2
trainer:
  accelerator: auto
  strategy: auto
  devices: 1
  num_nodes: 1
  precision: null
  logger:
    class_path: lightning.pytorch.loggers.CSVLogger
    init_args:
      save_dir: /tmp/s49/runs/r4_s2
      name: pouring-vae_weak
      version: v
      prefix: ''
      flush_logs_every_n_steps: 100
  callbacks:
  - class_path: lightning.pytorch.callbacks.ModelCheckpoint
    init_args:
      dirpath: null
      filename: best-{epoch:03d}
      monitor: val/loss
      verbose: false
      save_last: null
      save_top_k: 1
      save_on_exception: false
      save_weights_only: false
      mode: min
      auto_insert_metric_name: true
      every_n_train_steps: null
      train_time_interval: null
      every_n_epochs: null
      save_on_train_epoch_end: true
      enable_version_counter: true
  - class_path: lightning.pytorch.callbacks.ModelCheckpoint
    init_args:
      dirpath: null
      filename: last
      monitor: null
      verbose: false
      save_last: null
      save_top_k: 1
      save_on_exception: false
      save_weights_only: false
      mode: min
      auto_insert_metric_name: true
      every_n_train_steps: null
      train_time_interval: null
      every_n_epochs: null
      save_on_train_epoch_end: true
      enable_version_counter: false
  - class_path: weaklfd.callbacks.LabelGaussianCallback
    init_args:
      samples: 10
      ridge: 0.001
      batch_size: 64
      seed: 0
  fast_dev_run: false
  max_epochs: 100
  min_epochs: null
  max_steps: -1
  min_steps: null
  max_time: null
  limit_train_batches: null
  limit_val_batches: null
  limit_test_batches: null
  limit_predict_batches: null
  overfit_batches: 0.0
  val_check_interval: null
  check_val_every_n_epoch: 1
  num_sanity_val_steps: null
  log_every_n_steps: 25
  enable_checkpointing: null
  enable_progress_bar: false
  enable_model_summary: null
  accumulate_grad_batches: 1
  gradient_clip_val: null
  gradient_clip_algorithm: null
  deterministic: true
  benchmark: null
  inference_mode: false
  use_distributed_sampler: true
  profiler: null
  detect_anomaly: false
  barebones: false
  plugins: null
  sync_batchnorm: false
  reload_dataloaders_every_n_epochs: 0
  default_root_dir: null
  enable_autolog_hparams: true
  model_registry: null
model:
  network:
    latent_dim: 8
    image_code_dim: 4
    trajectory_code_dim: 32
    image_encoder: keypoints
    image_code_norm: false
    image_code_detached: true
    keypoint_norm: true
    keypoint_pool: 1
    decoder_width: 32
    time_features: 6
    regularizer:
      class_path: weaklfd.nn.GaussianKL
  losses:
  - class_path: weaklfd.losses.Reconstruction
    init_args:
      weight: 1.0
  - class_path: weaklfd.losses.LatentRegularization
    init_args:
      unaligned: 3.0
      weight: 1.0
  - class_path: weaklfd.losses.WeakLabels
    init_args:
      weight: 300.0
  - class_path: weaklfd.losses.SceneLandmarks
    init_args:
      weight: 100.0
  - class_path: weaklfd.losses.PositionAdversary
    init_args:
      weight: 300.0
  - class_path: weaklfd.losses.PourTransport
    init_args:
      weight: 1000.0
      swap_manner: each
      manner_weight: 100.0
      upright_weight: 100.0
      rows: 4
  lr: 0.001
  betas:
  - 0.9
  - 0.999
  eps: 1.0e-08
  weight_decay: 0.0
  discriminator_lr: 0.001
  noise_seed: 0
data:
  path: weak-label-lfd
  task: pouring
  batch_size: 8
  copies: 10
  noise_std: 0.01
  max_shift: 20
  val_fraction: 0.1
  seed: 0
  num_workers: 0
  pan_rotation: 0.1
  build_seed: 0
run_name: pouring-vae_weak
ckpt_path: null
weights_only: null
