"""The host loop: runs compiled chunks, grows skill sets, evaluates, logs and checkpoints.

A run is a directory (docs/runs.md). The loop works in chunks of ``check_every`` training
steps; after each it checks the growth rule, and on schedule evaluates coverage and writes
a checkpoint. Everything the loop decides depends only on the state and the chunk index,
so a run resumed from a checkpoint continues exactly as if it had never stopped.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import signal
import sys
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from discodance import compat, envs, methods
from discodance.config import Config
from discodance.core import provenance, rundir
from discodance.core.errors import CheckpointError, ConfigError, RunFileError, RunInterrupted, TrainingDiverged
from discodance.core.rundir import CONFIG, EVAL, ROLLOUTS, os_error
from discodance.core.types import actions_name
from discodance.eval.coverage import BINS, coverage_counts, observed_extent
from discodance.training import checkpoint as ckpt
from discodance.training import memory
from discodance.training.engine import Engine, make_engine
from discodance.training.logger import RunLog

# fold_in tags that separate the random streams of a seed
_INIT, _GROW, _EVAL = 0, 1, 2


@dataclass
class Run:
    """A run directory with its config, environment and compiled engine."""

    dir: Path
    cfg: Config
    env: object
    engine: Engine
    lock: rundir.RunLock | None = None  # held while this process writes the run

    @property
    def seeds(self) -> list[int]:
        return [self.cfg.seed + i for i in range(self.cfg.seeds)]

    def keys(self, purpose: int, chunk: int = 0):
        return seed_keys(self.cfg, purpose, chunk)

    def close(self) -> None:
        if self.lock is not None:
            self.lock.release()


def make_env(cfg: Config, run_dir: Path | None = None, trusted: bool = True):
    """The run's environment. ``run_dir``: the run it is opened from (a drawn maze is read from
    the run's own copy, checked against its hash). ``trusted=False``: the config was read from a
    run directory, so a Gymnasium module it names is imported only if the user named it too."""
    maze_file = None
    if run_dir is not None and envs.drawn_maze(cfg.env) and (Path(run_dir) / rundir.MAZE).exists():
        maze_file = Path(run_dir) / rundir.MAZE
        digest = rundir.sha256(maze_file)
        if cfg.maze_sha256 and digest != cfg.maze_sha256:
            raise CheckpointError(f"{maze_file} was changed after the run began (its SHA-256 is {digest[:12]}..., the "
                                  f"run's config.json records {cfg.maze_sha256[:12]}...): the run would go on in "
                                  f"another maze. Restore the file, or train the new map as a new run")
    return envs.make(cfg.env, episode_length=cfg.episode_length or None, action_range=cfg.action_range or None,
                     ant_gear=cfg.ant_gear or None, env_kwargs=cfg.env_kwargs, position=cfg.position,
                     coverage_range=cfg.coverage_range, task=cfg.task, trusted=trusted, maze_file=maze_file)


def build_engine(cfg: Config, env) -> Engine:
    """The run's program, refused before anything is compiled if it could not fit in memory."""
    engine = make_engine(cfg, env)
    memory.check(engine, seed_keys(cfg, _INIT), budgets(cfg))
    return engine


def budgets(cfg: Config):
    """Every seed's env-step budget, as the training state holds it."""
    return jnp.full((cfg.seeds,), cfg.steps, jnp.int32)


def seed_keys(cfg: Config, purpose: int, chunk: int = 0):
    """One key per seed for ``purpose`` (init, growth, evaluation) at ``chunk``."""
    return jnp.stack([jax.random.fold_in(jax.random.fold_in(jax.random.PRNGKey(cfg.seed + i), purpose), chunk)
                      for i in range(cfg.seeds)])


def read_config(run_dir: Path) -> Config:
    path = Path(run_dir) / CONFIG
    if Path(run_dir).exists() and not Path(run_dir).is_dir():
        raise CheckpointError(f"{run_dir} is a file, not a run directory")
    if not path.exists():
        raise CheckpointError(f"{run_dir} is not a run directory (no {CONFIG}); train one with "
                              f"`discodance train --out {run_dir}`")
    values = rundir.read_json(path)
    try:
        return Config.from_dict(values)
    except ConfigError as err:
        raise CheckpointError(f"{path} cannot be read by this version of discodance: {err}") from None


