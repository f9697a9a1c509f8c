"""The command line: ``discodance train | finetune | eval | plot | video | sweep | table | bench``."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from discodance.core import rundir
from discodance.core.errors import EXIT_INTERRUPTED, ConfigError, DiscoDanceError, RunInterrupted
from discodance.core.rundir import CONFIG, EVAL, SELECTION, SWEEP, os_error

_TRAIN_DEFAULTS = {"env": "maze/bottleneck", "method": "disco-dance"}


def _pin(cpus: str) -> None:
    """Confine this process (all its threads, and those started later) to ``cpus``."""
    try:
        wanted = {int(c) for part in cpus.split(",") for c in _span(part)}
    except ValueError:
        raise DiscoDanceError(f"--cpus takes a list like 0 or 0,1 or 0-3, got {cpus!r}") from None
    if not hasattr(os, "sched_setaffinity"):
        raise DiscoDanceError("--cpus needs CPU affinity, which this platform does not offer (Linux does); "
                              "leave it out")
    have = os.sched_getaffinity(0)
    missing = sorted(wanted - have)
    if missing:
        raise DiscoDanceError(f"--cpus {cpus}: CPU {missing[0]} is not one this process may use "
                              f"({_spans(sorted(have))}); pick among those")
    tasks = os.listdir("/proc/self/task") if os.path.isdir("/proc/self/task") else [0]
    for tid in tasks:  # (every thread started so far; later ones inherit the mask)
        try:
            os.sched_setaffinity(int(tid), wanted)
        except OSError as err:
            raise DiscoDanceError(f"cannot pin to CPUs {sorted(wanted)}: {err}") from None


def _span(part: str):
    lo, dash, hi = part.partition("-")
    lo, hi = int(lo), int(hi if dash else lo)
    if lo < 0 or hi < lo or hi - lo > 65536:
        raise ValueError(part)
    return range(lo, hi + 1)


def _spans(cpus: list[int]) -> str:
    """[0, 1, 2, 5] -> '0-2,5'."""
    parts, start = [], None
    for i, c in enumerate(cpus):
        start = c if start is None else start
        if i + 1 == len(cpus) or cpus[i + 1] != c + 1:
            parts.append(f"{start}-{c}" if c != start else f"{c}")
            start = None
    return ",".join(parts)


def cmd_train(args) -> int:
    from discodance import api
    from discodance.config import apply_overrides, defaults, field_docs

    if args.list_settings or args.print_config:
        from discodance.presets import resolve, sources
        overrides = apply_overrides({}, args.set or [])
        env, method = args.env or _TRAIN_DEFAULTS["env"], args.method or _TRAIN_DEFAULTS["method"]
        cfg = resolve(env, method, overrides)
        if args.print_config:
            print(cfg.to_json())
            return 0
        if args.env is None and args.method is None and not overrides:  # every setting of every method
            values = defaults()
            for name, doc in field_docs().items():
                print(f"{name} = {values[name]!r}\n    {doc}")
            return 0
        values, origin, docs = cfg.to_flat(), sources(env, method, overrides), field_docs()
        print(f"the settings of {cfg.method}{'+' + cfg.variant if cfg.variant else ''} on {cfg.env}, and where each "
              f"comes from (default, preset: the paper's for this method and environment, variant, set: --set)")
        for name, value in values.items():
            print(f"{name} = {value!r}  [{origin[name]}]\n    {docs.get(name, '')}")
        return 0
    if args.list_envs:
        from discodance.envs import known_envs, patterns
        print("\n".join(known_envs() + patterns()) + "\n(docs/environments.md)")
        return 0
    if args.resume:
        _check_resume_flags(args)
        trainer = api.reopen(args.resume, steps=args.steps)
        _print_resumed(trainer, args.resume)
        if trainer.cfg.task:  # a finetuning run (discodance finetune)
            _print_finetune(trainer.train(progress=not args.no_progress))
            return 0
    else:
        overrides = apply_overrides({}, args.set or [])
        for flag, key in (("steps", "steps"), ("checkpoint_every", "checkpoint_every")):
            if getattr(args, flag) is not None:
                overrides[key] = getattr(args, flag)
        seeds = overrides.pop("seeds", None) if args.seeds is None else args.seeds
        trainer = api.start(args.env or _TRAIN_DEFAULTS["env"], args.method or _TRAIN_DEFAULTS["method"],
                            out=args.out, seeds=1 if seeds is None else seeds, seed=overrides.pop("seed", 0),
                            **overrides)
        if trainer.restarted:  # the same run, stopped before its first checkpoint: started again
            _print_resumed(trainer, trainer.run.dir)
        else:
            cfg = trainer.cfg
            print(f"run directory: {trainer.run.dir}  ({cfg.method} on {cfg.env}, {cfg.seeds} seed(s), "
                  f"{cfg.steps:,} env steps each)", file=sys.stderr)
        note = long_run_note(trainer.cfg)
        if note:
            print(note, file=sys.stderr)
    return _train_and_report(trainer, args)


# The update's FLOPs at width 1,024 and batch 512 (the Ant preset's, docs/performance.md), what one
# CPU core of the development machine sustains on it, and the rest of an env step there (acting,
# stepping, the replay): a run's time on a CPU, roughly (the machine's speed varies 3x by day).
_UPDATE_FLOPS, _CPU_FLOPS, _STEP_SECONDS = 22.4e9, 100e9, 0.4e-3


def long_run_note(cfg) -> str | None:
    """A line for a run that will take an hour or more on this machine's CPU, naming the way out;
    None on a GPU or for a shorter run. The estimate scales the update's measured FLOPs by width and batch."""
    import jax
    if jax.default_backend() != "cpu":
        return None
    per_update = _UPDATE_FLOPS * (cfg.batch_size / 512) * (cfg.hidden_dim / 1024) ** 2
    hours = cfg.steps * cfg.seeds * (per_update / cfg.update_every / _CPU_FLOPS + _STEP_SECONDS) / 3600
    if hours < 0.5:
        return None
    level = cfg.env.partition("/")[0]
    way_out = (" The CPU preset of these environments is `+cpu` (docs/presets.md)." if level in ("ant", "dmc") and
               cfg.hidden_dim > 128 else " A shorter run: --steps N.")
    when = f"{hours:.1f} hours" if hours < 10 else f"{hours:,.0f} hours" if hours < 48 else f"{hours / 24:,.0f} days"
    return (f"note: on this CPU this run will take roughly {when} ({cfg.steps:,} env steps x {cfg.seeds} seed(s), width "
            f"{cfg.hidden_dim}, batch {cfg.batch_size}); Ctrl-C stops it at a checkpoint.{way_out}")


