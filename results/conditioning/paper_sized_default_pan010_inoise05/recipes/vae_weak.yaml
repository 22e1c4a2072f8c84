# Experiment (2026-12-18, session 22): the default recipe (../paper_sized_default_pan010) with noise of std 0.5 x the
# batch's std added to the image code where the decoder reads it (training only). With one demonstration per scene,
# swapping a training demonstration's image code for another scene's turned its reconstruction from hard to soft
# (0.79 -> 0.58 judged hard) and from long to short (0.90 -> 0.61): the decoder takes how a demo was done from i.
#   weaklfd reproduce --task dabbing --out results/conditioning/paper_sized_default_pan010_inoise05 \
#     --recipes results/conditioning/paper_sized_default_pan010_inoise05/recipes --variants vae_weak --seeds 0 1 2 --num 200 \
#     --data weak-label-lfd --jobs 2 --threads 1
seed_everything: 0
run_name: paper_sized_default_pan010_inoise05-vae_weak
trainer: ../../../../recipes/shared/trainer.yaml  # the Trainer and callbacks every recipe shares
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
  image_code_noise: 0.5  # noise on i where the decoder reads it, x the batch's std of i (paper: none)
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
