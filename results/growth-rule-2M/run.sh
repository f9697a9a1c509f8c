#!/usr/bin/env bash
# DISCO-DANCE on W and S at the paper's budget (2M env steps, 3 seeds vmapped per cell) under the
# release's growth rule, from the paper's 30 initial skills (release-rule) and from the release's
# 10 (release-rule-10); the paper's literal rule is the committed table1-2M cell. One sweep per
# core, one maze after the other; rerun to resume from the checkpoints (every 100k).
set -e
sweep() { taskset -c "$1" discodance sweep --methods "$2" --envs maze/w,maze/s --seeds 3 --workers 1 --no-progress --out results/growth-rule-2M; }
sweep 0 disco-dance+release-rule-10 & sleep 10; sweep 1 disco-dance+release-rule & wait