def _train_and_report(trainer, args) -> int:
    if trainer.done():
        print("this run already reached its budget", file=sys.stderr)
    summary = trainer.train(progress=not args.no_progress)
    _print_summary(summary)
    from discodance.report import run_figures
    from discodance.training.trainer import load_rollouts
    figures = run_figures(trainer.run, load_rollouts(trainer.run), trainer.run.dir)
    print(f"wrote {trainer.run.dir / EVAL}, " + ", ".join(str(f) for f in figures))
    return 0


def _print_resumed(trainer, run_dir) -> None:
    if trainer.provenance_changed and not trainer.restarted:  # (a restart from step 0 has nothing to round)
        print(f"note: {run_dir} last ran with other software or hardware ({'; '.join(trainer.provenance_changed)}): "
              f"it goes on, but rounds differently from a run never interrupted (docs/runs.md, \"Resume\")",
              file=sys.stderr)
    if trainer.restarted:
        print(f"{run_dir} has no checkpoint (it stopped before its first): starting it again from env step 0 with "
              f"its config.json", file=sys.stderr)
    else:
        print(f"resuming {run_dir} at env step {int(trainer.env_steps.min()):,}", file=sys.stderr)


def cmd_finetune(args) -> int:
    from discodance.config import apply_overrides
    from discodance.training import finetune

    overrides = apply_overrides({}, args.set or [])
    if args.steps is not None and args.steps < 1:
        raise ConfigError(f"--steps must be a positive number of env steps, got {args.steps}")
    if args.init_critic:
        overrides["init_critic"] = args.init_critic
    out = args.out or Path("runs") / (f"{Path(args.from_dir).name}-{args.task}-{'scratch' if args.scratch else 'finetune'}"
                                      f"-{time.strftime('%Y%m%d-%H%M%S')}")
    trainer = finetune.start(args.from_dir, args.task, out, steps=args.steps, scratch=args.scratch, overrides=overrides)
    cfg = trainer.cfg
    print(f"run directory: {trainer.run.dir}  ({'SCRATCH' if args.scratch else cfg.method} on {cfg.env}, task "
          f"{cfg.task}, {cfg.seeds} seed(s), {cfg.steps:,} env steps each; skills "
          f"{', '.join(str(c) for c in json.loads((trainer.run.dir / SELECTION).read_text())['chosen'])})",
          file=sys.stderr)
    _print_finetune(trainer.train(progress=not args.no_progress))
    return 0


