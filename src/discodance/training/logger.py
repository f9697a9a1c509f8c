"""What a run writes as it goes: CSV tables and TensorBoard event files.

* ``metrics.csv``  one row per chunk and seed: losses, rewards, skills, env steps
* ``coverage.csv`` one row per evaluation and seed: coverage %, buckets visited
* ``events.csv``   one row per growth of the skill set: the guide chosen, the new size
* ``tb/seed_<i>/`` TensorBoard events, one run per seed (``tensorboard --logdir DIR/tb``), where
  tensorboardX is installed
* Weights & Biases, where the run's config names a project (``wandb``): one W&B run per run
  directory, its metrics per seed (``seed_<i>/train/...``, ``seed_<i>/eval/coverage``)

Every table is rewritten atomically (``core/rundir.py``). On resume, rows past the
checkpoint are dropped so the tables match the restored state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from discodance.core import rundir
from discodance.core.extras import available, need


class RunLog:
    def __init__(self, run_dir: Path, seeds: list[int], resume_after_chunk: int | None = None,
                 resume_steps: list[int] | None = None, cfg=None):
        self.dir = Path(run_dir)
        self.seeds = seeds
        if resume_after_chunk is not None:
            for name in rundir.TABLES:
                rundir.truncate_rows(self.dir / name, resume_after_chunk)
        purge = resume_steps or [None] * len(seeds)
        self.writers = [_NoWriter()] * len(seeds)
        if available("tensorboardX"):  # (TensorBoard's events are optional: the CSVs hold every number)
            from tensorboardX import SummaryWriter  # imported here: it is slow to import
            self.writers = [SummaryWriter(str(self.dir / rundir.TENSORBOARD / f"seed_{s}"),
                                          purge_step=None if p is None else p + 1, flush_secs=30)
                            for s, p in zip(seeds, purge)]
        self.wandb = _wandb_run(self.dir, cfg) if cfg is not None and cfg.wandb else None

    def train(self, chunk: int, metrics: dict[str, np.ndarray]) -> None:
        rows = []
        for i, seed in enumerate(self.seeds):
            row = {"chunk": chunk, "seed": seed}
            row.update({k: _scalar(v[i]) for k, v in sorted(metrics.items())})
            rows.append(row)
            step = int(metrics["env_steps"][i])
            for k, v in metrics.items():
                if k != "env_steps":
                    self.writers[i].add_scalar(f"train/{k}", float(v[i]), step)
        rundir.append_rows(self.dir / rundir.METRICS, rows)
        if self.wandb is not None:
            self.wandb.log({f"seed_{row['seed']}/train/{k}": v for row in rows for k, v in row.items()
                            if k not in ("chunk", "seed")} | {"env_steps": int(np.max(metrics["env_steps"]))})

    def coverage(self, chunk: int, env_steps, coverage, buckets, reachable: int) -> None:
        if not np.isfinite(np.asarray(coverage, float)).all():
            return  # an environment without a coverage metric (DMC)
        rows = [{"chunk": chunk, "seed": s, "env_steps": int(env_steps[i]), "coverage": round(float(coverage[i]), 4),
                 "buckets": int(buckets[i]), "reachable": reachable} for i, s in enumerate(self.seeds)]
        rundir.append_rows(self.dir / rundir.COVERAGE, rows)
        for i in range(len(self.seeds)):
            self.writers[i].add_scalar("eval/coverage", float(coverage[i]), int(env_steps[i]))
        if self.wandb is not None:
            self.wandb.log({f"seed_{r['seed']}/eval/coverage": r["coverage"] for r in rows}
                           | {"env_steps": int(np.max(env_steps))})

    def growth(self, chunk: int, seed: int, env_steps: int, guide: int, n_skills: int, search_steps: int) -> None:
        rundir.append_rows(self.dir / rundir.EVENTS, [{"chunk": chunk, "seed": seed, "env_steps": env_steps,
                                                       "guide": guide, "n_skills": n_skills,
                                                       "search_steps": search_steps}])

    def close(self) -> None:
        for w in self.writers:
            w.close()
        if self.wandb is not None:
            self.wandb.finish()


def _wandb_run(run_dir: Path, cfg):
    """The run's W&B run: one per run directory (a resume continues it), its files in the run
    directory (``wandb/``), the config as its settings."""
    import hashlib
    wandb = need("wandb")
    ident = hashlib.sha256(str(run_dir.resolve()).encode()).hexdigest()[:16]
    return wandb.init(project=cfg.wandb, name=run_dir.name, id=ident, resume="allow", dir=str(run_dir),
                      config=cfg.to_flat(), reinit="create_new")


class _NoWriter:
    """TensorBoard's writer where tensorboardX is not installed: writes nothing."""

    def add_scalar(self, *args, **kwargs) -> None:
        pass

    def close(self) -> None:
        pass


def _scalar(v):
    v = np.asarray(v).item()
    return round(v, 6) if isinstance(v, float) else v
