# Re-evaluation (2026-12-21, session 30) of default_transport1000b_icnorm_30epochs_refreshed's checkpoints (seeds 0 1) with every sampler, the mixture one
# included: each last.ckpt copied with the demonstration codes its label-Gaussian fit would have kept
#   python results/conditioning/diagnosis/add_demo_codes.py results/conditioning/default_transport1000b_icnorm_30epochs_refreshed/runs/vae_weak/seed_S/checkpoints/last.ckpt \
#     results/conditioning/default_transport1000b_icnorm_30epochs_refreshed_mixture/runs/vae_weak/seed_S/checkpoints/last.ckpt --data weak-label-lfd
# (the refitted label Gaussians equal the stored ones: largest difference 0), then
#   weaklfd reproduce --task dabbing --out results/conditioning/default_transport1000b_icnorm_30epochs_refreshed_mixture --recipes results/conditioning/default_transport1000b_icnorm_30epochs_refreshed_mixture/recipes \
#     --variants vae_weak --seeds 0 1 --epochs 30 --num 200 --data weak-label-lfd --jobs 1 --threads 1 --no-train
# No training. The training recipe, as it was:
# Re-evaluation (2026-12-21, session 29) of default_transport1000b_icnorm_30epochs' two checkpoints (seeds 0 and 1, trained in
# session 28) after the image_code_norm fix: training never read BatchNorm's moving average, so the weights are what the
# fixed code reaches; the code's evaluation statistics and the label Gaussians were recomputed as the fixed code does at an
# epoch's end (results/conditioning/diagnosis/refresh_image_code_statistics.py; validation scene loss 0.165 -> 0.00044 and
# 4.88 -> 0.00043) and the checkpoints evaluated again:
#   python results/conditioning/diagnosis/refresh_image_code_statistics.py OLD/runs/vae_weak/seed_S/checkpoints/last.ckpt NEW/runs/vae_weak/seed_S/checkpoints/last.ckpt
#   weaklfd reproduce --task dabbing --out results/conditioning/default_transport1000b_icnorm_30epochs_refreshed --recipes results/conditioning/default_transport1000b_icnorm_30epochs_refreshed/recipes \
#     --variants vae_weak --seeds 0 1 --epochs 30 --num 200 --data weak-label-lfd --jobs 1 --threads 1 --no-train
# The recipe as trained:
seed_everything: 0
run_name: default_transport1000b_icnorm_30epochs-vae_weak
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
  image_code_norm: true  # i standardised over the batch, so it cannot shrink (paper: none)
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
