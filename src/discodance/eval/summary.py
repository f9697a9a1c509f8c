"""Numbers from run directories: coverage per seed at a budget, mean and spread."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from discodance.train.logger import read_table


def coverage_at(run_dir: str | Path, steps: int) -> dict[int, float]:
    """Each seed's coverage at its last evaluation at or before ``steps`` env steps."""
    best: dict[int, tuple[int, float]] = {}
    for row in read_table(Path(run_dir) / "coverage.csv"):
        if row["env_steps"] <= steps and row["env_steps"] >= best.get(row["seed"], (-1, 0.0))[0]:
            best[row["seed"]] = (row["env_steps"], row["coverage"])
    return {seed: cov for seed, (_, cov) in sorted(best.items())}


def mean_std(values) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof 1; 0 for a single value)."""
    v = np.asarray(list(values), float)
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0
