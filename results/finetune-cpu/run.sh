#!/usr/bin/env bash
# Finetuning at CPU scale (docs/finetuning.md): DISCO-DANCE, DIAYN and SCRATCH, 3 seeds each.
# - DMC: cpu-preset pretraining (width 128, batch 128, 300k env steps; the paper's 1,024, 1,024,
#   2M) on cheetah and quadruped, then 100k finetuning steps (the paper's) on cheetah_run and
#   quadruped_walk;
# - Ant U: goal reaching from the cpu-preset pretraining of results/ant-cpu (run that first),
#   300k finetuning steps (the paper's: 1M from 5M-step snapshots).
# Finetuning takes SAC's entropy coefficient 0.01, not the pretraining's (docs/deviations.md);
# diagnostics/finetune-entropy/ has the cells at the pretraining's.
# One core (CORE, default 0); every step is skipped when done and resumed when interrupted.
#   bash results/finetune-cpu/run.sh            # both parts, DMC first
#   bash results/finetune-cpu/run.sh ant        # one part: dmc or ant
set -e
PARTS=${*:-dmc ant}
CORE=${CORE:-0}
OUT=results/finetune-cpu
on_core() { taskset -c "$CORE" "$@"; }
finetune() {  # finetune FROM TASK OUT [flags...]
  local from=$1 task=$2 out=$3; shift 3
  if [ -f "$out/eval.json" ]; then return; fi
  if [ -f "$out/config.json" ]; then on_core discodance train --resume "$out" --no-progress
  else on_core discodance finetune --from "$from" --task "$task" --out "$out" --no-progress "$@"; fi
}
dmc() {
  on_core discodance sweep --methods disco-dance+cpu,diayn+cpu --envs dmc/cheetah_run,dmc/quadruped_walk --seeds 3 \
      --workers 1 --no-progress --out $OUT/pretrain
  for task in cheetah_run quadruped_walk; do
    for method in disco-dance diayn; do
      finetune $OUT/pretrain/dmc-$task/$method+cpu/seeds-0-2 $task $OUT/dmc/$task/$method
    done
    finetune $OUT/pretrain/dmc-$task/diayn+cpu/seeds-0-2 $task $OUT/dmc/$task/scratch --scratch
  done
}
ant() {
  for method in disco-dance diayn; do
    finetune results/ant-cpu/ant-u/$method+cpu/seeds-0-2 goal $OUT/ant-u/$method --steps 300000
  done
  finetune results/ant-cpu/ant-u/diayn+cpu/seeds-0-2 goal $OUT/ant-u/scratch --steps 300000 --scratch
}
for part in $PARTS; do $part; done
discodance table $OUT && discodance plot $OUT
