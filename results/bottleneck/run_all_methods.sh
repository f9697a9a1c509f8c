#!/usr/bin/env bash
# Bottleneck coverage of every method, 3 seeds, at a budget of $BUDGET env steps (default 500k),
# the paper's settings otherwise. Two queues, one pinned process per core.
# DISCO-DANCE and DIAYN ran at the paper's 5M budget (see README.md); their coverage at
# $BUDGET is read from the same runs' coverage.csv.
set -euo pipefail
cd "$(dirname "$0")"
BUDGET=${BUDGET:-500000}
run() {  # cpu method
  local cpu=$1 method=$2 out=budget-${BUDGET}/$2
  if [ -f "$out/eval.json" ]; then return; fi
  if [ -f "$out/checkpoint.npz" ]; then
    discodance --cpus "$cpu" train --resume "$out" --no-progress >> "$out.log" 2>&1
  else
    mkdir -p "$(dirname "$out")"
    discodance --cpus "$cpu" train --env maze/bottleneck --method "$method" --seeds 3 --steps "$BUDGET" \
      --set eval_every=50000 --out "$out" --no-progress > "$out.log" 2>&1
  fi
}
( run 0 disdain ) &
( for m in smm aps lsd lsd-disco upside; do run 1 "$m"; done ) &
wait
