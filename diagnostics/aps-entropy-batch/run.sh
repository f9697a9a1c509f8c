#!/usr/bin/env bash
# Diagnostic (not a table cell): is APS's S cell above the paper's (87.7 ± 3.6 against
# 80.2 ± 5.9, sampled) because its particle entropy seeks neighbours among the update's 64
# states? APS on S with URLB's 1,024 (`aps.entropy_batch=1024`, k = 10 as the paper's maze
# preset), one seed per run, 500k env steps (the larger batch costs ~3x per step: the feature
# net runs on 16x the states); compare with the default batch at the same budget,
# `discodance table results --at 500000`. The same command on a second core shares the runs out.
#   CORE=0 bash diagnostics/aps-entropy-batch/run.sh
#   CORE=1 bash diagnostics/aps-entropy-batch/run.sh
set -e
cd "$(dirname "$0")/../.."
taskset -c "${CORE:-0}" discodance sweep --methods aps --envs maze/s --seeds ${SEEDS:-3} --seeds-per-run 1 \
    --steps 500000 --set aps.entropy_batch=1024 --workers 1 --no-progress --out diagnostics/aps-entropy-batch
