# Experiment (2026-12-17): the paper's settings (recipes/paper/vae_weak.yaml) on a build with 50 training
# demonstrations per label (500 scenes, 5x the paper's), copies 2 instead of 10 so an epoch has the same
# 1000 samples and 125 steps. The control for ../../more_scenes: does more data alone make the paper's
# model follow the scene?
#   weaklfd data build --out /work/data-n50 --task dabbing --demos-per-label 50
#   weaklfd reproduce --task dabbing --out results/conditioning/more_scenes_paper \
#     --recipes results/conditioning/more_scenes_paper/recipes --variants vae_weak --seeds 0 1 --num 200 \
#     --data /work/data-n50 --jobs 1 --threads 1
seed_everything: 0
run_name: more_scenes_paper-vae_weak
trainer: ../../../../recipes/shared/trainer.yaml
model:
  regularizer:
    class_path: weaklfd.nn.GaussianKL
  latent_dim: 8
  alpha: 1.0
  beta: 0.1
  gamma: 10.0
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 2
