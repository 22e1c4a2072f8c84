# Experiment (2026-12-19, session 27): the default vae_weak recipe (recipes/vae_weak.yaml, image_code_dim 2) with
# transport_weight 1000, at 30 epochs, seeds 0-2, against default_30epochs: each demonstration's c is decoded in another
# scene of the batch and its dab must keep its place relative to the cube (section 15). lateral_probe showed c holding no
# side at all (5-NN at chance) while the reconstructions had it right: the decoder took the side from the scene.
# The term's second form: the image code detached in the posterior too (default_transport1000_30epochs ran the first).
# Seed 0 ran in session 27 (AVX2 machine, training split sha256 25f2f675), seeds 1 and 2 in session 28 (AVX512, fresh venv,
# training split bc98a92e from the same simulator seed: metrics.json names each; fits 480 and 481 s beside each other).
#   weaklfd reproduce --task dabbing --out results/conditioning/default_transport1000b_30epochs --recipes results/conditioning/default_transport1000b_30epochs/recipes \
#     --variants vae_weak --seeds 0 1 2 --epochs 30 --num 200 --data weak-label-lfd --jobs 1 --threads 1
seed_everything: 0
run_name: default_transport1000b_30epochs-vae_weak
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
  transport_weight: 1000.0  # the dab decoded from c in another scene keeps its place relative to the cube (paper: none)
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
