# Experiment (2026-12-15): the paper's loss and decoder (recipes/paper/vae_weak.yaml) plus only the
# scene parts of the default recipe: the keypoint image encoder, the scene loss and the capped
# position adversary. Question: do the scene parts keep the paper settings' product-sampler
# compositions (0.65) while raising their scene following (0.41)?
#   weaklfd reproduce --task dabbing --out results/conditioning/paper_plus_scene \
#     --recipes results/conditioning/paper_plus_scene/recipes --variants vae_weak --seeds 0 1 --num 200
seed_everything: 0
run_name: paper_plus_scene-vae_weak
trainer: ../../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.GaussianKL
  latent_dim: 8
  alpha: 1.0
  beta: 0.1
  gamma: 10.0
  image_encoder: keypoints
  scene_weight: 100.0
  position_adversary: 300.0
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
