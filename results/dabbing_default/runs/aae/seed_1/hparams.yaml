_instantiator: lightning.pytorch.cli.instantiate_module
alpha: 1.0
batch_size: 8
beta: 1.0
beta_unaligned: 3.0
betas:
- 0.9
- 0.999
build_seed: 0
copies: 10
decoder_width: 64
discriminator_lr: 0.001
effort_weight: 1.0
eps: 1.0e-08
gamma: 0.0
group_axes:
- 0
- 1
- 2
- 3
- 4
group_sizes:
- 2
- 2
- 2
- 2
- 2
image_code_dim: 2
image_code_noise: 0.0
image_encoder: keypoints
latent_dim: 8
lr: 0.001
max_shift: 20
noise_seed: 1
noise_std: 0.01
num_workers: 0
pan_rotation: 0.1
path: weak-label-lfd
peak_weight: 0.0
position_adversary: 0.0
regularizer:
  class_path: weaklfd.nn.AdversarialUniform
  init_args:
    hidden:
    - 64
    - 64
    high: 1.0
    low: -1.0
scene_weight: 100.0
seed: 0
task: dabbing
time_features: 6
timing_temperature: 0.02
timing_weight: 0.0
trajectory_code_dim: 32
trajectory_shape: !!python/tuple
- 240
- 14
val_fraction: 0.1
weight_decay: 0.0
