#!/usr/bin/env bash
# The two queues of one-thread runs that session 31 started (20:35 UTC), after the balanced study's two fits (PID $1).
# Rerun as it is to go on: finished runs are reused, unfinished ones resume from their last.ckpt. Then:
#   weaklfd reproduce --task dabbing --out results/dabbing_press10 --recipes results/dabbing_press10/recipes \
#     --variants vae vae_weak aae aae_weak gs gs_weak --seeds 0 1 2 --num 200 --data weak-label-lfd --no-train
cd "$(dirname "$0")/../.."
while kill -0 "$1" 2>/dev/null; do sleep 30; done
R="--task dabbing --out results/dabbing_press10 --recipes results/dabbing_press10/recipes --num 200 --data weak-label-lfd --jobs 1 --threads 1"
W=.venv/bin/weaklfd
(
  echo "A start $(date -u +%T)"
  $W reproduce $R --variants vae aae_weak gs --seeds 0
  $W reproduce $R --variants aae gs_weak --seeds 1
  $W reproduce $R --variants vae aae_weak gs --seeds 2
  echo "A end $(date -u +%T)"
) > results/dabbing_press10/queueA.log 2>&1 &
(
  echo "B start $(date -u +%T)"
  B=results/conditioning/balanced_indep1000_peak_timing_icnorm_transport1000b_press10
  $W reproduce --task dabbing --out $B --recipes $B/recipes --variants vae_weak --seeds 2 --num 200 --data /work/data-balanced --jobs 1 --threads 1
  $W reproduce $R --variants aae gs_weak --seeds 0
  $W reproduce $R --variants vae aae_weak gs --seeds 1
  $W reproduce $R --variants aae gs_weak --seeds 2
  echo "B end $(date -u +%T)"
) > results/dabbing_press10/queueB.log 2>&1 &
wait
