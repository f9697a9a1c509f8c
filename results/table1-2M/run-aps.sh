#!/usr/bin/env bash
# The strongest baseline at 200k, APS, at the paper's budget on S (2M env steps per seed, 3 seeds),
# pinned to core 1 (45-50 min), into the same sweep as run.sh so that `discodance plot` and
# `discodance table` see it beside DISCO-DANCE and DIAYN. Add methods or mazes to extend it.
set -e
taskset -c 1 discodance sweep --methods aps --envs maze/s --seeds 3 --workers 1 --no-progress --out results/table1-2M