def _print_finetune(summary: dict) -> None:
    for seed, ret, steps in zip(summary["seeds"], summary["return"], summary["env_steps"]):
        print(f"seed {seed}: return {ret:8.2f} after {steps:,} env steps")
    print(f"{summary['init']} {summary['method']} on {summary['task']}: return {summary['mean']:.2f} +- "
          f"{summary['std']:.2f} over {len(summary['seeds'])} seed(s)")
    for name, protocol in summary["protocols"].items():
        reached = (f"; reached the goal: {sum(s is not None for s in protocol['reached_at'])}/{len(summary['seeds'])}"
                   if "reached_at" in protocol else "")
        print(f"  {name} actions: {protocol['mean']:.2f} +- {protocol['std']:.2f}{reached}")


def _check_resume_flags(args) -> None:
    """On --resume the run's config.json holds every setting: a flag that names another value
    than the run's is refused (only --steps may raise the budget); one that repeats it is fine."""
    from discodance.config import apply_overrides
    from discodance.presets import split_method
    from discodance.training.trainer import read_config

    if args.out is not None:
        raise ConfigError("--out cannot be given with --resume: the run stays in its directory")
    cfg = read_config(args.resume)
    have = cfg.to_flat()
    asked = dict(apply_overrides({}, args.set or []))
    if args.env is not None:
        asked["env"] = args.env
    if args.method is not None:
        method, variant = split_method(args.method)
        asked.update(method=method, variant=variant or "")
    for flag in ("seeds", "checkpoint_every"):
        if getattr(args, flag) is not None:
            asked[flag] = getattr(args, flag)
    changed = [f"{key}={value!r} (the run has {have.get(key)!r})" for key, value in asked.items()
               if have.get(key) != value]
    if changed:
        raise ConfigError(f"{', '.join(changed)}: a run's settings cannot change on resume (its config.json holds "
                          f"them); only --steps can raise the budget. Start a new run with another --out instead")


def _print_summary(summary: dict) -> None:
    if summary["mean"] is None:
        print(f"{summary['method']} on {summary['env']}: {len(summary['seeds'])} seed(s) at "
              f"{', '.join(f'{s:,}' for s in summary['env_steps'])} env steps (no coverage metric for this environment)")
        return
    for seed, cov, b, n, steps in zip(summary["seeds"], summary["coverage"], summary["buckets"],
                                      summary["n_skills"], summary["env_steps"]):
        print(f"seed {seed}: coverage {cov:6.2f}% ({b}/{summary['reachable_buckets']} buckets), "
              f"{n} skills, {steps:,} env steps")
    print(f"{summary['method']} on {summary['env']}: coverage {summary['mean']:.2f} +- {summary['std']:.2f} "
          f"over {len(summary['seeds'])} seed(s)")
    for name, protocol in summary.get("protocols", {}).items():
        print(f"  {name} actions: {protocol['mean']:.2f} +- {protocol['std']:.2f} "
              f"({', '.join(f'{c:.1f}' for c in protocol['coverage'])})")


def cmd_eval(args) -> int:
    from discodance.training.trainer import at_episode_length, build_engine, evaluate, load_state, open_run, write_eval

    if args.run_dir.exists() and not args.run_dir.is_dir():
        raise DiscoDanceError(f"{args.run_dir} is a file, not a run directory")
    out = args.run_dir if args.out is None else args.out
    if out.exists() and not out.is_dir():
        raise DiscoDanceError(f"--out {out} is a file; give a folder for its eval.json and rollouts.npz")
    if args.episodes is not None and args.episodes < 1:
        raise ConfigError(f"--episodes must be at least 1 rollout per skill, got {args.episodes}")
    _refuse_finetuning(args.run_dir, "eval")
    rundir.writable(out)  # before the evaluation, which ends by writing there
    run = open_run(args.run_dir, lock=args.out is None, checkpoint=True)  # its own result: no training beside it
    try:
        if args.episodes is not None or args.deterministic:
            changes = {"eval_episodes": run.cfg.eval_episodes if args.episodes is None else args.episodes,
                       "eval_deterministic": args.deterministic or run.cfg.eval_deterministic}
            run.cfg = run.cfg.replace(**changes).validated()
            run.engine = build_engine(run.cfg, run.env)
        state, meta = load_state(run)
        if args.episode_length is not None and args.episode_length != run.env.episode_length:
            _refuse_own_eval_at_another_length(args, run.env.episode_length)
            run = at_episode_length(run, args.episode_length)
        out.mkdir(parents=True, exist_ok=True)
        summary = write_eval(run, state, evaluate(run, state, meta["chunk"]), out)
    finally:
        run.close()
    _print_summary(summary)
    print(f"wrote {out / EVAL}")
    return 0


