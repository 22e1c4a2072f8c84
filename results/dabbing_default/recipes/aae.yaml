# dabbing, aae: the six-variant study of the project's DEFAULT recipes (recipes/aae.yaml, this file is a copy with only
# run_name and the trainer path changed) on the default paper-sized build (SIMULATED, realistic demonstrators,
# 100 training demonstrations, 5 held-out scenes: `weaklfd data build --overwrite` -> weak-label-lfd).
# Since 2026-12-18 (session 23) the dabbing recipes use a 2-dimensional image code; the study before it is
# results/dabbing_default_icode4. vae_weak's three runs and aae_weak's and gs_weak's seed 0 are
# results/conditioning/paper_sized_default_pan010_icode2's (the same settings; runs/ and eval/ hold copies).
#   weaklfd reproduce --task dabbing --out results/dabbing_default --recipes results/dabbing_default/recipes \
#     --variants vae vae_weak aae aae_weak gs gs_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --jobs 2 --threads 1
seed_everything: 0
run_name: dabbing_default-aae
trainer: ../../../recipes/shared/trainer.yaml  # the Trainer and callbacks every recipe shares
model:
  regularizer:
    class_path: weaklfd.nn.AdversarialUniform
  latent_dim: 8
  image_code_dim: 2  # paper 4: i holds the cube's (u, v) and no more (results/conditioning/README.md, section 11)
  alpha: 1.0
  beta: 1.0  # paper 0.1: with the MSE summed over 240 x 14 values, 0.1 made every nat on c nearly free
  beta_unaligned: 3.0  # the axes tied to no group: a tighter bottleneck, so nothing is duplicated there
  gamma: 0.0  # paper 10 (weak variants): too weak against the summed MSE to put each concept on its axis
  image_encoder: keypoints  # paper: five stride-2 convolutions; a spatial softmax reads object positions
  scene_weight: 100.0  # auxiliary: i predicts the segmented object positions (paper: none; i was constant)
  position_adversary: 0.0  # paper: none; AAE-weak follows the scene only without it (3 seeds, README); VAE and GS keep 300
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
