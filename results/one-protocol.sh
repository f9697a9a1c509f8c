#!/usr/bin/env bash
# The one evaluation protocol (docs/coverage.md) for the committed runs, from what they left:
# UPSIDE executions cut to the episode length from rollouts.npz, the policy mean from the
# deterministic evaluations made while the checkpoints existed (diagnostics/deterministic-eval).
# Then the tables.
set -e
cd "$(dirname "$0")/.."
D=diagnostics/deterministic-eval
while read -r run pm; do
  python scripts/one_protocol.py $run ${pm:+$D/$pm}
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
results/table1-2M/maze-w/disco-dance/seeds-3-5 maze-w-disco-dance-seeds-3-5
results/table1-2M/maze-s/disco-dance/seeds-3-5 maze-s-disco-dance-seeds-3-5
results/table1-2M/maze-y/disco-dance/seeds-3-5 maze-y-disco-dance-seeds-3-5
results/bottleneck-5M/maze-bottleneck/upside/seeds-0-2 maze-bottleneck-upside
CELLS
for d in $(find results -path "*upside*" -name eval.json -exec dirname {} \;); do
  grep -q "\"protocols\"" "$d/eval.json" || [ ! -f "$d/rollouts.npz" ] || python scripts/one_protocol.py "$d"
done
discodance table results --out results/tables-full
