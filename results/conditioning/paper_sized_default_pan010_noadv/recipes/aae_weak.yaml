# Experiment (2026-12-18): ../paper_sized_default_pan010's AAE-weak (the default recipe with data.pan_rotation 0.1) without
# the position adversary (position_adversary 0), as for VAE-weak in vae_weak.yaml here. Seed 0 of AAE-weak with the
# adversary ignored the scene (held-out correlation -0.38). Does it follow the scene, and keep its effort axes, without it?
#   weaklfd reproduce --task dabbing --out results/conditioning/paper_sized_default_pan010_noadv \
#     --recipes results/conditioning/paper_sized_default_pan010_noadv/recipes --variants aae_weak --seeds 0 --num 200 \
#     --data weak-label-lfd --jobs 1 --threads 1
seed_everything: 0
run_name: paper_sized_default_pan010_noadv-aae_weak
trainer: ../../../../recipes/shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  regularizer:
    class_path: weaklfd.nn.AdversarialUniform
  latent_dim: 8
  alpha: 1.0
  beta: 1.0  # paper 0.1: with the MSE summed over 240 x 14 values, 0.1 made every nat on c nearly free
  beta_unaligned: 3.0  # the axes tied to no group: a tighter bottleneck, so nothing is duplicated there
  gamma: 300.0  # paper 10 (weak variants): too weak against the summed MSE to put each concept on its axis
  image_encoder: keypoints  # paper: five stride-2 convolutions; a spatial softmax reads object positions
  scene_weight: 100.0  # auxiliary: i predicts the segmented object positions (paper: none; i was constant)
  position_adversary: 0.0  # the default recipe: 300 (c must not predict the object positions); off in this experiment
  decoder_width: 64  # paper 20
  time_features: 6  # Fourier features of time into the decoder (paper: none)
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; the scene augmentation (rad)
