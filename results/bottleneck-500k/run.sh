#!/usr/bin/env bash
# Every method on Bottleneck, 3 seeds, the paper's settings, a budget of 500k env steps per seed
# (DISDAIN: stopped and evaluated at its 300k checkpoint, see ../README.md). Two pinned queues,
# one per core; rerunning skips finished runs and resumes the others.
set -euo pipefail
cd "$(dirname "$0")/.."
taskset -c 1 discodance sweep --methods disdain --envs maze/bottleneck --seeds 3 --steps 500000 \
    --out bottleneck-500k --workers 1 --no-progress &
taskset -c 0 discodance sweep --methods upside,aps,smm,lsd,lsd-disco --envs maze/bottleneck --seeds 3 \
    --steps 500000 --out bottleneck-500k --workers 1 --no-progress &
wait
