# Experiment (2026-12-18, session 22): the default gs_weak recipe (recipes/gs_weak.yaml; against ../../dabbing_default_icode4) with a 2-dimensional image
# code (paper: 4). Section 10: the decoder takes part of how a demonstration was done from i (another scene's i turns
# hard and long reconstructions soft and short). The scene loss asks i for the cube's (u, v) only: with 2 dimensions
# i has no room beyond it (an information bottleneck on the scene code).
#   weaklfd reproduce --task dabbing --out results/conditioning/paper_sized_default_pan010_icode2 \
#     --recipes results/conditioning/paper_sized_default_pan010_icode2/recipes --variants aae_weak gs_weak --seeds 0 --num 200 \
#     --data weak-label-lfd --jobs 2 --threads 1
seed_everything: 0
run_name: paper_sized_default_pan010_icode2-gs_weak
trainer: ../../../../recipes/shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  regularizer:
    class_path: weaklfd.nn.GumbelSoftmaxGroups
  latent_dim: 8
  image_code_dim: 2  # paper 4: the cube's (u, v) and no more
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
