# Experiment (2026-12-18, session 23): the default vae_weak recipe (recipes/vae_weak.yaml, image_code_dim 2)
# at 30 epochs, seeds 0-3 (2 and 3 added in session 24): the baseline of the 30-epoch studies of section 12 (default_swap10_30epochs,
# default_shuffle1_30epochs, default_shuffle03_30epochs), which add one term each to this recipe.
#   weaklfd reproduce --task dabbing --out results/conditioning/default_30epochs --recipes results/conditioning/default_30epochs/recipes \
#     --variants vae_weak --seeds 0 1 2 3 --epochs 30 --num 200 --data weak-label-lfd --jobs 2 --threads 1
seed_everything: 0
run_name: default_30epochs-vae_weak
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
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
