"""Numbers from run directories: coverage per seed at a budget, mean and spread."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from discodance.core.rundir import COVERAGE, read_table


def evaluations(run_dir: str | Path) -> dict[int, list[tuple[int, float]]]:
    """Every evaluation of each seed, in training order: {seed: [(env steps, coverage), ...]}."""
    return evaluations_of(read_table(Path(run_dir) / COVERAGE))


def evaluations_of(rows: list[dict]) -> dict[int, list[tuple[int, float]]]:
    """``evaluations`` from coverage.csv rows (of one run or several)."""
    by_seed: dict[int, list[tuple[int, float]]] = {}
    for row in rows:
        by_seed.setdefault(row["seed"], []).append((row["env_steps"], row["coverage"]))
    # by env steps, keeping the training order among evaluations at the same steps
    return {seed: sorted(evals, key=lambda e: e[0]) for seed, evals in sorted(by_seed.items())}


def at_budget(evals: list[tuple[int, float]], steps: int) -> tuple[int, float]:
    """The evaluation for a budget of ``steps`` env steps: the first at or after ``steps`` (a
    run trained for ``steps`` evaluates at the end of the chunk that reaches them), or the last
    one if the seed never got there. A seed evaluated again at the same steps (it reached its
    budget while the run's other seeds went on) counts at its last evaluation there, as in
    eval.json."""
    reached = next((e[0] for e in evals if e[0] >= steps), evals[-1][0])
    return [e for e in evals if e[0] == reached][-1]


def mean_std(values) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof 1; 0 for a single value)."""
    v = np.asarray(list(values), float)
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0


_SKIPPED: set[str] = set()


def skip_broken(run_dir: Path, err: Exception) -> None:
    """Name a run that cannot be read (once per process) and go on with the others."""
    if str(run_dir) not in _SKIPPED:
        _SKIPPED.add(str(run_dir))
        print(f"discodance: skipping {run_dir}: {err}", file=sys.stderr)
