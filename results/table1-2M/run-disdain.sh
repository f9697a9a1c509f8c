#!/usr/bin/env bash
# DISDAIN's Table 1(a) cells at the paper's budget (2M env steps per seed, the preset's), one
# seed per run and one maze per core, because a DISDAIN seed costs ~3 h alone on a core of the
# 2-core development machine (its 40-member ensemble is ~9x DIAYN's update). Usage:
#   bash results/table1-2M/run-disdain.sh maze/y:0 maze/w:1
# Rerun in a later session to skip finished seeds and resume the others from their checkpoints
# (every 100k); two processes never share a maze, so never a run.
set -euo pipefail
cd "$(dirname "$0")/../.."
for job in "$@"; do
    env=${job%%:*} core=${job##*:}
    taskset -c "$core" discodance sweep --methods disdain --envs "$env" --seeds 3 --seeds-per-run 1 \
        --workers 1 --no-progress --out results/table1-2M &
    sleep 10  # staggered: both add to sweep.json
done
wait