def open_run(run_dir: str | Path, lock: bool = False, checkpoint: bool = False, env=None) -> Run:
    """Open an existing run directory (for resume, eval and plot); ``lock``: for writing;
    ``checkpoint``: its checkpoint, if any, checked against its config before anything is
    built; ``env``: the environment object the run trained on (by default made from its name).
    The run's files are data: its config names no code that opening it would import."""
    run_dir = Path(run_dir)
    cfg = read_config(run_dir)
    if env is None:
        env = make_env(cfg, run_dir, trusted=False)
    elif env.name != cfg.env:
        raise ConfigError(f"{run_dir} trained on {cfg.env}, and the environment given is {env.name}")
    path = ckpt.find(run_dir) if checkpoint else None
    if path is not None:
        check_writer(path, ckpt.read_meta(path), cfg)
    engine = build_engine(cfg, env)
    held = rundir.RunLock(run_dir).acquire() if lock else None
    return Run(dir=run_dir, cfg=cfg, env=env, engine=engine, lock=held)


def new_run(cfg: Config, run_dir: str | Path, again: bool = False, env=None) -> Run:
    """Create a run directory, lock it and write its resolved config (a drawn maze: its copy,
    the run's own from then on). ``again``: the directory may hold a run that stopped before its
    first checkpoint, which this one replaces. ``env``: an environment object to train on
    (by default made from the config's name)."""
    run_dir = Path(run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise ConfigError(f"--out {run_dir} is a file; give a folder for the run (it is created if missing)")
    if again and (ckpt.find(run_dir) is not None or (run_dir / EVAL).exists()):
        again = False  # (it has saved work: not to be replaced)
    if (run_dir / CONFIG).exists() and not again:
        raise ConfigError(f"{run_dir} already holds a run; continue it with `discodance train --resume {run_dir}` "
                          f"or choose another --out")
    given = env is not None
    env = env if given else make_env(cfg)  # fail on a bad env or setting before creating anything
    engine = build_engine(cfg, env)
    rundir.writable(run_dir)
    source = None if given else envs.drawn_maze(cfg.env)
    run_dir.mkdir(parents=True, exist_ok=True)
    held = rundir.RunLock(run_dir).acquire()
    try:
        if (run_dir / CONFIG).exists() and not again:  # another process made it in the meantime
            raise ConfigError(f"{run_dir} already holds a run; continue it with `discodance train --resume "
                              f"{run_dir}`")
        if source is not None:  # the run's own copy of its map, which a later edit of the source cannot change
            copy = run_dir / rundir.MAZE
            rundir.replace_atomically(copy, lambda f: f.write(source.read_bytes()))
            cfg = cfg.replace(maze_sha256=rundir.sha256(copy))
            env = make_env(cfg, run_dir)
            engine = build_engine(cfg, env)
        rundir.write_text(run_dir / CONFIG, cfg.to_json() + "\n")
        rundir.write_json(run_dir / rundir.PROVENANCE, {"created": provenance.current(), "resumed": []})
    except BaseException:
        held.release()
        raise
    return Run(dir=run_dir, cfg=cfg, env=env, engine=engine, lock=held)


def _provenance(path: Path) -> tuple[dict | None, list, dict | None]:
    """provenance.json's record (None where missing or damaged), its resumes, and its last entry:
    the last resume, else the start."""
    try:
        record = rundir.read_json(path) if path.exists() else None
    except RunFileError:
        record = None
    if not isinstance(record, dict):
        return None, [], None
    resumed = record.get("resumed") if isinstance(record.get("resumed"), list) else []
    last = resumed[-1] if resumed and isinstance(resumed[-1], dict) else record.get("created")
    return record, resumed, last if isinstance(last, dict) else None


def record_resume(run: Run) -> list[str]:
    """Add this process to the run's provenance.json; what changed since the run last ran (its
    versions, machine), empty where nothing did or the run predates the file."""
    path = run.dir / rundir.PROVENANCE
    now = provenance.current()
    record, resumed, last = _provenance(path)
    if record is None or not isinstance(record.get("created"), dict):
        rundir.write_json(path, {"created": None, "resumed": [now]})  # (a damaged record holds no result)
        return []
    rundir.write_json(path, {**record, "resumed": resumed + [now]})
    return provenance.changes(last, now)


def record_end(run: Run, seconds: float, env_steps) -> None:
    """Close this process's entry of provenance.json (the start, or the last resume) with when it
    ended, its wall time and the env steps reached: a run's time survives a copy of its files."""
    path = run.dir / rundir.PROVENANCE
    record, _, last = _provenance(path)
    if last is not None:  # (a missing or damaged record: the next resume replaces it)
        last.update(provenance.ended(seconds, env_steps))
        rundir.write_json(path, record)


# The checkpoint format: 2 records what wrote it (``writer``); 1 (no ``format`` in its metadata) did not.
CHECKPOINT_FORMAT = 2
# Settings that say how long a run is, how it is evaluated and kept, not what its state holds: a
# checkpoint is the same run's whichever of these its config.json now has.
_NOT_LEARNING = ("steps", "variant", "eval_every", "eval_episodes", "eval_deterministic", "checkpoint_every",
                 "maze_sha256", "wandb")


def learning_settings(cfg: Config) -> dict:
    """The settings a checkpoint's state was trained under, by command-line name."""
    return {key: value for key, value in cfg.to_flat().items() if key not in _NOT_LEARNING}


def writer(cfg: Config) -> dict:
    """What a checkpoint records of the run that wrote it (its metadata's ``writer``)."""
    settings = learning_settings(cfg)
    digest = hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()
    return {"format": CHECKPOINT_FORMAT, "method": cfg.method, "env": cfg.env, "settings_sha256": digest,
            "settings": settings}


def check_writer(path: Path, meta: dict, cfg: Config) -> None:
    """Refuse a checkpoint another run's config wrote, naming the settings that differ (a
    checkpoint of format 1 records nothing and is taken as the config's)."""
    found = meta.get("writer")
    if not isinstance(found, dict):
        if meta.get("format", 1) > CHECKPOINT_FORMAT:
            raise CheckpointError(f"{path} was written by a newer version of discodance (format {meta['format']}); "
                                  f"upgrade discodance to read it")
        return
    if found.get("format", CHECKPOINT_FORMAT) > CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path} was written by a newer version of discodance (format {found['format']}); "
                              f"upgrade discodance to read it")
    have = learning_settings(cfg)
    written = {compat.current_name(key): value for key, value in (found.get("settings") or {}).items()}
    differ = [f"{key}={written[key]!r} in the checkpoint, {have[key]!r} in config.json"
              for key in sorted(have) if key in written and written[key] != have[key]]
    if differ:
        shown = "; ".join(differ[:4]) + (f"; and {len(differ) - 4} more" if len(differ) > 4 else "")
        raise CheckpointError(f"{path} was written by another run than {path.parent / CONFIG} describes ({shown}): "
                              f"restore that run's config.json, or start a new run")


