#!/usr/bin/env bash
# The 2M runs whose checkpoints were on disk when this ran, evaluated again with the policy mean instead
# of sampled actions (our table, like the release, samples: docs/deviations.md). Each run's own
# eval.json is kept; the deterministic one goes here. Question: how much of APS's, UPSIDE's and SMM's
# coverage comes from the randomness of their evaluation rollouts? Of DISCO-DANCE's 2M runs from
# the paper's 30 skills, only W's seeds 3-5 still had a checkpoint; from the release's 10 skills,
# those of ../initial-skills-2M. Cells already evaluated here are skipped.
set -e
cd "$(dirname "$0")/../.."
det() { discodance eval "$1/${3:-seeds-0-2}" --deterministic --out "diagnostics/deterministic-eval/$2"; }
for cell in maze-y/aps maze-w/aps maze-y/upside maze-w/upside maze-s/upside maze-empty/upside \
            maze-y/smm maze-w/smm; do
  [ -f "diagnostics/deterministic-eval/${cell/\//-}/eval.json" ] || det "results/table1-2M/$cell" "${cell/\//-}"
done
for cell in maze-w/disco-dance maze-s/disco-dance; do
  [ -f "diagnostics/deterministic-eval/${cell/\//-}-10-skills/eval.json" ] ||
    det "diagnostics/initial-skills-2M/$cell" "${cell/\//-}-10-skills"
done
[ -f diagnostics/deterministic-eval/maze-w-disco-dance-seeds-3-5/eval.json ] ||
  det results/table1-2M/maze-w/disco-dance maze-w-disco-dance-seeds-3-5 seeds-3-5
