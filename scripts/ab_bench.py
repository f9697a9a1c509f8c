"""Training throughput of two versions of discodance, measured in turn on one core.

    python scripts/ab_bench.py OLD_SRC NEW_SRC --method diayn [--rounds 10] [--set check_every=2000]

OLD_SRC and NEW_SRC are the ``src`` folders of two checkouts (``git worktree add /tmp/old REV``),
each with ``make_engine`` and its budget argument (this version and later).
Each version runs in a process of its own, both on core 0: they compile the paper's Bottleneck
preset for ``--method`` (one seed) side by side, then time one chunk each in turn, A B B A A B
..., so that the machine's drift (up to 3x from day to day here, and ±10% from minute to
minute) falls on both alike. Prints each side's median env steps/s and the
median, min and max of the per-round ratio NEW/OLD.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys

WORKER = r"""
import os, sys, time
os.sched_setaffinity(0, {0})
import jax, jax.numpy as jnp, numpy as np
from discodance.config import apply_overrides
from discodance.presets import resolve
from discodance.training.engine import make_engine
from discodance.training.trainer import make_env
cfg = resolve("maze/bottleneck", sys.argv[1], {**apply_overrides({}, sys.argv[2:]), "seeds": 1})
engine = make_engine(cfg, make_env(cfg))
keys = jnp.stack([jax.random.PRNGKey(0)])
state = engine.warmup(engine.init(keys, jnp.full((1,), cfg.steps, jnp.int32)))
if getattr(cfg.guide, "grow", getattr(cfg, "grow", False)):  # a guide in place, timed with the guide reward (either config layout)
    state, _ = engine.grow(state, jnp.ones((1,), bool), keys)
state, _ = engine.chunk(state)
jax.block_until_ready(state)
print("ready", flush=True)
for _ in sys.stdin:
    start = np.asarray(state.env_steps).copy()
    t0 = time.perf_counter()
    state, _ = engine.chunk(state)
    jax.block_until_ready(state)
    print(float((np.asarray(state.env_steps) - start).mean()) / (time.perf_counter() - t0), flush=True)
"""


def start(src: str, method: str, settings: list[str]) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": src}
    return subprocess.Popen([sys.executable, "-c", WORKER, method, *settings], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env, cwd="/")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--method", default="disco-dance")
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    procs = {"old": start(args.old, args.method, args.set), "new": start(args.new, args.method, args.set)}
    for proc in procs.values():
        if proc.stdout.readline().strip() != "ready":
            sys.exit("a worker failed before it was ready")
    rates = {"old": [], "new": []}
    for r in range(args.rounds):
        for side in (("old", "new") if r % 2 == 0 else ("new", "old")):
            procs[side].stdin.write("go\n")
            procs[side].stdin.flush()
            rates[side].append(float(procs[side].stdout.readline()))
    for proc in procs.values():
        proc.stdin.close()
        proc.wait()
    ratios = [n / o for n, o in zip(rates["new"], rates["old"])]
    print(f"{args.method}: old {statistics.median(rates['old']):,.0f}, new {statistics.median(rates['new']):,.0f} "
          f"env steps/s (medians of {args.rounds} rounds); new/old per round: median {statistics.median(ratios):.3f}, "
          f"min {min(ratios):.3f}, max {max(ratios):.3f}")


if __name__ == "__main__":
    main()