def load_state(run: Run):
    """The run's latest checkpointed state and metadata."""
    path = ckpt.find(run.dir)
    if path is None:
        raise CheckpointError(f"{run.dir} has no checkpoint yet; train it first (or wait for the first "
                              f"checkpoint, every {run.cfg.checkpoint_every} steps)")
    check_writer(path, ckpt.read_meta(path), run.cfg)
    template = jax.eval_shape(run.engine.init, run.keys(_INIT), budgets(run.cfg))
    state, meta = ckpt.load(path, template)
    return state._replace(budget=budgets(run.cfg)), meta  # the config's: a resume may have raised it


def at_episode_length(run: Run, length: int) -> Run:
    """The run as evaluated with rollouts of ``length`` steps: its environment and engine rebuilt at
    that episode length, for a state loaded with the run's own (the policy is not conditioned on time,
    so it acts on past the length it trained at)."""
    if length < 1:  # (0 would mean the environment's own length)
        raise ConfigError(f"episode_length must be at least 1 step, got {length}")
    # (update_every only trains: capped so that a short horizon is not refused for it)
    cfg = run.cfg.replace(episode_length=length, update_every=min(run.cfg.update_every, length)).validated()
    env = make_env(cfg, run.dir, trusted=False)
    return dataclasses.replace(run, cfg=cfg, env=env, engine=build_engine(cfg, env))


