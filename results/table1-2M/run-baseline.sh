#!/usr/bin/env bash
# A baseline at the paper's budget (2M env steps per seed, 3 seeds), into the same sweep as run.sh
# so that `discodance plot` and `discodance table` see it beside DISCO-DANCE and DIAYN: one sweep
# per CORE:MAZES pair, each pinned to its core. Finished cells are skipped; interrupted ones resume
# from their checkpoints (every 100k, and at Ctrl-C). Runs made with it:
#   bash results/table1-2M/run-baseline.sh aps 1:maze/s,maze/w 0:maze/y
#     S first, alone (45-50 min); W and Y ~2.5 h each on a slower machine, over two sessions.
#   bash results/table1-2M/run-baseline.sh aps 0:maze/empty
#     Empty in a later session (~56 min).
#   bash results/table1-2M/run-baseline.sh upside 0:maze/y 1:maze/w
#   bash results/table1-2M/run-baseline.sh upside 0:maze/s 1:maze/empty
#     At 200k UPSIDE's tree has 3-4 skills and covers far less than the paper's UPSIDE; these
#     tested whether the gap is budget (it is). Y and W over two sessions, ~1.5 h in all.
#   bash results/table1-2M/run-baseline.sh smm 0:maze/y 1:maze/w
#     ~90 min in one sitting (~22k env steps/min per run, both running), from zero: the earlier
#     sessions' partial runs (555k, 615k) had lost their checkpoints with the machine.
#   bash results/table1-2M/run-baseline.sh smm 0:maze/s 1:maze/empty
#     ~95 min in a later session (~20k env steps/min per run).
#   bash results/table1-2M/run-baseline.sh metra 0:maze/y; bash results/table1-2M/run-baseline.sh metra-disco 0:maze/y
#     METRA and METRA + guide on Y, one after the other on core 0.
set -e
method=$1; shift
for pair in "$@"; do
  taskset -c "${pair%%:*}" discodance sweep --methods "$method" --envs "${pair#*:}" --seeds 3 \
      --workers 1 --no-progress --out results/table1-2M &
  sleep 10  # staggered: every sweep adds its runs to sweep.json
done
wait
