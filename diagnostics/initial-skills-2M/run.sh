#!/usr/bin/env bash
# Diagnostic (not a table cell): DISCO-DANCE from the release's 10 initial skills instead of the
# paper's 30, at the paper's budget (2M env steps per seed, the preset's), 3 seeds, on W (core 0)
# and S (core 1); 45-55 min each on one core at earlier sessions' speed, 2-3x longer on 2026-12-16.
# Everything else is the paper preset. Kept outside results/: a diagnostic, not a table cell
# (`discodance table` lists it apart anyway, as `disco-dance (skills=10)`).
set -e
sweep() { taskset -c "$1" discodance sweep --methods disco-dance --envs "$2" --seeds 3 --set skills=10 \
    --workers 1 --no-progress --out diagnostics/initial-skills-2M; }
sweep 0 maze/w & sleep 10; sweep 1 maze/s & wait  # staggered: both add their runs to sweep.json
