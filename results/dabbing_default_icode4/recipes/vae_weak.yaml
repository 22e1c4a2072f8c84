# dabbing, vae_weak: the six-variant study of the project's default recipes AS THEY WERE until 2026-12-18 (session 23),
# with a 4-dimensional image code (recipes/vae_weak.yaml then; this file is a copy with only run_name and the trainer path
# changed). Fitted as results/dabbing_default and moved here when the dabbing defaults took image_code_dim 2.
# The default paper-sized build (SIMULATED, realistic demonstrators, 100 training demonstrations, 5 held-out scenes:
# `weaklfd data build --overwrite` -> weak-label-lfd).
# vae_weak's three runs are results/conditioning/paper_sized_default_pan010's and aae_weak's are
# results/conditioning/paper_sized_default_pan010_noadv's (the same settings; runs/ and eval/ hold copies).
#   weaklfd reproduce --task dabbing --out results/dabbing_default_icode4 --recipes results/dabbing_default_icode4/recipes \
#     --variants vae aae gs gs_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --jobs 2 --threads 1
seed_everything: 0
run_name: dabbing_default-vae_weak
trainer: ../../../recipes/shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  regularizer:
    class_path: weaklfd.nn.GaussianKL
  latent_dim: 8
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
