# Experiment (2026-12-17): GS-weak beside ../../more_scenes/recipes/vae_weak.yaml on the same data and loss (the paper's, plus the
# scene parts; 50 training demonstrations per label, copies 2): do its heads and categoricals carry the
# labels, and does it compose worse than the continuous latents (the paper's third finding)?
#   weaklfd reproduce --task dabbing --out results/conditioning/more_scenes_gs \
#     --recipes results/conditioning/more_scenes_gs/recipes --variants gs_weak --seeds 0 --num 200 \
#     --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_gs-gs_weak
trainer: ../../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.GumbelSoftmaxGroups  # label_logits true (the default): the weak labels also supervise the categoricals' logits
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
  copies: 2
