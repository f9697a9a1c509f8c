#!/usr/bin/env bash
# DISCO-DANCE on the 5x5 mazes at the paper's budget (2M env steps, 3 seeds vmapped per cell) under
# the release's growth rule: from its 10 initial skills (the default preset, `disco-dance`, made
# first as `disco-dance+release-rule-10`: W and S done) and from the paper's 30 (`+release-rule`: W
# and S done); the default on Y and Empty (left). The paper's literal rule is the committed
# table1-2M cell ([paper-rule]). One sweep per core; done cells are skipped, the others resume
# from their checkpoints (every 100k) where they survive.
set -e
sweep() { taskset -c "$1" discodance sweep --methods "$2" --envs "$3" --seeds 3 --workers 1 --no-progress --out results/growth-rule-2M; }
sweep 0 disco-dance+release-rule maze/w,maze/s & sleep 10; sweep 1 disco-dance maze/y,maze/empty & wait
