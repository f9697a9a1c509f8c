"""Numbers from run directories: coverage per seed at a budget, mean and spread."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from discodance.train.logger import read_table


def evaluations_at(run_dir: str | Path, steps: int) -> dict[int, tuple[int, float]]:
    """Each seed's evaluation for a budget of ``steps`` env steps: {seed: (env steps, coverage)}.

    That is the first evaluation at or after ``steps`` (a run trained for ``steps`` evaluates
    at the end of the chunk that reaches them), or the seed's last one if it never got there.
    """
    by_seed: dict[int, list[tuple[int, float]]] = {}
    for row in read_table(Path(run_dir) / "coverage.csv"):
        by_seed.setdefault(row["seed"], []).append((row["env_steps"], row["coverage"]))
    chosen = {}
    for seed, evals in sorted(by_seed.items()):
        evals.sort()
        chosen[seed] = next((e for e in evals if e[0] >= steps), evals[-1])
    return chosen


def mean_std(values) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof 1; 0 for a single value)."""
    v = np.asarray(list(values), float)
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0
