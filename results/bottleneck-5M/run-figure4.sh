#!/usr/bin/env bash
# Figure 4 at the paper's budget: DISCO-DANCE and DIAYN on Bottleneck at 5M, one new seed (3) each,
# one after the other on one core (~40 min each). Their 5M runs in results/bottleneck/ (seeds 0-2)
# predate rollouts.npz, which the skills figure draws. Each run is recorded in sweep.json, where
# `discodance plot results/bottleneck-5M` finds it (the figure draws each method's lowest seed
# that can be drawn). Usage: bash results/bottleneck-5M/run-figure4.sh CORE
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
python - <<'PY'
import json, pathlib
path = pathlib.Path("results/bottleneck-5M/sweep.json")
sweep = json.loads(path.read_text())
known = {run["path"] for run in sweep["runs"]}
for method in ("disco-dance", "diayn"):
    run = f"maze-bottleneck/{method}/seeds-3-3"
    if run not in known:
        sweep["runs"].append({"path": run, "method": method, "env": "maze/bottleneck", "first_seed": 3,
                              "seeds": 1, "steps": None, "settings": []})
path.write_text(json.dumps(sweep, indent=2) + "\n")
PY
