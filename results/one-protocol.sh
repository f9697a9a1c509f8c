#!/usr/bin/env bash
# The one evaluation protocol (docs/coverage.md) for the committed runs, from what they left:
# UPSIDE's executions cut to the episode length from rollouts.npz, and the policy mean from the
# deterministic evaluations made while the checkpoints existed: every run that
# diagnostics/deterministic-eval/run.sh evaluated, with its folder there. Then the tables.
set -e
cd "$(dirname "$0")/.."
D=diagnostics/deterministic-eval
sed -n "/<<'CELLS'/,/^CELLS/{/CELLS/d;p}" "$D/run.sh" | while read -r run out; do
  python scripts/one_protocol.py "$run" "$D/$out"
done
for d in $(find results -path "*upside*" -name eval.json -exec dirname {} \;); do  # the other UPSIDE runs
  grep -q '"protocols"' "$d/eval.json" || [ ! -f "$d/rollouts.npz" ] || python scripts/one_protocol.py "$d"
done
discodance table results --out results/tables-full
