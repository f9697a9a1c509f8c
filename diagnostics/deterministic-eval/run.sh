#!/usr/bin/env bash
# The 2M runs whose checkpoints are still on disk, evaluated again with the policy mean instead
# of sampled actions (our table, like the release, samples: docs/deviations.md). Each run's own
# eval.json is kept; the deterministic one goes here. Question: how much of APS's, UPSIDE's and SMM's
# coverage comes from the randomness of their evaluation rollouts? DISCO-DANCE's 2M checkpoints
# from the paper's 30 skills are gone; those from the release's 10 (../initial-skills-2M) remain.
set -e
cd "$(dirname "$0")/../.."
det() { discodance eval "$1/seeds-0-2" --deterministic --out "diagnostics/deterministic-eval/$2"; }
for cell in maze-y/aps maze-w/aps maze-y/upside maze-w/upside maze-s/upside maze-empty/upside \
            maze-y/smm maze-w/smm; do
  [ -f "diagnostics/deterministic-eval/${cell/\//-}/eval.json" ] || det "results/table1-2M/$cell" "${cell/\//-}"
done
for cell in maze-w/disco-dance maze-s/disco-dance; do
  [ -f "diagnostics/deterministic-eval/${cell/\//-}-10-skills/eval.json" ] ||
    det "diagnostics/initial-skills-2M/$cell" "${cell/\//-}-10-skills"
done
