#!/usr/bin/env bash
# press10's VAE-weak recipe on the clean build (/work/data-clean: `weaklfd data build --out /work/data-clean --task dabbing
# --variability clean`, train e2712cdc, test f8e578b7, rebuilt byte-identical in session 32), three seeds, each fit started on the core that results/dabbing_press10/queue.sh frees first
# (session 32). Rerun as it is to go on: finished runs are reused, unfinished ones resume from their last.ckpt. Then:
#   weaklfd reproduce --task dabbing --out results/conditioning/clean_indep1000_peak_timing_icnorm_transport1000b_press10 \
#     --recipes results/conditioning/clean_indep1000_peak_timing_icnorm_transport1000b_press10/recipes \
#     --variants vae_weak --seeds 0 1 2 --num 200 --data /work/data-clean --no-train
cd "$(dirname "$0")/../../.."
S=results/conditioning/clean_indep1000_peak_timing_icnorm_transport1000b_press10
R="--task dabbing --out $S --recipes $S/recipes --variants vae_weak --num 200 --data /work/data-clean --jobs 1 --threads 1"
W=.venv/bin/weaklfd
after() { while ! grep -q "^$1 end" results/dabbing_press10/queue$1.log 2>/dev/null; do sleep 60; done; }
( after B; echo "C start $(date -u +%T)"; $W reproduce $R --seeds 0; $W reproduce $R --seeds 2; echo "C end $(date -u +%T)" ) > $S/queueC.log 2>&1 &
( after A; echo "D start $(date -u +%T)"; $W reproduce $R --seeds 1; echo "D end $(date -u +%T)" ) > $S/queueD.log 2>&1 &
wait
