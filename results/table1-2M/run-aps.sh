#!/usr/bin/env bash
# The strongest baseline at 200k, APS, at the paper's budget (2M env steps per seed, 3 seeds), into
# the same sweep as run.sh so that `discodance plot` and `discodance table` see it beside
# DISCO-DANCE and DIAYN. S ran first, alone on core 1 (45-50 min); W (core 1) and Y (core 0) took
# ~2.5 h each on a slower machine, over two sessions, resumed from their checkpoints (every 100k,
# and at Ctrl-C). Finished cells are skipped. Empty is left out: APS already covers 100.0 ± 0.0
# of it at 200k (results/tables-full). Add methods or mazes to extend it.
set -e
aps() { taskset -c "$1" discodance sweep --methods aps --envs "$2" --seeds 3 --workers 1 --no-progress --out results/table1-2M; }
aps 1 maze/s,maze/w & sleep 10; aps 0 maze/y & wait  # staggered: both add their runs to sweep.json
