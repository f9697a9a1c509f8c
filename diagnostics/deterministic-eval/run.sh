#!/usr/bin/env bash
# The 2M runs whose checkpoints were on disk when this ran, evaluated again with the policy
# mean instead of sampled actions (our table, like the release, samples: docs/deviations.md).
# Each run's own eval.json is kept; the deterministic one goes here. Question: how much of
# APS's, UPSIDE's and SMM's coverage comes from the randomness of their evaluation rollouts?
# Of DISCO-DANCE's 2M runs from the paper's 30 skills, only the seeds-3-5 runs (W, S, Y) still
# had a checkpoint; from the release's 10, those of ../initial-skills-2M. Cells already
# evaluated here are skipped.
set -e
cd "$(dirname "$0")/../.."
# RUN_DIR OUT_NAME per line: the run evaluated, and its folder here.
while read -r run out; do
  [ -f "diagnostics/deterministic-eval/$out/eval.json" ] ||
    discodance eval "$run" --deterministic --out "diagnostics/deterministic-eval/$out"
done <<'CELLS'
results/table1-2M/maze-y/aps/seeds-0-2 maze-y-aps
results/table1-2M/maze-w/aps/seeds-0-2 maze-w-aps
results/table1-2M/maze-y/upside/seeds-0-2 maze-y-upside
results/table1-2M/maze-w/upside/seeds-0-2 maze-w-upside
results/table1-2M/maze-s/upside/seeds-0-2 maze-s-upside
results/table1-2M/maze-empty/upside/seeds-0-2 maze-empty-upside
results/table1-2M/maze-y/smm/seeds-0-2 maze-y-smm
results/table1-2M/maze-w/smm/seeds-0-2 maze-w-smm
results/table1-2M/maze-s/smm/seeds-0-2 maze-s-smm
diagnostics/initial-skills-2M/maze-w/disco-dance/seeds-0-2 maze-w-disco-dance-10-skills
diagnostics/initial-skills-2M/maze-s/disco-dance/seeds-0-2 maze-s-disco-dance-10-skills
results/table1-2M/maze-w/disco-dance/seeds-3-5 maze-w-disco-dance-seeds-3-5
results/table1-2M/maze-s/disco-dance/seeds-3-5 maze-s-disco-dance-seeds-3-5
results/table1-2M/maze-y/disco-dance/seeds-3-5 maze-y-disco-dance-seeds-3-5
results/bottleneck-5M/maze-bottleneck/upside/seeds-0-2 maze-bottleneck-upside
CELLS
