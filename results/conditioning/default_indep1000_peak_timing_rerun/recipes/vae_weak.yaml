# Experiment (2026-12-21, session 30): default_indep1000_peak_timing's recipe (the best 100-epoch mean on the default build,
# sessions 26-27, training split 25f2f675, checkpoints lost), refitted on this machine's build (training split bc98a92e,
# AVX512), so that its checkpoints keep the demonstration codes the mixture sampler reads. 100 epochs, seeds 0-2, one at a time
# beside other fits and evaluations (fits 1114, 720, 660 s).
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing_rerun --recipes results/conditioning/default_indep1000_peak_timing_rerun/recipes \
#     --variants vae_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --jobs 1 --threads 1
# The source recipe's header:
# Experiment (2026-12-19, session 26): the default vae_weak recipe (recipes/vae_weak.yaml, image_code_dim 2) with
# independence_weight 1000, peak_weight 100 and timing_weight 10, at 100 epochs, seeds 0-2 (seed 0 in session 26 on an AVX512 machine, seeds 1 and 2 in session 27 on an AVX2 one: 1033 and 950 s), against the default's three seeds
# (paper_sized_default_pan010_icode2) and default_peak_timing; at 30 epochs (default_indep1000_peak_timing_30epochs) it composed best
# of every 30-epoch recipe (0.64) but lost the lateral axis and the scene (section 14).
#   weaklfd reproduce --task dabbing --out results/conditioning/default_indep1000_peak_timing --recipes results/conditioning/default_indep1000_peak_timing/recipes \
#     --variants vae_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --jobs 1 --threads 1
seed_everything: 0
run_name: default_indep1000_peak_timing_rerun-vae_weak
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
  independence_weight: 1000.0  # the concept axes' dependence penalised (paper: none)
  peak_weight: 100.0  # paper: none; the squared error of each channel's max and min over time (the press's peak is the force label)
  timing_weight: 10.0  # paper: none; the squared error of each channel's peak and dip times (fractions of T); speed is when the press peaks
  timing_temperature: 0.02
  lr: 0.001
  betas: [0.9, 0.999]
data:
  path: weak-label-lfd
  task: dabbing
  batch_size: 8
  copies: 10
  pan_rotation: 0.1  # paper: none; augmented copies turn scene and arm about the shoulder pan (README: the dab follows the cube)
