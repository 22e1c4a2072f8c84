#!/usr/bin/env bash
# Session 34's queues (one per core, one torch thread per fit), started 2026-12-22 on the AVX2 machine (AMD EPYC),
# training split 25f2f675 (rebuilt with `weaklfd data build --overwrite`; test split b3092dfb as everywhere).
# The unlabelled variants' third seeds: queue A fits VAE then GS, queue B fits AAE.
cd "$(dirname "$0")/../.."
R="--task dabbing --out results/dabbing_press10 --recipes results/dabbing_press10/recipes --num 200 --data weak-label-lfd --jobs 1 --threads 1"
W=.venv/bin/weaklfd
(
  echo "A start $(date -u +%T)"
  $W reproduce $R --variants vae --seeds 2; echo "A vae 2 $(date -u +%T)"
  $W reproduce $R --variants gs --seeds 2; echo "A gs 2 $(date -u +%T)"
  echo "A end $(date -u +%T)"
) > /work/queue34A.log 2>&1 &
(
  echo "B start $(date -u +%T)"
  $W reproduce $R --variants aae --seeds 2; echo "B aae 2 $(date -u +%T)"
  echo "B end $(date -u +%T)"
) > /work/queue34B.log 2>&1 &
wait
