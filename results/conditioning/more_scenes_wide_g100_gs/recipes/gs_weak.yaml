# Experiment (2026-12-17): GS-weak beside ../../more_scenes_wide_g100/recipes/vae_weak.yaml, the same loss,
# decoder and data (50 training demonstrations per label, copies 2): do its heads carry the labels, and does
# it compose worse than the continuous latents (the paper's third finding)?
#   weaklfd reproduce --task dabbing --out results/conditioning/more_scenes_wide_g100_gs \
#     --recipes results/conditioning/more_scenes_wide_g100_gs/recipes --variants gs_weak --seeds 0 --num 200 \
#     --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_wide_g100_gs-gs_weak
trainer: ../../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.GumbelSoftmaxGroups  # label_logits true (the default): the weak labels also supervise the categoricals' logits
  latent_dim: 8
  alpha: 1.0
  beta: 0.1
  gamma: 100.0  # paper 10: under it seed 1 of ../more_scenes never put lateral on c0 (train/acc left 0.58, right 0.59)
  image_encoder: keypoints
  scene_weight: 100.0
  position_adversary: 300.0
  decoder_width: 64  # paper 20 (it lost `hard` in its reconstructions; the wider one did not cure that, see diagnosis/effort_groups.txt)
  time_features: 6
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
