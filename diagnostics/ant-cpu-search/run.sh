#!/usr/bin/env bash
# The search for a CPU protocol on the Ant mazes (docs/reproduction.md, "Ant on a CPU"): short
# runs, 3 seeds vmapped in one process on one core, each changing a few levers from the `cpu`
# preset. One line per cell below: NAME ENV METHOD STEPS SETTINGS...; a cell with an eval.json
# is skipped, one with a checkpoint resumes. Read the results with
#   python scripts/ant_search.py diagnostics/ant-cpu-search
#   CORE=1 bash diagnostics/ant-cpu-search/run.sh            # every cell
#   CORE=1 bash diagnostics/ant-cpu-search/run.sh k10-b0.1   # the cells named
set -e
cd "$(dirname "$0")/../.."
OUT=diagnostics/ant-cpu-search
want=" $* "
while read -r name env method steps settings; do
  [ -z "$name" ] || [ "${name:0:1}" = "#" ] && continue
  [ -n "$*" ] && [ "${want/ $name /}" = "$want" ] && continue
  dir=$OUT/$name
  [ -f "$dir/eval.json" ] && continue
  sets=(); for s in $settings; do sets+=(--set "$s"); done
  if [ -f "$dir/config.json" ]; then
    taskset -c "${CORE:-1}" discodance train --resume "$dir" --no-progress >>"$dir.log" 2>&1
  else
    taskset -c "${CORE:-1}" discodance train --env "$env" --method "$method" --seeds 3 --steps "$steps" \
        "${sets[@]}" --out "$dir" --no-progress >"$dir.log" 2>&1
  fi
done <<'CELLS'
# name            env    method      steps   settings
k10-b0.1-u8       ant/u  diayn+cpu   600000  skills=10 max_skills=10 entropy_coef=0.1 update_every=8 eval_every=100000 checkpoint_every=100000
k10-b0.02-u8      ant/u  diayn+cpu   600000  skills=10 max_skills=10 entropy_coef=0.02 update_every=8 eval_every=100000 checkpoint_every=100000
k10-auto-u8       ant/u  diayn+cpu   600000  skills=10 max_skills=10 entropy_tuning=true entropy_coef=0.1 update_every=8 eval_every=100000 checkpoint_every=100000
# k10-auto-u32 (update_every=32, 1.2M steps) was stopped at 300k: chance accuracy, too few updates
# k10-b0.1-u8-to1.5M (k10-b0.1-u8 resumed with --steps 1500000) stopped at 900k; its checkpoints were lost
k10-b0.1-u2       ant/u  diayn+cpu   400000  skills=10 max_skills=10 entropy_coef=0.1 update_every=2 eval_every=100000 checkpoint_every=100000
dd-k10-b0.1-u2    ant/u  disco-dance+cpu 400000 skills=10 entropy_coef=0.1 update_every=2 eval_every=100000 checkpoint_every=100000
dd-k10-b0.1-u2-e0.3-mean ant/u disco-dance+cpu 400000 skills=10 entropy_coef=0.1 update_every=2 epsilon=0.3 convergence_test=mean eval_every=100000 checkpoint_every=100000
k10-b0.1-u2-800k  ant/u  diayn+cpu   800000  skills=10 max_skills=10 entropy_coef=0.1 update_every=2 eval_every=100000 checkpoint_every=100000
dd-k10-b0.1-u2-e0.3-mean-800k ant/u disco-dance+cpu 800000 skills=10 entropy_coef=0.1 update_every=2 epsilon=0.3 convergence_test=mean eval_every=100000 checkpoint_every=100000
metra-k10-u2      ant/u  metra+cpu   400000  skills=10 max_skills=10 update_every=2 eval_every=100000 checkpoint_every=100000
k10-auto-u2       ant/u  diayn+cpu   400000  skills=10 max_skills=10 entropy_tuning=true entropy_coef=0.01 target_entropy=-0.5 update_every=2 eval_every=100000 checkpoint_every=100000
dd-k10-auto-u2-e0.3-mean ant/u disco-dance+cpu 400000 skills=10 entropy_tuning=true entropy_coef=0.01 target_entropy=-0.5 update_every=2 guide.epsilon=0.3 guide.convergence_test=mean eval_every=100000 checkpoint_every=100000
random-k10        ant/u  random      10000   skills=10 max_skills=10
random-k10-pi     ant/pi random      10000   skills=10 max_skills=10
mdisco-k10-u2-e0.3-mean ant/u metra-disco+cpu 400000 skills=10 update_every=2 guide.epsilon=0.3 guide.convergence_test=mean eval_every=100000 checkpoint_every=100000
metra-k10-u2-pi   ant/pi metra+cpu   400000  skills=10 max_skills=10 update_every=2 eval_every=100000 checkpoint_every=100000
# mdisco-k10-u2-e0.3-mean-pi was not run: at epsilon 0.3 METRA + guide's skills never counted as converged on U
mdisco-k10-u2-e0.2-mean-pi ant/pi metra-disco+cpu 400000 skills=10 update_every=2 guide.epsilon=0.2 guide.convergence_test=mean eval_every=100000 checkpoint_every=100000
lsd-k10-u2        ant/u  lsd+cpu     400000  skills=10 max_skills=10 update_every=2 eval_every=100000 checkpoint_every=100000
k10-b0.1-u1       ant/u  diayn+cpu   300000  skills=10 max_skills=10 entropy_coef=0.1 update_every=1 eval_every=100000 checkpoint_every=100000
k10-b0.1-u4       ant/u  diayn+cpu   600000  skills=10 max_skills=10 entropy_coef=0.1 update_every=4 eval_every=100000 checkpoint_every=100000
dd-k10-b0.1-u4    ant/u  disco-dance+cpu 600000 skills=10 entropy_coef=0.1 update_every=4 eval_every=100000 checkpoint_every=100000
k20-b0.1-u4       ant/u  diayn+cpu   600000  skills=20 max_skills=20 entropy_coef=0.1 update_every=4 eval_every=100000 checkpoint_every=100000
k10-b0.1-u2-t200  ant/u  diayn+cpu   400000  skills=10 max_skills=10 entropy_coef=0.1 update_every=2 episode_length=200 eval_every=100000 checkpoint_every=100000
lsd-k10-auto-u2   ant/u  lsd+cpu     400000  skills=10 max_skills=10 entropy_tuning=true entropy_coef=0.01 target_entropy=-0.5 update_every=2 eval_every=100000 checkpoint_every=100000
# dd-k10-b0.1-u2-e0.3-mean-t200 was not run: T = 200 did not help DIAYN (k10-b0.1-u2-t200)
# dd-k10-b0.1-u2-e0.3-mean-t200 ant/u disco-dance+cpu 400000 skills=10 entropy_coef=0.1 update_every=2 episode_length=200 guide.epsilon=0.3 guide.convergence_test=mean eval_every=100000 checkpoint_every=100000
k10-b0.03-u2      ant/u  diayn+cpu   300000  skills=10 max_skills=10 entropy_coef=0.03 update_every=2 eval_every=100000 checkpoint_every=100000
k20-b0.1-u2       ant/u  diayn+cpu   300000  skills=20 max_skills=20 entropy_coef=0.1 update_every=2 eval_every=100000 checkpoint_every=100000
CELLS
