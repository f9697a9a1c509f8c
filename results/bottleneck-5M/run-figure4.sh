#!/usr/bin/env bash
# Figure 4 at the paper's budget: DISCO-DANCE and DIAYN on Bottleneck at 5M, one new seed (3) each,
# one after the other on one core (~1 h each). Their 5M runs in results/bottleneck/ (seeds 0-2)
# predate rollouts.npz, which the skills figure draws. The sweep records both runs in sweep.json,
# where `discodance plot results/bottleneck-5M` finds them (the figure draws each method's lowest
# seed that can be drawn); rerunning skips finished runs and resumes the others.
# Usage: bash results/bottleneck-5M/run-figure4.sh CORE
set -euo pipefail
cd "$(dirname "$0")/../.."
taskset -c "${1:-0}" discodance sweep --methods disco-dance,diayn --envs maze/bottleneck --seeds 1 --first-seed 3 \
    --workers 1 --no-progress --out results/bottleneck-5M