def evaluate(run: Run, state, chunk: int) -> dict:
    """Coverage per seed from ``eval_episodes`` rollouts of every active skill, under both
    protocols (``core/types.py: ACTIONS``, same resets): ``protocols`` holds each one's coverage and
    buckets; ``coverage``, ``buckets`` and ``positions`` are the run's own (``eval_deterministic``)."""
    evaluated = run.engine.evaluate(state, run.keys(_EVAL, chunk))
    active = np.asarray(state.skills.active)
    measured = run.env.coverage_buckets(BINS) is not None  # (DMC has no coverage: NaN)
    evaluated = {name: np.asarray(positions) for name, positions in evaluated.items()}
    extent = run.env.extent
    if measured and extent is None:  # no stated range: the one this evaluation observed, for every protocol
        extent = observed_extent([p[i][active[i]] for p in evaluated.values() for i in range(len(run.seeds))])
    protocols = {}
    for name, positions in evaluated.items():
        counts = [coverage_counts(run.env, positions[i][active[i]], extent=extent) if measured else (0, 0)
                  for i in range(len(run.seeds))]
        visited, reachable = np.array([c[0] for c in counts]), counts[0][1]
        cov = 100.0 * visited / reachable if measured else np.full(len(run.seeds), np.nan)
        protocols[name] = {"coverage": cov, "buckets": visited, "positions": positions}
    own = protocols[actions_of(run.cfg)]
    return {"coverage": own["coverage"], "buckets": own["buckets"], "reachable": reachable,
            "extent": extent if measured else None,
            "positions": own["positions"], "active": active,
            "protocols": {name: {k: v for k, v in p.items() if k != "positions"} for name, p in protocols.items()}}


def actions_of(cfg: Config) -> str:
    """The protocol whose coverage is a run's own (coverage.csv, eval.json's top level)."""
    return actions_name(cfg.eval_deterministic)


