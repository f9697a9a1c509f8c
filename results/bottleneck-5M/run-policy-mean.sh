#!/usr/bin/env bash
# The Bottleneck cells of Table 1(a) and Table 2 that have no policy-mean evaluation, at the
# paper's budget (5M env steps per seed, the preset's), 3 seeds vmapped per run, one sweep after
# the other on core ${CORE:-0} (~3 h each alone on a core). DISCO-DANCE and its Table 2 ablations
# under the default growth rule (docs/presets.md, "The growth rule"; the cells in
# results/bottleneck/ and results/table2-5M/ ran the paper's text of it) as seeds 0-2; the
# baselines' new seeds beside the ones they have (their checkpoints were gone before the
# policy-mean protocol). The final evaluation of a run reports both protocols. Rerun to resume
# (checkpoints every 100k).
#   CORE=1 bash results/bottleneck-5M/run-policy-mean.sh                 # every cell below
#   CORE=1 bash results/bottleneck-5M/run-policy-mean.sh diayn:4        # one: method:first seed
set -e
cd "$(dirname "$0")/../.."
CELLS=${*:-disco-dance:0 diayn:4 disco-dance+no-random-walk:0 disco-dance+no-guide-coef:0 aps:3 smm:3}
for cell in $CELLS; do
  taskset -c "${CORE:-0}" discodance sweep --methods "${cell%%:*}" --envs maze/bottleneck --first-seed "${cell#*:}" \
      --seeds 3 --workers 1 --no-progress --out results/bottleneck-5M
done
