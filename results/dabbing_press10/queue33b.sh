#!/usr/bin/env bash
# Session 33, behind queue33.sh: one more fit per core (AAE seed 1, GS seed 1), each started only if its core frees
# before 03:45 UTC, so that it can finish (~40 min) before the session stops at ~04:38 UTC (a checkout does not carry
# checkpoints into the next session).
cd "$(dirname "$0")/../.."
R="--task dabbing --out results/dabbing_press10 --recipes results/dabbing_press10/recipes --num 200 --data weak-label-lfd --jobs 1 --threads 1"
W=.venv/bin/weaklfd
after() { while ! grep -q "^$1 end" /work/queue33$1.log 2>/dev/null; do sleep 30; done; }
late() { [ "$(date -u +%H%M)" -ge 0345 ]; }
( after A; if late; then echo "A2 skipped $(date -u +%T)"; else echo "A2 start $(date -u +%T)"; $W reproduce $R --variants aae --seeds 1; echo "A2 end $(date -u +%T)"; fi ) > /work/queue33A2.log 2>&1 &
( after B; if late; then echo "B2 skipped $(date -u +%T)"; else echo "B2 start $(date -u +%T)"; $W reproduce $R --variants gs --seeds 1; echo "B2 end $(date -u +%T)"; fi ) > /work/queue33B2.log 2>&1 &
wait
