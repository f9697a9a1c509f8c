#!/usr/bin/env bash
# Table 1(a) on Empty, Y, W, S at a reduced budget, 3 seeds per cell: 200k env steps per seed,
# DISDAIN 100k (its 40-member ensemble makes its update ~10x the others'). One chain of sweeps
# per core, split so that both cores finish at about the same time. Rerun to resume; raise
# --steps or --seeds to extend the same runs.
set -e
ENVS=maze/empty,maze/y,maze/w,maze/s
sweep() { taskset -c "$1" discodance sweep "${@:2}" --seeds 3 --workers 1 --no-progress --out results/table1; }
core0() {
    sweep 0 --methods disco-dance,diayn,aps --envs $ENVS --steps 200000
    sweep 0 --methods upside --envs maze/empty,maze/y,maze/w --steps 200000
    sweep 0 --methods smm --envs maze/empty,maze/y,maze/w --steps 200000
}
core1() {
    sweep 1 --methods disdain --envs $ENVS --steps 100000
    sweep 1 --methods smm --envs maze/s --steps 200000
    sweep 1 --methods upside --envs maze/s --steps 200000
}
core0 & core1 & wait
