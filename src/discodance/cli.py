"""The command line: ``discodance train | eval | plot | bench``."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from discodance.errors import DiscoDanceError

_TRAIN_DEFAULTS = {"env": "maze/bottleneck", "method": "disco-dance"}


def _pin(cpus: str) -> None:
    """Confine this process (all its threads, and those started later) to ``cpus``."""
    try:
        wanted = {int(c) for part in cpus.split(",") for c in _span(part)}
    except ValueError:
        raise DiscoDanceError(f"--cpus takes a list like 0 or 0,1 or 0-3, got {cpus!r}") from None
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), wanted)
        except OSError as err:
            raise DiscoDanceError(f"cannot pin to CPUs {sorted(wanted)}: {err}") from None


def _span(part: str):
    lo, _, hi = part.partition("-")
    return range(int(lo), int(hi or lo) + 1)


def cmd_train(args) -> int:
    from discodance.errors import ConfigError
    from discodance.presets import resolve
    from discodance.train.config import apply_overrides, field_docs
    from discodance.train.trainer import Trainer

    if args.list_settings:
        from discodance.train.config import Config
        defaults = Config().to_dict()
        for name, doc in field_docs().items():
            print(f"{name} = {defaults[name]!r}\n    {doc}")
        return 0
    if args.resume:
        ignored = [f"--{f}" for f in ("env", "method", "seeds", "out", "checkpoint_every", "set")
                   if getattr(args, f) not in (None, [], _TRAIN_DEFAULTS.get(f))]
        if ignored:
            raise ConfigError(f"{', '.join(ignored)} cannot change a run on resume (its config.json holds them); "
                              f"only --steps can raise the budget")
        trainer = Trainer.resume(args.resume, steps=args.steps)
        print(f"resuming {args.resume} at env step {int(trainer.env_steps.min()):,}", file=sys.stderr)
    else:
        overrides = apply_overrides({}, args.set or [])
        for flag, key in (("seeds", "seeds"), ("steps", "steps"), ("checkpoint_every", "checkpoint_every")):
            if getattr(args, flag) is not None:
                overrides[key] = getattr(args, flag)
        cfg = resolve(args.env, args.method, overrides)
        out = args.out or Path("runs") / f"{cfg.env.replace('/', '-')}-{cfg.method}-{time.strftime('%Y%m%d-%H%M%S')}"
        trainer = Trainer.start(cfg, out)
        print(f"run directory: {trainer.run.dir}  ({cfg.method} on {cfg.env}, {cfg.seeds} seed(s), "
              f"{cfg.steps:,} env steps each)", file=sys.stderr)
    if trainer.done():
        print("this run already reached its budget", file=sys.stderr)
    summary = trainer.train(progress=not args.no_progress)
    _print_summary(summary)
    from discodance.train.trainer import write_figures
    figures = write_figures(trainer.run, trainer.state, trainer.last_result, trainer.run.dir)
    print(f"wrote {trainer.run.dir / 'eval.json'}, " + ", ".join(str(f) for f in figures))
    return 0


def _print_summary(summary: dict) -> None:
    for seed, cov, b, n, steps in zip(summary["seeds"], summary["coverage"], summary["buckets"],
                                      summary["n_skills"], summary["env_steps"]):
        print(f"seed {seed}: coverage {cov:6.2f}% ({b}/{summary['reachable_buckets']} buckets), "
              f"{n} skills, {steps:,} env steps")
    print(f"{summary['method']} on {summary['env']}: coverage {summary['mean']:.2f} +- {summary['std']:.2f} "
          f"over {len(summary['seeds'])} seed(s)")


def cmd_eval(args) -> int:
    from discodance.train.trainer import evaluate, load_state, open_run, write_eval

    run = open_run(args.run_dir)
    if args.episodes or args.deterministic:
        from discodance.train.engine import make_engine
        changes = {"eval_episodes": args.episodes or run.cfg.eval_episodes,
                   "eval_deterministic": args.deterministic or run.cfg.eval_deterministic}
        run.cfg = run.cfg.replace(**changes)
        run.engine = make_engine(run.cfg, run.env)
    state, meta = load_state(run)
    summary = write_eval(run, evaluate(run, state, meta["chunk"]), state.env_steps)
    _print_summary(summary)
    print(f"wrote {run.dir / 'eval.json'}")
    return 0


def cmd_plot(args) -> int:
    from discodance.eval import plots
    from discodance.train.logger import read_table
    from discodance.train.trainer import evaluate, load_state, open_run, write_figures

    runs = [open_run(d) for d in args.run_dirs]
    if len(runs) > 1 and not args.out:
        raise DiscoDanceError("comparing several runs needs --out FOLDER for the joint coverage curve")
    for run in runs:
        state, meta = load_state(run)
        out = Path(args.out or run.dir) if len(runs) == 1 else run.dir
        for path in write_figures(run, state, evaluate(run, state, meta["chunk"]), out):
            print(f"wrote {path}")
    if len(runs) > 1:
        curves = {f"{r.cfg.method} {r.dir.name}": read_table(r.dir / "coverage.csv") for r in runs}
        path = plots.compare_coverage(curves, Path(args.out) / "coverage.png",
                                      title=f"state coverage on {runs[0].cfg.env} (mean ± std over seeds)")
        print(f"wrote {path}")
    return 0


def cmd_bench(args) -> int:
    from discodance import bench
    from discodance.train.config import apply_overrides

    counts = [int(c) for c in args.seeds.split(",")]
    bench.run(args.env, args.method, counts, chunks=args.chunks, overrides=apply_overrides({}, args.set or []))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="discodance", description="Unsupervised skill discovery: DISCO-DANCE "
                                     "and its baselines, on JAX.")
    parser.add_argument("--cpus", help="pin the process to these CPUs (e.g. 0 or 0-1); on small machines one "
                                       "process per core is fastest")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("train", help="train skills (the paper's preset for the method and environment)")
    p.add_argument("--env", default=_TRAIN_DEFAULTS["env"], help="maze/empty|y|w|s|bottleneck or maze/<map file>")
    p.add_argument("--method", default=_TRAIN_DEFAULTS["method"], help="disco-dance or diayn")
    p.add_argument("--seeds", type=int, help="seeds trained together in this process (default 1)")
    p.add_argument("--steps", type=int, help="env-step budget per seed (default: the paper's)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="any setting; see --list-settings")
    p.add_argument("--out", type=Path, help="run directory (default runs/<env>-<method>-<time>)")
    p.add_argument("--resume", type=Path, metavar="DIR", help="continue the run in DIR from its last checkpoint "
                                                              "(with --steps: raise its budget)")
    p.add_argument("--checkpoint-every", dest="checkpoint_every", type=int, help="env steps between checkpoints")
    p.add_argument("--no-progress", action="store_true", help="no progress display")
    p.add_argument("--list-settings", action="store_true", help="list every setting with its default and meaning")
    p.set_defaults(fn=cmd_train)

    p = sub.add_parser("eval", help="coverage per seed, mean +- std, written to DIR/eval.json")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--episodes", type=int, help="rollouts per skill (default: the run's eval_episodes)")
    p.add_argument("--deterministic", action="store_true", help="act with the policy mean")
    p.set_defaults(fn=cmd_eval)

    p = sub.add_parser("plot", help="skills figure and coverage curve as PNG; several runs: one joint curve")
    p.add_argument("run_dirs", type=Path, nargs="+", metavar="DIR")
    p.add_argument("--out", type=Path, help="folder for the figures (default: the run directory); with several "
                                            "runs, where the joint coverage curve goes")
    p.set_defaults(fn=cmd_plot)

    p = sub.add_parser("bench", help="training throughput and its share of the machine's matmul rate")
    p.add_argument("--env", default="maze/bottleneck")
    p.add_argument("--method", default="disco-dance")
    p.add_argument("--seeds", default="1,10", help="seed counts to measure, e.g. 1,10")
    p.add_argument("--chunks", type=int, default=2, help="timed chunks of check_every steps (per seed count)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE")
    p.set_defaults(fn=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.cpus:
            _pin(args.cpus)
        return args.fn(args)
    except DiscoDanceError as err:
        print(f"discodance: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("discodance: interrupted; completed work is in the last checkpoint "
              "(continue with `discodance train --resume DIR`)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
