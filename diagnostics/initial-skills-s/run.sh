#!/usr/bin/env bash
# Diagnostic (not a table cell): does the skill set grow sooner on S with the release's 10
# initial skills instead of the paper's 30? DISCO-DANCE, paper preset otherwise, 3 seeds,
# 500k env steps, pinned to core 0 (~12 min alone). Kept outside results/: a diagnostic, not a
# table cell (`discodance table` lists it apart anyway, as `disco-dance (skills=10)`).
set -e
taskset -c 0 discodance sweep --methods disco-dance --envs maze/s --seeds 3 --steps 500000 --set skills=10 \
    --workers 1 --no-progress --out diagnostics/initial-skills-s
