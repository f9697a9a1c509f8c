#!/usr/bin/env bash
# Seeds 3-5 of the Table 1(a) cells whose checkpoints were gone before the policy-mean protocol
# could be evaluated (docs/reproduction.md, "Table 1(a) under the one protocol"): the same preset and budget
# (2M), into the same sweep as seeds-3-5 beside the cell's seeds-0-2, so each cell gets 6 seeds
# sampled and 3 under the policy mean (the final evaluation of a run reports both). One sweep after the other on core ${CORE:-0}, in the
# order the table needs them (APS on S and DIAYN on W first: their sampled cells are the ones
# more than a paper std above the paper's); rerun to resume (checkpoints every 100k).
#   bash results/table1-2M/run-policy-mean.sh                 # every cell below
#   bash results/table1-2M/run-policy-mean.sh aps:maze/s      # one
#   PER_RUN=1 bash results/table1-2M/run-policy-mean.sh smm:maze/empty   # one, a run per seed (seeds-3-3, ...):
#       a third of the time each, so a cell can be shared out over cores or afternoons (SMM's 3 seeds
#       together take about 3 h on a slow day)
set -e
CELLS=${*:-aps:maze/s diayn:maze/w diayn:maze/y diayn:maze/s smm:maze/empty aps:maze/empty diayn:maze/empty}
for cell in $CELLS; do
  taskset -c "${CORE:-0}" discodance sweep --methods "${cell%%:*}" --envs "${cell#*:}" --first-seed 3 --seeds 3 \
      --seeds-per-run "${PER_RUN:-3}" --workers 1 --no-progress --out results/table1-2M
done