def _refuse_own_eval_at_another_length(args, trained: int) -> None:
    """The run's eval.json is its result at its own horizon: another horizon's goes beside it."""
    if args.out is None or args.out.resolve() == args.run_dir.resolve():
        raise ConfigError(f"{args.run_dir} trained with {trained}-step episodes; its eval.json is its result at that "
                          f"length. Give --out FOLDER for an evaluation at {args.episode_length} steps")


def _check_out_folder(out) -> None:
    if out is not None:
        if Path(out).exists() and not Path(out).is_dir():
            raise DiscoDanceError(f"--out {out} is a file; give a folder (it is created if missing)")
        rundir.writable(Path(out))


def cmd_plot(args) -> int:
    from discodance import report
    from discodance.training.trainer import load_rollouts, open_run

    _check_out_folder(args.out)
    for d in args.run_dirs:
        if not Path(d).is_dir():
            raise DiscoDanceError(f"{d} is not a folder: give run directories, or a sweep's or finetuning's folder")

    if len(args.run_dirs) == 1 and not (args.run_dirs[0] / CONFIG).exists():
        finetuning = report.finetune_figures(args.run_dirs[0], Path(args.out or args.run_dirs[0]))
        if finetuning is not None:
            print("wrote " + ", ".join(str(path) for path in finetuning))
            return 0
    if len(args.run_dirs) == 1 and (args.run_dirs[0] / SWEEP).exists():
        for path in report.sweep_figures(args.run_dirs[0], Path(args.out or args.run_dirs[0])):
            print(f"wrote {path}")
        return 0
    folder = args.run_dirs[0]
    if len(args.run_dirs) == 1 and not (folder / CONFIG).exists() and any(folder.rglob(CONFIG)):
        found = len(list(folder.rglob(CONFIG)))
        print(f"nothing to draw yet: {folder} is a folder of {found} run(s) with no finished finetuning run and no "
              f"sweep.json; `discodance plot RUN` draws one run, `discodance table {folder}` tabulates them")
        return 0
    for d in args.run_dirs:
        _refuse_finetuning(d, "plot")
    runs = [open_run(d) for d in args.run_dirs]
    if len(runs) > 1 and not args.out:
        raise DiscoDanceError("comparing several runs needs --out FOLDER for the joint coverage curve")
    for run in runs:
        out = Path(args.out or run.dir) if len(runs) == 1 else run.dir
        for path in report.run_figures(run, load_rollouts(run), out):
            print(f"wrote {path}")
    if len(runs) > 1:
        print(f"wrote {report.compare_figure(runs, Path(args.out))}")
    return 0


def _refuse_finetuning(run_dir: Path, command: str) -> None:
    """A finetuning run has returns, not coverage: point ``eval`` and ``plot`` to what it has."""
    from discodance.training.trainer import read_config
    if (Path(run_dir) / CONFIG).exists() and read_config(run_dir).task:
        raise DiscoDanceError(f"{run_dir} is a finetuning run: its evaluations are in its returns.csv and eval.json "
                              f"(`discodance train --resume {run_dir}` continues it); `discodance {command}` is for "
                              f"pretraining runs, and `discodance table` / `plot` on the folder above it draws "
                              f"the finetuning tables and figures")