class Trainer:
    def __init__(self, run: Run, state, meta: dict):
        self.run, self.cfg, self.state = run, run.cfg, state
        self.chunk = meta["chunk"]
        self.next_eval = meta["next_eval"]
        self.next_checkpoint = meta["next_checkpoint"]
        self.last_checkpoint_steps = meta.get("env_steps")
        self.saved_chunk = meta["chunk"] if "env_steps" in meta else None  # the chunk of the last checkpoint
        self._stop_requested = False
        self._last_eval = (None, None)  # (chunk, result) of the last evaluation
        self.restarted = False  # a resume that found no checkpoint and began again at step 0
        self.provenance_changed: list[str] = []  # a resume's versions or machine that differ from the last
        self.began = time.monotonic()  # this process's part of the run, for provenance.json

    @classmethod
    def start(cls, cfg: Config, run_dir, env=None) -> "Trainer":
        """A new run of ``cfg`` in ``run_dir`` (``env``: an environment object to train on)."""
        run = new_run(cfg, run_dir, env=env)
        try:
            return cls._from_step_zero(run)
        except BaseException:
            run.close()
            raise

    @classmethod
    def _from_step_zero(cls, run: Run, restart: bool = False) -> "Trainer":
        """A run's training from its first step (``restart``: its directory's tables of an
        earlier start that never checkpointed are cleared)."""
        cfg = run.cfg
        state = run.engine.init(run.keys(_INIT), budgets(cfg))
        if run.engine.warmup_episodes:
            state = run.engine.warmup(state)
        meta = {"chunk": 0, "next_eval": cfg.eval_every, "next_checkpoint": cfg.checkpoint_every}
        trainer = cls(run, state, meta)
        trainer.restarted = restart
        trainer.log = RunLog(run.dir, run.seeds, resume_after_chunk=0 if restart else None,
                             resume_steps=[0] * len(run.seeds) if restart else None, cfg=cfg)
        return trainer

    @classmethod
    def resume(cls, run_dir, steps: int | None = None, env=None) -> "Trainer":
        """Continue a run from its last checkpoint; ``steps`` raises its budget. A run stopped
        before its first checkpoint starts again from step 0 (``restarted``). Every check and
        load comes before the first write, so a command that fails changes nothing."""
        run = open_run(run_dir, lock=True, checkpoint=True, env=env)
        try:
            if steps is not None and steps < run.cfg.steps:
                raise ConfigError(f"--steps {steps:,} is below the run's budget of {run.cfg.steps:,}; a budget "
                                  f"can only grow on resume")
            raised = run.cfg.replace(steps=steps).validated() if steps is not None else run.cfg
            for table in rundir.TABLES:  # a malformed table is named before anything is written
                rundir.read_table(run.dir / table)
            if ckpt.find(run.dir) is None:
                state = meta = None
            else:
                state, meta = load_state(run)
            if raised is not run.cfg:
                run.cfg = raised  # the engine stays: the budget is data of the state
                rundir.write_text(run.dir / CONFIG, run.cfg.to_json() + "\n")
            if state is None and run.cfg.task:  # its start (the pretrained networks, the skill chosen) was lost
                how = f"--from {run.cfg.init_from}" if run.cfg.init_from else "--from RUN --scratch"
                raise CheckpointError(f"{run.dir} is a finetuning run that stopped before its first checkpoint; start "
                                      f"it again: `discodance finetune {how} --task {run.cfg.task} --out {run.dir}`")
            changed = record_resume(run)
            if state is None:
                trainer = cls._from_step_zero(run, restart=True)
                trainer.provenance_changed = changed
                return trainer
            state = state._replace(budget=budgets(run.cfg))
        except BaseException:
            run.close()
            raise
        trainer = cls(run, state, meta)
        trainer.provenance_changed = changed
        trainer.log = RunLog(run.dir, run.seeds, resume_after_chunk=meta["chunk"], resume_steps=meta["env_steps"],
                             cfg=run.cfg)
        return trainer

    # ------------------------------------------------------------------ the loop
    @property
    def env_steps(self) -> np.ndarray:
        return np.asarray(self.state.env_steps)

    def done(self) -> bool:
        return bool((self.env_steps >= self.cfg.steps).all())

    def train(self, progress: bool = True) -> dict:
        """Train to the budget; returns the final evaluation."""
        display = Progress(self.cfg, enabled=progress)
        previous = signal.signal(signal.SIGINT, self._on_interrupt)
        # a launcher may have blocked SIGINT, and children inherit the mask (Ray's workers do)
        if hasattr(signal, "pthread_sigmask"):  # not on Windows
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        try:
            while not self.done():
                self._train_chunk()
                progress_steps = int(self.env_steps.min())
                if progress_steps >= self.next_eval or self.done():
                    self._evaluate_and_log()
                    self.next_eval = _next_multiple(progress_steps, self.cfg.eval_every)
                display.update(self.env_steps, getattr(self, "last_coverage", None),
                               np.asarray(self.state.skills.n_active))
                stop = self._stop_requested  # read once: an interrupt arriving after this waits a chunk
                if progress_steps >= self.next_checkpoint or self.done() or stop:
                    self.next_checkpoint = _next_multiple(progress_steps, self.cfg.checkpoint_every)
                    self.save()
                if stop:
                    raise KeyboardInterrupt
            if self.saved_chunk != self.chunk:  # every run ends with a checkpoint, so it can be extended
                self.save()
            summary = self.final_evaluation()
            record_end(self.run, time.monotonic() - self.began, self.env_steps)
            return summary
        except KeyboardInterrupt:
            raise RunInterrupted(f"interrupted: {self.saved()}") from None
        except OSError as err:
            raise RunFileError(f"{os_error(err)}; {self.saved()}") from None
        finally:
            signal.signal(signal.SIGINT, previous)
            display.close()
            self.log.close()
            self.run.close()

    def saved(self) -> str:
        """What of the run is safe on disk, and how to go on."""
        where = self.run.dir
        if self.last_checkpoint_steps is None:
            return (f"no checkpoint was written yet, so nothing of this training was saved; `discodance train "
                    f"--resume {where}` starts it again from step 0")
        return (f"the last checkpoint, at env step {min(self.last_checkpoint_steps):,}, is kept in {where}; "
                f"`discodance train --resume {where}` continues from it")

    def _on_interrupt(self, signum, frame):
        if self._stop_requested:  # a second Ctrl-C: stop now
            raise KeyboardInterrupt
        self._stop_requested = True
        print("\ninterrupt: finishing this chunk and writing a checkpoint (Ctrl-C again to stop at once)",
              file=sys.stderr)

    def _train_chunk(self) -> None:
        engine = self.run.engine
        self.state, metrics = engine.chunk(self.state)
        self.chunk += 1
        metrics = {k: np.asarray(v) for k, v in metrics.items()}
        self._check_finite(metrics)
        self.log.train(self.chunk, metrics)
        need = np.asarray(engine.needs_growth(self.state))
        if need.any():
            self.state, info = engine.grow(self.state, jnp.asarray(need), self.run.keys(_GROW, self.chunk))
            n_skills, steps = np.asarray(self.state.skills.n_active), np.asarray(self.state.env_steps)
            for i in np.nonzero(need)[0]:
                self.log.growth(self.chunk, self.run.seeds[i], int(steps[i]), int(info["guide"][i]),
                                int(n_skills[i]), int(info["search_steps"][i]))

    def _check_finite(self, metrics: dict) -> None:
        for name, values in metrics.items():
            bad = ~np.isfinite(values)
            if bad.any():
                seed = self.run.seeds[int(np.argmax(bad))]
                kept = (f"the last checkpoint (env step {max(self.last_checkpoint_steps)}) is kept in {self.run.dir}"
                        if self.last_checkpoint_steps else "no checkpoint was written yet")
                raise TrainingDiverged(
                    f"training diverged: {name} is {values[bad][0]} for seed {seed} in chunk {self.chunk}; "
                    f"{kept}. Lower the learning rate (--set lr=...) and start again, or resume to retry.")

    def _evaluate(self) -> dict:
        return evaluate(self.run, self.state, self.chunk)

    def _evaluate_and_log(self) -> dict:
        result = self._evaluate()
        self.log.coverage(self.chunk, self.env_steps, result["coverage"], result["buckets"], result["reachable"])
        self.last_coverage, self._last_eval = result["coverage"], (self.chunk, result)
        return result

    def _final_result(self) -> dict:
        """The evaluation of the last chunk: the loop's own at the budget (its keys depend on the
        chunk alone, so evaluating again would repeat it), else a fresh one (a run resumed done)."""
        chunk, result = self._last_eval
        return result if chunk == self.chunk else self._evaluate()

    def save(self) -> None:
        steps = [int(s) for s in self.env_steps]
        meta = {"chunk": self.chunk, "next_eval": self.next_eval, "next_checkpoint": self.next_checkpoint,
                "env_steps": steps, "seeds": self.run.seeds, "time": time.time(), "writer": writer(self.cfg)}
        ckpt.save(self.run.dir, jax.device_get(self.state), meta)
        self.last_checkpoint_steps, self.saved_chunk = steps, self.chunk

    def final_evaluation(self) -> dict:
        return write_eval(self.run, self.state, self._final_result())


