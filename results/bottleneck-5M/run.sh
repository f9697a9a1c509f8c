#!/usr/bin/env bash
# Table 1(a)'s Bottleneck baselines at the paper's budget (5M env steps per seed, the preset's;
# no --steps), 3 seeds vmapped in one process, one method per core. Usage:
#   bash results/bottleneck-5M/run.sh aps:0 upside:1
# Rerun to skip finished cells and resume the others from their checkpoints (every 100k).
set -euo pipefail
cd "$(dirname "$0")/../.."
for job in "$@"; do
    method=${job%%:*} core=${job##*:}
    taskset -c "$core" discodance sweep --methods "$method" --envs maze/bottleneck --seeds 3 \
        --workers 1 --no-progress --out results/bottleneck-5M &
    sleep 10  # staggered: both add to sweep.json
done
wait