def cmd_sweep(args) -> int:
    from discodance import sweep

    specs = sweep.expand(args.methods.split(","), args.envs.split(","), args.seeds, args.seeds_per_run, args.steps,
                         args.set, args.first_seed)
    backend = (sweep.RayBackend(args.address, args.workers) if args.backend == "ray"
               else sweep.LocalBackend(args.workers))
    result = sweep.run_sweep(specs, args.out, backend, progress=not args.no_progress)
    print(f"sweep {args.out}: {len(result['done'])} of {len(specs)} runs complete "
          f"({len(result['skipped'])} already were), {len(result['failed'])} failed"
          + (f", {len(result['busy'])} in use by another process" if result["busy"] else ""))
    for spec, code, log in result["failed"]:
        print(f"  failed: {spec.relpath} (exit {code}), " + (f"log {log}" if isinstance(log, Path) else f"{log}"))
    for spec in result["busy"]:
        print(f"  in use by another process, left to it: {spec.relpath}")
    if result["stopped"]:
        print(f"sweep interrupted: {len(result['interrupted'])} running run(s) stopped, each at its last "
              f"checkpoint; run the same command again to go on")
        return EXIT_INTERRUPTED
    return 1 if result["failed"] else 0


def cmd_table(args) -> int:
    from discodance import report
    from discodance.eval import tables

    if args.at is not None and args.at < 1:
        raise DiscoDanceError(f"--at must be a positive number of env steps, got {args.at}")
    if not Path(args.sweep_dir).is_dir():
        raise DiscoDanceError(f"{args.sweep_dir} is not a folder; give the folder that holds the runs")
    _check_out_folder(args.out)
    cells = tables.collect(args.sweep_dir, at=args.at)
    mean_cells = tables.collect(args.sweep_dir, at=args.at, actions="policy-mean")
    finetuning = report.finetune_tables(args.sweep_dir)
    if finetuning:
        out = Path(args.out or args.sweep_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "finetune.md").write_text(finetuning + "\n")
        print(f"{finetuning}\n\nwrote {out / 'finetune.md'}")
        if not cells and not mean_cells:
            return 0
    if not cells and not mean_cells:
        found = "no evaluations (coverage.csv) below it" if args.at else "no finished runs (no eval.json below it)"
        raise DiscoDanceError(f"{args.sweep_dir} holds {found}")
    printed, written = report.coverage_tables(cells, mean_cells, Path(args.out or args.sweep_dir), args.at)
    for text in printed:
        print(text)
    out = Path(args.out or args.sweep_dir)
    print(f"wrote {out}/" + ", ".join(written))
    return 0


def cmd_video(args) -> int:
    from discodance.api import load
    if Path(args.out).exists() and Path(args.out).is_dir():
        raise DiscoDanceError(f"--out {args.out} is a folder; give the video's file name (.gif or .mp4)")
    if Path(args.out).suffix.lower() not in (".gif", ".mp4"):
        raise DiscoDanceError(f"--out {args.out}: a video is a .gif or an .mp4")
    rundir.writable(Path(args.out).parent)
    skills = load(args.run_dir, seed=args.seed)
    chosen = None
    if args.skills:
        try:
            chosen = [int(k) for k in args.skills.split(",")]
        except ValueError:
            raise ConfigError(f"--skills takes skill slots separated by commas, e.g. 0,3,5; got {args.skills!r}") from None
    if args.steps is not None and args.steps < 1:
        raise ConfigError(f"--steps must be at least 1, got {args.steps}")
    path = skills.video(args.out, skills=chosen, steps=args.steps, every=args.every)
    print(f"wrote {path}")
    return 0


