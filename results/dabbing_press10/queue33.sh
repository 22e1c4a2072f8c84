#!/usr/bin/env bash
# Session 33's two queues (one per core, one torch thread per fit), started 2026-12-22 on an AVX2 machine (AMD EPYC).
# This checkout arrived without the earlier sessions' checkpoints, data or venv: the partial AAE seed 1 (epoch 58) and
# GS seed 1 (epoch 4) runs could not be resumed and start again from scratch. `weaklfd data build` on this machine
# gives training split 25f2f675 (default) and 3ece77c5 (clean), not the AVX512 machine's bc98a92e / e2712cdc; the
# test splits are byte-identical (b3092dfb, f8e578b7). Each run's metrics.json names its data and CPU level.
# Weak variants' third seeds first, then the clean-build study (all three of its seeds on this machine).
cd "$(dirname "$0")/../.."
R="--task dabbing --out results/dabbing_press10 --recipes results/dabbing_press10/recipes --num 200 --data weak-label-lfd --jobs 1 --threads 1"
S=results/conditioning/clean_indep1000_peak_timing_icnorm_transport1000b_press10
C="--task dabbing --out $S --recipes $S/recipes --variants vae_weak --num 200 --data /work/data-clean --jobs 1 --threads 1"
W=.venv/bin/weaklfd
(
  echo "A start $(date -u +%T)"
  $W reproduce $R --variants aae_weak --seeds 2; echo "A aae_weak 2 $(date -u +%T)"
  $W reproduce $R --variants gs_weak --seeds 2; echo "A gs_weak 2 $(date -u +%T)"
  $W reproduce $C --seeds 1; echo "A clean 1 $(date -u +%T)"
  echo "A end $(date -u +%T)"
) > /work/queue33A.log 2>&1 &
(
  echo "B start $(date -u +%T)"
  $W reproduce $R --variants gs_weak --seeds 1; echo "B gs_weak 1 $(date -u +%T)"
  $W reproduce $C --seeds 0; echo "B clean 0 $(date -u +%T)"
  $W reproduce $C --seeds 2; echo "B clean 2 $(date -u +%T)"
  echo "B end $(date -u +%T)"
) > /work/queue33B.log 2>&1 &
wait