def write_eval(run: Run, state, result: dict, out: Path | None = None) -> dict:
    """Write ``eval.json`` (coverage per seed, mean and std under the run's protocol, and under
    each protocol in ``protocols``; docs/runs.md) and the rollouts behind it
    (``rollouts.npz``, for figures without the checkpoint) into ``out`` (default: the run
    directory, whose eval.json is the run's result); return the summary."""
    out = Path(out or run.dir)
    save_rollouts(out, skill_rollouts(run, state, result))
    own = protocol_summary(result)
    summary = {
        "env": run.cfg.env, "method": run.cfg.method,
        "seeds": run.seeds, "env_steps": [int(s) for s in np.asarray(state.env_steps)],
        "coverage": own["coverage"], "buckets": own["buckets"], "reachable_buckets": int(result["reachable"]),
        "coverage_range": coverage_range(run, result.get("extent")),
        "mean": own["mean"], "std": own["std"],
        "n_skills": [int(n) for n in np.asarray(result["active"]).sum(-1)],
        "eval_episodes": run.cfg.eval_episodes, "deterministic": run.cfg.eval_deterministic,
        "horizon": methods.get(run.cfg.method).eval_horizon(run.cfg), "episode_length": int(run.env.episode_length),
        "protocols": {name: protocol_summary(p) for name, p in result.get("protocols", {}).items()},
    }
    rundir.write_json(out / EVAL, summary)  # last: a sweep takes eval.json for "done"
    return summary


def coverage_range(run: Run, extent) -> dict | None:
    """eval.json's record of the buckets' range: x, y and where it came from ('environment' for
    the mazes; for a Gymnasium position 'stated', 'bounds' or 'observed', envs/gym.py)."""
    if extent is None:
        return None
    source = (run.env.sim.range_source if run.env.sim is not None else None) or "environment"
    return {"x": [float(v) for v in extent[0]], "y": [float(v) for v in extent[1]], "source": source}


def protocol_summary(result: dict) -> dict:
    """One protocol's coverage per seed, buckets, mean and sample std, as eval.json holds them."""
    cov = np.asarray(result["coverage"], float)
    if not np.isfinite(cov).all():  # an environment without coverage: null in eval.json
        return {"coverage": [None] * len(cov), "buckets": [int(b) for b in result["buckets"]], "mean": None, "std": None}
    return {"coverage": [round(float(c), 4) for c in cov], "buckets": [int(b) for b in result["buckets"]],
            "mean": round(float(cov.mean()), 4), "std": round(float(cov.std(ddof=1)) if len(cov) > 1 else 0.0, 4)}