def cmd_bench(args) -> int:
    from discodance import bench
    from discodance.config import apply_overrides

    try:
        counts = [int(c) for c in args.seeds.split(",")]
    except ValueError:
        raise ConfigError(f"--seeds takes seed counts separated by commas, e.g. 1,10; got {args.seeds!r}") from None
    if any(c < 1 for c in counts) or args.chunks < 1:
        raise ConfigError(f"--seeds counts and --chunks must be at least 1, got {args.seeds} and {args.chunks}")
    bench.run(args.env, args.method, counts, chunks=args.chunks, overrides=apply_overrides({}, args.set or []))
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse's parser, whose errors are one line like every other error of discodance."""

    def error(self, message):
        self.exit(2, f"discodance: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    from discodance.methods import METHODS
    parser = _Parser(prog="discodance", description="Unsupervised skill discovery: DISCO-DANCE "
                     "and its baselines, on JAX.")
    from discodance import __version__
    parser.add_argument("--version", action="version", version=f"discodance {__version__}")
    parser.add_argument("--cpus", help="pin the process to these CPUs (e.g. 0 or 0-1); on small machines one "
                                       "process per core is fastest")
    parser.add_argument("--import", dest="imports", action="append", metavar="MODULE",
                        help="a Python module that a gym/<module>:<id> environment of a run directory may import "
                             "(a run's files are data: nothing they name is imported unless named here)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("train", help="train skills (the paper's preset for the method and environment)")
    p.add_argument("--env", help=f"maze/empty|y|w|s|bottleneck, maze/<map file>, numpy-maze/<the same>, "
                                 f"ant/empty|u|pi, dmc/<task> (cheetah_run, quadruped_walk, ...), gym/<Gymnasium id> "
                                 f"(--list-envs; default {_TRAIN_DEFAULTS['env']})")
    p.add_argument("--method", help=f"{', '.join(METHODS[:-1])} or {METHODS[-1]}, optionally with a +variant, e.g. "
                                    f"disco-dance+no-random-walk (default {_TRAIN_DEFAULTS['method']})")
    p.add_argument("--seeds", type=int, help="seeds trained together in this process (default 1)")
    p.add_argument("--steps", type=int, help="env-step budget per seed (default: the paper's)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="any setting; see --list-settings")
    p.add_argument("--out", type=Path, help="run directory (default runs/<env>-<method>-<time>)")
    p.add_argument("--resume", type=Path, metavar="DIR", help="continue the run in DIR from its last checkpoint "
                                                              "(with --steps: raise its budget)")
    p.add_argument("--checkpoint-every", dest="checkpoint_every", type=int, help="env steps between checkpoints")
    p.add_argument("--no-progress", action="store_true", help="no progress display")
    p.add_argument("--list-settings", action="store_true",
                   help="list every setting this run would use (with --env, --method, --set), where its value comes "
                        "from and what it means")
    p.add_argument("--print-config", dest="print_config", action="store_true",
                   help="print the config.json this run would write, and exit")
    p.add_argument("--list-envs", action="store_true", help="list every environment name")
    p.set_defaults(fn=cmd_train)

    p = sub.add_parser("finetune", help="put a pretrained run's skill to work on a downstream task "
                                        "(docs/finetuning.md); resume with `train --resume DIR`")
    p.add_argument("--from", dest="from_dir", type=Path, required=True, metavar="RUN",
                   help="the pretrained run directory (its checkpoint)")
    p.add_argument("--task", required=True, help="a DMC task of the run's domain (e.g. cheetah_flip), or goal "
                                                 "on an Ant maze")
    p.add_argument("--steps", type=int, help="finetuning env steps per seed (default: 100k on DMC, 1M on Ant)")
    p.add_argument("--scratch", action="store_true", help="SCRATCH: the same networks from a fresh initialisation")
    p.add_argument("--init-critic", dest="init_critic", choices=("trunk", "all-but-last"),
                   help="what of the pretrained critic to keep (default trunk, URLB's)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="any setting of the finetuning run")
    p.add_argument("--out", type=Path, help="run directory (default runs/<run>-<task>-finetune-<time>)")
    p.add_argument("--no-progress", action="store_true", help="no progress display")
    p.set_defaults(fn=cmd_finetune)

    p = sub.add_parser("eval", help="coverage per seed, mean +- std, written to DIR/eval.json (or --out FOLDER)")
    p.add_argument("run_dir", type=Path, help="the run directory")
    p.add_argument("--episodes", type=int, help="rollouts per skill (default: the run's eval_episodes)")
    p.add_argument("--deterministic", action="store_true", help="act with the policy mean")
    p.add_argument("--episode-length", dest="episode_length", type=int, metavar="T",
                   help="rollouts of T steps instead of the run's episode length, to compare runs trained at "
                        "different lengths under one horizon (needs --out)")
    p.add_argument("--out", type=Path, metavar="FOLDER",
                   help="write eval.json and rollouts.npz here instead of into the run (whose eval.json "
                        "is its result, read by `discodance table`)")
    p.set_defaults(fn=cmd_eval)

    p = sub.add_parser("plot", help="skills figure and coverage curve as PNG; several runs: one joint curve")
    p.add_argument("run_dirs", type=Path, nargs="+", metavar="DIR",
                   help="run directories, a sweep's folder, or a folder of finetuning runs")
    p.add_argument("--out", type=Path, help="folder for the figures (default: the run directory); with several "
                                            "runs, where the joint coverage curve goes")
    p.set_defaults(fn=cmd_plot)

    p = sub.add_parser("sweep", help="many runs: methods x environments x seeds, local processes or Ray")
    p.add_argument("--methods", required=True, help="comma-separated, e.g. disco-dance,diayn,disco-dance+no-random-walk")
    p.add_argument("--envs", required=True, help="comma-separated, e.g. maze/y,maze/bottleneck")
    p.add_argument("--seeds", type=int, default=3, help="seeds per (method, env), counted from --first-seed (default 3)")
    p.add_argument("--first-seed", dest="first_seed", type=int, default=0,
                   help="start the seeds here instead of 0, e.g. to add seed 3 alone (default 0)")
    p.add_argument("--seeds-per-run", dest="seeds_per_run", type=int,
                   help="seeds vmapped in one run (default: all of them)")
    p.add_argument("--steps", type=int, help="env-step budget per seed (default: the paper's)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="a setting for every run")
    p.add_argument("--out", type=Path, required=True, help="the sweep directory")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local processes, one per core (default), or tasks on a Ray cluster")
    p.add_argument("--address", help="Ray: address of an existing cluster (default: start a local one)")
    p.add_argument("--workers", type=int, help="runs at once (default: one per core)")
    p.add_argument("--no-progress", action="store_true", help="no status line")
    p.set_defaults(fn=cmd_sweep)

    p = sub.add_parser("table", help="the paper's Table 1(a) and Table 2 from a sweep, next to its numbers")
    p.add_argument("sweep_dir", type=Path, help="the folder whose runs (at any depth) the tables read")
    p.add_argument("--out", type=Path, help="folder for table1/2 .md and .tex (default: the sweep directory)")
    p.add_argument("--at", type=int, metavar="STEPS",
                   help="read every run (finished or not) at this budget from its coverage.csv")
    p.set_defaults(fn=cmd_table)

    p = sub.add_parser("video", help="a video of a run's skills (MuJoCo environments, Gymnasium ones that render)")
    p.add_argument("run_dir", type=Path, help="the run directory (its last checkpoint)")
    p.add_argument("--out", type=Path, required=True, help="the video file: .gif, or .mp4 where ffmpeg is installed")
    p.add_argument("--skills", help="skill slots side by side, e.g. 0,3,5 (default: the first 10)")
    p.add_argument("--steps", type=int, help="steps of each skill (default: the episode length)")
    p.add_argument("--every", type=int, default=2, help="a frame every this many steps (default 2)")
    p.add_argument("--seed", type=int, help="the seed whose policy acts (default: the run's first)")
    p.set_defaults(fn=cmd_video)

    p = sub.add_parser("bench", help="training throughput and its share of the machine's matmul rate")
    p.add_argument("--env", default="maze/bottleneck", help="the environment (default maze/bottleneck)")
    p.add_argument("--method", default="disco-dance", help="the method, with a +variant (default disco-dance)")
    p.add_argument("--seeds", default="1,10", help="seed counts to measure, e.g. 1,10")
    p.add_argument("--chunks", type=int, default=2, help="timed chunks of check_every steps (per seed count)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="any setting of the measured runs")
    p.set_defaults(fn=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exit:  # --help, or a malformed command line (its one line printed)
        return exit.code if isinstance(exit.code, int) else 2
    try:
        if args.cpus:
            _pin(args.cpus)
        from discodance.envs.gym import trust_module
        for module in args.imports or []:
            trust_module(module)
        return args.fn(args)
    except DiscoDanceError as err:
        print(f"discodance: error: {err}", file=sys.stderr)
        return 2
    except RunInterrupted as err:
        print(f"discodance: {err}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print("discodance: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader went away (`discodance ... | head`): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # (no second error at exit)
        return 141
    except OSError as err:  # the file system's: a permission, a full disk (a training's own says what it saved)
        print(f"discodance: error: {os_error(err)}", file=sys.stderr)
        return 2


def _drop_working_directory() -> None:
    """Under ``python -m discodance.cli`` the working directory heads the import path, so a module
    lying there (a file in a downloaded run directory) would shadow what the CLI imports later."""
    if sys.path and os.path.abspath(sys.path[0] or ".") == os.getcwd():
        del sys.path[0]


if __name__ == "__main__":
    _drop_working_directory()
    sys.exit(main())
