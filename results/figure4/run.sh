#!/usr/bin/env bash
# The paper's Figure 4 (every method's skills on Bottleneck side by side) at a reduced budget:
# one seed per method, 500k env steps (DISDAIN, ~10x slower per step, 100k), one chain per core.
# Then `discodance plot results/figure4` draws skills-maze-bottleneck.png from the runs' rollouts.
set -e
sweep() { taskset -c "$1" discodance sweep --envs maze/bottleneck --seeds 1 --workers 1 --no-progress \
    --out results/figure4 --methods "$2" --steps "$3"; }
sweep 0 disco-dance,diayn,aps 500000 & sleep 10
{ sweep 1 smm,upside 500000; sweep 1 disdain 100000; } & wait
discodance plot results/figure4
