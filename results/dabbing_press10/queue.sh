#!/usr/bin/env bash
# The two queues of one-thread runs for this study, one per core. Session 31 started them (20:35 UTC);
# session 32 restarted them at 22:56 UTC after the AAE resume fix (3e72528) and the repair of AAE seed 0's
# last.ckpt (reset_discriminator_optimiser.py), in this order.
# Rerun as it is to go on: finished runs are reused, unfinished ones resume from their last.ckpt. Then:
#   weaklfd reproduce --task dabbing --out results/dabbing_press10 --recipes results/dabbing_press10/recipes \
#     --variants vae vae_weak aae aae_weak gs gs_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --no-train
cd "$(dirname "$0")/../.."
R="--task dabbing --out results/dabbing_press10 --recipes results/dabbing_press10/recipes --num 200 --data weak-label-lfd --jobs 1 --threads 1"
W=.venv/bin/weaklfd
(
  echo "A start $(date -u +%T)"
  $W reproduce $R --variants aae vae gs --seeds 0
  $W reproduce $R --variants aae gs_weak --seeds 1
  $W reproduce $R --variants vae aae_weak gs --seeds 2
  echo "A end $(date -u +%T)"
) > results/dabbing_press10/queueA.log 2>&1 &
(
  echo "B start $(date -u +%T)"
  $W reproduce $R --variants aae_weak gs_weak --seeds 0
  $W reproduce $R --variants vae aae_weak gs --seeds 1
  $W reproduce $R --variants aae gs_weak --seeds 2
  echo "B end $(date -u +%T)"
) > results/dabbing_press10/queueB.log 2>&1 &
wait
