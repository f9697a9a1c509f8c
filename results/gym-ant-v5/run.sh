#!/usr/bin/env bash
# DIAYN on Gymnasium's Ant-v5 through the adapter (a CPU-sized run on one core: the gym preset's
# width 256 and batch 256, 100k env steps, T = 200, 2 evaluation rollouts per skill). The torso's
# (x, y), which Ant-v5 leaves out of its observation by default, is the discriminator's input and
# coverage's plane over [-10, 10]^2. Resumable: rerun to continue from the checkpoint.
set -e
taskset -c 0 discodance train --env gym/Ant-v5 --method diayn --steps 100000 --out results/gym-ant-v5/diayn \
    --no-progress --set env_kwargs='{"exclude_current_positions_from_observation": false}' \
    --set position=0,1 --set coverage_range=-10,10,-10,10 --set episode_length=200 --set eval_episodes=2 \
    --set eval_every=25000 --set checkpoint_every=25000