def skill_rollouts(run: Run, state, result: dict) -> dict:
    """What a skills figure draws: every slot's evaluation rollouts, which slots are skills,
    each seed's guide (-1: none, as for every method without guidance), coverage and env steps."""
    guides = np.where(np.asarray(state.skills.has_guide), np.asarray(state.skills.guide), -1)
    return {"positions": np.asarray(result["positions"]), "active": np.asarray(result["active"]), "guides": guides,
            "coverage": np.asarray(result["coverage"], float), "env_steps": np.asarray(state.env_steps)}


def save_rollouts(folder: Path, rollouts: dict) -> None:
    # float16 positions halve the file; they are drawn, never measured (coverage is in eval.json)
    arrays = {**rollouts, "positions": rollouts["positions"].astype(np.float16)}
    rundir.replace_atomically(Path(folder) / ROLLOUTS, lambda f: np.savez_compressed(f, **arrays))


def load_rollouts(run: Run) -> dict:
    """The rollouts of the run's last evaluation: from ``rollouts.npz``, or, for a run
    evaluated before that file existed, evaluated afresh from its checkpoint."""
    path = run.dir / ROLLOUTS
    if path.exists():
        try:
            with np.load(path) as data:
                rollouts = {k: data[k] for k in data.files}
            rollouts["positions"] = rollouts["positions"].astype(np.float32)
            return rollouts
        except (OSError, ValueError, KeyError, zipfile.BadZipFile) as err:
            raise CheckpointError(f"{path} is unreadable ({err}); delete it and run `discodance eval "
                                  f"{run.dir}` to write it again from the checkpoint") from None
    if ckpt.find(run.dir) is None:
        raise CheckpointError(f"{run.dir} has neither {ROLLOUTS} nor a checkpoint, so its skills cannot be "
                              f"drawn; `discodance eval {run.dir}` where its checkpoint is writes {ROLLOUTS}")
    state, meta = load_state(run)
    return skill_rollouts(run, state, evaluate(run, state, meta["chunk"]))


def _next_multiple(value: int, every: int) -> int:
    return (value // every + 1) * every


class Progress:
    """A progress bar on a terminal; a log line every 30 s otherwise (files, CI)."""

    def __init__(self, cfg: Config, enabled: bool = True):
        self.cfg, self.enabled = cfg, enabled
        self.tty = sys.stderr.isatty()
        self.start = time.time()
        self.start_steps = None
        self.last_line = 0.0
        self.bar = None
        if enabled and self.tty:
            from tqdm import tqdm
            self.bar = tqdm(total=cfg.steps, unit="step", unit_scale=True, dynamic_ncols=True,
                            desc=f"{cfg.method} {cfg.env}", file=sys.stderr)

    def update(self, env_steps, coverage, n_skills) -> None:
        if not self.enabled:
            return
        done = int(min(env_steps.min(), self.cfg.steps))
        if self.start_steps is None:
            self.start_steps, self.start = done, time.time()
            return
        elapsed = max(time.time() - self.start, 1e-9)
        rate = (done - self.start_steps) / elapsed
        cov = "-" if coverage is None else f"{np.mean(coverage):.1f}"
        skills = f"{n_skills.min()}" if n_skills.min() == n_skills.max() else f"{n_skills.min()}-{n_skills.max()}"
        if self.bar is not None:
            self.bar.n = done
            self.bar.set_postfix_str(f"{rate:,.0f} steps/s, coverage {cov}%, skills {skills}", refresh=True)
        elif time.time() - self.last_line > 30 or done >= self.cfg.steps:
            self.last_line = time.time()
            eta = (self.cfg.steps - done) / rate if rate > 0 else math.inf
            print(f"[{100 * done / self.cfg.steps:5.1f}%] {done:,}/{self.cfg.steps:,} env steps | {rate:,.0f} steps/s"
                  f" per seed | ETA {_duration(eta)} | coverage {cov}% | skills {skills}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    seconds = int(seconds)
    h, m, s = seconds // 3600, seconds % 3600 // 60, seconds % 60
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"
