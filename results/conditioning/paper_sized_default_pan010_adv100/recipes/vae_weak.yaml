# Experiment (2026-12-18): ../paper_sized_default_pan010 (the default recipe with data.pan_rotation 0.1) with a third of the
# position adversary (100 instead of 300). Without it (../paper_sized_default_pan010_noadv) the effort axes gained (hard
# 0.58 -> 0.72, duration purity 0.51 -> 0.65) but on 30 fresh scenes the dab stopped following the cube along v (0.94 -> 0.74).
# Is there a weight that keeps both?
#   weaklfd reproduce --task dabbing --out results/conditioning/paper_sized_default_pan010_adv100 \
#     --recipes results/conditioning/paper_sized_default_pan010_adv100/recipes --variants vae_weak --seeds 0 1 --num 200 \
#     --data weak-label-lfd --jobs 1 --threads 1
seed_everything: 0
run_name: paper_sized_default_pan010_adv100-vae_weak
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
  position_adversary: 100.0  # the default recipe: 300 (c must not predict the object positions)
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
