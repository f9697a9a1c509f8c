#!/usr/bin/env bash
# UPSIDE at the paper's budget (2M env steps per seed, 3 seeds), into the same sweep as run.sh.
# At 200k its tree has only 3-4 skills and covers far less than the paper's UPSIDE
# (results/tables-full, 55.4 against 88.2 on Y); this tests whether the gap is budget.
# Y on core 0, W on core 1. Started 2026-12-16; resumable: rerun to continue from the
# checkpoints (every 100k, and at Ctrl-C). Finished cells are skipped.
set -e
upside() { taskset -c "$1" discodance sweep --methods upside --envs "$2" --seeds 3 --workers 1 --no-progress --out results/table1-2M; }
upside 0 maze/y & sleep 10; upside 1 maze/w & wait  # staggered: both add their runs to sweep.json
