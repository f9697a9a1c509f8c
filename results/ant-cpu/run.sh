#!/usr/bin/env bash
# The Ant mazes at the `cpu` preset (width 128, batch 128, 300k env steps per seed; the paper's:
# 1,024, 512, 5M), 3 seeds vmapped per cell, on one core: DISCO-DANCE and DIAYN on Ant Pi and U,
# and Table 3's rows on Ant Pi (DIAYN, DIAYN + guide = DISCO-DANCE, LSD, LSD + guide). 45-90 min
# per cell on one core of the development machine. Rerun to resume (checkpoints every 50k).
set -e
CORE=${CORE:-1}
sweep() { taskset -c "$CORE" discodance sweep --methods "$1" --envs "$2" --seeds 3 --workers 1 --no-progress --out results/ant-cpu; }
sweep disco-dance+cpu,diayn+cpu,lsd+cpu,lsd-disco+cpu ant/pi
sweep disco-dance+cpu,diayn+cpu ant/u
discodance table results/ant-cpu --out results/ant-cpu
