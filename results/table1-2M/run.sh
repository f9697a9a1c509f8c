#!/usr/bin/env bash
# Table 1(a) at the paper's budget (2M env steps per seed, the preset's; no --steps), 3 seeds per
# cell: DISCO-DANCE on core 0, DIAYN on core 1, one maze after the other. Each cell takes 45-50 min
# on one core of the 2-core development machine: Y and W ran in one session, Empty and S in the
# next. Cells already evaluated at the budget are skipped; rerun to resume the others from their
# checkpoints (every 100k); add mazes or methods, or raise --seeds, to extend the same table.
set -e
sweep() { taskset -c "$1" discodance sweep --methods "$2" --envs maze/y,maze/w,maze/empty,maze/s --seeds 3 --workers 1 --no-progress --out results/table1-2M; }
sweep 0 disco-dance & sleep 10; sweep 1 diayn & wait  # staggered: both add their runs to sweep.json
