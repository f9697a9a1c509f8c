#!/usr/bin/env bash
# Figure 4 at the paper's budget: DISCO-DANCE and DIAYN on Bottleneck at 5M, one new seed (3) each,
# one after the other on one core (~40 min each). Their 5M runs in results/bottleneck/ (seeds 0-2)
# predate rollouts.npz, which the skills figure draws. Usage: bash results/bottleneck-5M/run-figure4.sh CORE
set -euo pipefail
cd "$(dirname "$0")/../.."
core=${1:-0}
for method in disco-dance diayn; do
    out=results/bottleneck-5M/maze-bottleneck/$method/seeds-3-3
    mkdir -p "$(dirname "$out")"
    if [ -f "$out/eval.json" ]; then continue; fi
    if [ -f "$out/checkpoint.npz" ]; then
        taskset -c "$core" discodance train --resume "$out" --no-progress >>"$out.log" 2>&1
    else
        taskset -c "$core" discodance train --env maze/bottleneck --method "$method" --set seed=3 \
            --no-progress --out "$out" >"$out.log" 2>&1
    fi
done
