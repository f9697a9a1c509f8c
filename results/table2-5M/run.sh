#!/usr/bin/env bash
# Table 2's two ablations at the paper's budget on Bottleneck (5M env steps per seed, the preset's;
# no --steps), 3 seeds each, one per core. DISCO-DANCE and DIAYN at 5M are in ../bottleneck/.
# Rerun to skip finished cells and resume the others from their checkpoints (every 100k).
set -e
cd "$(dirname "$0")/../.."
sweep() { taskset -c "$1" discodance sweep --methods "$2" --envs maze/bottleneck --seeds 3 --workers 1 --no-progress --out results/table2-5M; }
sweep 0 disco-dance+no-guide-coef & sleep 10; sweep 1 disco-dance+no-random-walk & wait  # staggered: both add to sweep.json
