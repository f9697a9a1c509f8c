"""discodance from Python: train skills, load them, act with them, evaluate them.

    import discodance
    run = discodance.train("maze/bottleneck", "disco-dance", steps=200_000, out="runs/quickstart")
    skills = discodance.load(run)                      # or discodance.load("runs/quickstart")
    action = skills.act(obs, skill=3)                  # one skill's policy mean at obs
    episode = skills.rollout(skill=3)                  # its positions in its own environment
    discodance.evaluate(run)                           # coverage per seed, both protocols

The command line (``discodance train``, ``eval``) is built on these functions. An environment
is a name (``maze/y``, ``ant/u``, ``dmc/cheetah_run``, ``gym/Ant-v5``) or an object: one of
ours (``discodance.envs.make``, ``from_gymnasium``, a ``HostEnv`` over a host simulator), a
Gymnasium environment, or a function that makes one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from discodance import methods
from discodance.agents import sac
from discodance.config import Config, flatten
from discodance.core import rundir
from discodance.core.errors import ConfigError
from discodance.presets import resolve
from discodance.training import checkpoint as ckpt
from discodance.training.trainer import (Run, Trainer, at_episode_length, build_engine, evaluate as evaluate_state,
                                        load_state, open_run, read_config)

PathLike = str | Path


@dataclass
class TrainedRun:
    """A run directory and what its training ended with."""

    dir: Path
    config: Config
    summary: dict = field(default_factory=dict)  # eval.json: coverage per seed under both protocols
    env: Any = None                               # the environment object it trained on, if one was given

    def skills(self, seed: int | None = None) -> "Skills":
        """The run's skills to act with (``load``)."""
        return load(self.dir, env=self.env, seed=seed)


def environment(env) -> Any:
    """An environment object as discodance runs it: ours as it is, a Gymnasium environment (or
    a function that makes one) through the Gymnasium adapter."""
    if isinstance(env, str):
        raise TypeError("environment() takes an object; a name is made by discodance.envs.make(name)")
    if hasattr(env, "reset") and hasattr(env, "step") and hasattr(env, "position") and hasattr(env, "obs_dim"):
        return env  # ours: Maze2D, HostEnv (a simulator on the host, a from_gymnasium result)
    from discodance.envs.gym import from_gymnasium
    return from_gymnasium(env)


def configure(env: str | Any = "maze/bottleneck", method: str = "disco-dance", **settings) -> Config:
    """The resolved configuration of a run: the paper's preset for ``method`` (with a ``+variant``)
    on ``env``, then ``settings`` by name (``hidden_dim=256``, ``steps=200_000``); a method's own
    as ``disdain={"members": 3}`` or ``**{"disdain.members": 3}``."""
    name = env if isinstance(env, str) else environment(env).name
    return resolve(name, method, flatten(settings))


def start(env: str | Any = "maze/bottleneck", method: str = "disco-dance", *, steps: int | None = None,
          seeds: int = 1, seed: int = 0, out: PathLike | None = None, **settings) -> Trainer:
    """The trainer of a new run, its directory made and its config written, nothing trained yet
    (``train`` runs it); the arguments are ``train``'s. A directory holding this very run,
    stopped before its first checkpoint, starts again from step 0 (``trainer.restarted``)."""
    overrides = {**settings, "seeds": seeds, "seed": seed, **({"steps": steps} if steps is not None else {})}
    obj = None if isinstance(env, str) else environment(env)
    cfg = configure(env if obj is None else obj, method, **overrides)
    out = Path(out) if out is not None else Path("runs") / (f"{cfg.env.replace('/', '-').replace(':', '-')}-"
                                                             f"{cfg.method}-{time.strftime('%Y%m%d-%H%M%S')}")
    if restartable(out, cfg):
        return Trainer.resume(out, env=obj)
    return Trainer.start(cfg, out, env=obj)


def train(env: str | Any = "maze/bottleneck", method: str = "disco-dance", *, steps: int | None = None,
          seeds: int = 1, seed: int = 0, out: PathLike | None = None, progress: bool = False,
          **settings) -> TrainedRun:
    """Train ``method``'s skills on ``env`` into the run directory ``out`` (default
    ``runs/<env>-<method>-<time>``) and evaluate them; returns the run. ``steps``: the env-step
    budget per seed (default: the paper's); ``seeds``: trained together, vmapped; ``settings``: as
    ``configure``. A directory holding this very run, stopped before its first checkpoint, starts
    again from step 0."""
    trainer = start(env, method, steps=steps, seeds=seeds, seed=seed, out=out, **settings)
    return _finish(trainer, progress, None if isinstance(env, str) else trainer.run.env)


def reopen(run: PathLike | TrainedRun, *, steps: int | None = None, env: Any = None) -> Trainer:
    """The trainer of an existing run, restored from its last checkpoint (a finetuning run's
    too), nothing trained yet (``resume`` runs it)."""
    run_dir, env = _run_dir_and_env(run, env)
    env = None if env is None else environment(env)
    if read_config(run_dir).task:  # a finetuning run (discodance finetune)
        from discodance.training.finetune import FinetuneTrainer
        return FinetuneTrainer.resume(run_dir, steps=steps, env=env)
    return Trainer.resume(run_dir, steps=steps, env=env)


def resume(run: PathLike | TrainedRun, *, steps: int | None = None, progress: bool = False,
           env: Any = None) -> TrainedRun:
    """Continue a run from its last checkpoint (``steps``: raise its budget); ``env``: the
    environment object it was trained on, where its name alone does not make it."""
    trainer = reopen(run, steps=steps, env=env)
    return _finish(trainer, progress, env if env is not None else getattr(run, "env", None))


def _finish(trainer: Trainer, progress: bool, env) -> TrainedRun:
    summary = trainer.train(progress=progress)
    return TrainedRun(dir=trainer.run.dir, config=trainer.cfg, summary=summary, env=env)


def restartable(out: Path, cfg: Config) -> bool:
    """Whether ``out`` holds this very run (its settings) stopped before its first checkpoint, so
    that it starts again; a run of other settings there is refused, naming them."""
    if not (Path(out) / rundir.CONFIG).exists() or ckpt.find(Path(out)) is not None or \
            (Path(out) / rundir.EVAL).exists():
        return False
    have = read_config(out).to_flat()
    differ = [f"{k}={v!r} (it has {have.get(k)!r})" for k, v in cfg.to_flat().items()
              if k != "maze_sha256" and have.get(k) != v]
    if differ:
        raise ConfigError(f"{out} holds another run that stopped before its first checkpoint ({', '.join(differ[:4])}"
                          f"); start it again with `discodance train --resume {out}`, or choose another --out")
    return True


def _run_dir_and_env(run, env):
    if isinstance(run, TrainedRun):
        return run.dir, env if env is not None else run.env
    return Path(run), env


# ------------------------------------------------------------------------------------------
class Skills:
    """A trained run's skills, one seed's policy: ``act`` with them, ``rollout`` them."""

    def __init__(self, run: Run, state, seed_index: int):
        self.run, self.config = run, run.cfg
        self.method, self.env_name = run.cfg.method, run.cfg.env
        self.seed = run.seeds[seed_index]
        self.env = run.env
        self.discrete = run.engine.pieces.discrete
        self._pieces = run.engine.pieces
        pick = lambda x: x[seed_index]  # noqa: E731
        self.actor = jax.tree.map(pick, state.agent.actor)
        self._active = np.asarray(state.skills.active[seed_index])
        self._act = jax.jit(self._act_batch, static_argnames="deterministic")

    @property
    def skills(self) -> list[int] | int:
        """The skills to choose from: the active slots of a discrete skill set, or the dimension of
        a continuous one (``sample_skill`` draws one)."""
        return [int(k) for k in np.flatnonzero(self._active)] if self.discrete else int(self._pieces.skill_dim)

    def sample_skill(self, key: int | jax.Array = 0) -> np.ndarray | int:
        """A skill from the method's prior: a uniform active slot, or a continuous skill vector."""
        key = jax.random.PRNGKey(key) if isinstance(key, int) else key
        if self.discrete:
            return int(jax.random.choice(key, np.flatnonzero(self._active)))
        return np.asarray(self._pieces.objective.sample_skill(key))

    def _act_batch(self, obs, skill, key, deterministic: bool):
        keys = jax.random.split(key, obs.shape[0])
        return jax.vmap(lambda o, z, k: sac.act(self.actor, o, z, k, self._pieces.r, deterministic))(obs, skill, keys)

    def act(self, obs, skill, deterministic: bool = True, key: int | jax.Array = 0) -> np.ndarray:
        """The action of ``skill`` at ``obs`` (one observation, or a batch of them with one skill
        or one skill each): the policy's mean, or (``deterministic=False``) a sample, drawn with
        ``key``."""
        obs = np.asarray(obs, np.float32)
        single = obs.ndim == 1
        obs = obs[None] if single else obs
        skill = self._skill_array(skill, obs.shape[0])
        key = jax.random.PRNGKey(key) if isinstance(key, int) else key
        actions = np.asarray(self._act(jnp.asarray(obs), skill, key, deterministic=deterministic))
        return actions[0] if single else actions

    def _skill_array(self, skill, batch: int):
        if self.discrete:
            skill = np.broadcast_to(np.asarray(skill, np.int32), (batch,))
            unknown = sorted(set(skill.tolist()) - set(self.skills))
            if unknown:
                raise ConfigError(f"skill {unknown[0]} is not one of this run's: {self.skills}")
            return jnp.asarray(skill)
        skill = np.asarray(skill, np.float32)
        if skill.shape[-1] != self._pieces.skill_dim:
            raise ConfigError(f"a skill of this run is a vector of {self._pieces.skill_dim}, got shape {skill.shape}")
        return jnp.asarray(np.broadcast_to(skill, (batch, skill.shape[-1])))

    def rollout(self, skill, episodes: int = 1, deterministic: bool = True, key: int = 0,
                env: Any = None, steps: int | None = None) -> dict:
        """``episodes`` episodes of ``skill`` from fresh resets: in the run's own environment (the
        default, or another of ours), as the evaluation rolls out (``positions`` (E, T+1, d) and
        task ``returns`` (E,)); or in a Gymnasium environment, stepped here (``observations``
        (E, steps+1, obs) and ``rewards`` (E, steps)), ``steps`` long (default: the run's T)."""
        if env is not None and not (hasattr(env, "obs_dim") and hasattr(env, "position")):
            return self._gymnasium_rollout(env, skill, episodes, deterministic, key, steps)
        if env is not None and env is not self.env:
            raise ConfigError("rollout in another environment of ours than the run's: load the run with it "
                              "(discodance.load(run, env=...))")
        skill_of = self._skill_array(skill, episodes)
        positions, _, rewards = self._pieces.rollouts(self.actor, skill_of, jax.random.PRNGKey(key), deterministic)
        return {"positions": np.asarray(positions), "returns": np.asarray(rewards).sum(-1)}

    def video(self, path: PathLike, skills=None, steps: int | None = None, every: int = 2, fps: int = 20,
              seed: int = 0) -> Path:
        """A video of ``skills`` (default: the first 10, or 10 from the prior for continuous
        skills), each with its policy mean from a fresh reset, side by side, written to ``path``
        (.gif, or .mp4 where ffmpeg is): on the MuJoCo environments and on Gymnasium
        environments that render; ``steps`` long (default: the run's episode length)."""
        from discodance.eval import frames
        if not methods.get(self.method).one_policy_per_skill:
            raise ConfigError(f"a video of {self.method}'s skills is not offered: each runs its ancestors' policies "
                              f"before its own (`discodance plot` draws them)")
        if skills is None:
            skills = (self.skills[:10] if self.discrete else
                      [self.sample_skill(k) for k in range(10)])
        steps = steps or self._pieces.T
        sim = self.env.sim
        if sim is not None and sim.model is not None:  # MuJoCo: the Ant mazes, DMC
            video = frames.skill_video(sim, self.actor, np.asarray(skills), steps, every, seed=seed)
        elif sim is not None and sim.rendering_env is not None:  # a Gymnasium environment
            env = sim.rendering_env()
            low, high = sim._lo, sim._hi
            to_box = lambda o, z: low + (self.act(o, z) / self._pieces.r + 1.0) / 2.0 * (high - low)  # noqa: E731
            try:
                video = frames.gymnasium_video(env, to_box, skills, steps, every, seed)
            finally:
                env.close()
        else:
            raise ConfigError(f"{self.env_name} has no renderer: a maze's skills are drawn by `discodance plot` "
                              f"(skills.png)")
        return frames.write_video(video, Path(path), fps)

    def _gymnasium_rollout(self, env, skill, episodes, deterministic, key, steps):
        from discodance.envs.gym import flatten_obs
        steps = steps or self._pieces.T
        low, high = np.asarray(env.action_space.low, np.float64), np.asarray(env.action_space.high, np.float64)
        scale = self._pieces.r
        observations, rewards = [], []
        rng = jax.random.PRNGKey(key)
        for e in range(episodes):
            obs, _ = env.reset(seed=key + e)
            seen, paid = [flatten_obs(env.observation_space, obs, 1)[0]], []
            for t in range(steps):
                rng, k = jax.random.split(rng)
                a = self.act(seen[-1], skill, deterministic, k) / scale  # in [-1, 1], then the env's box
                obs, reward, terminated, truncated, _ = env.step(low + (a + 1.0) / 2.0 * (high - low))
                seen.append(flatten_obs(env.observation_space, obs, 1)[0])
                paid.append(float(reward))
                if terminated or truncated:
                    break
            observations.append(np.stack(seen))
            rewards.append(np.asarray(paid))
        return {"observations": observations, "rewards": rewards}


def load(run: PathLike | TrainedRun, *, env: Any = None, seed: int | None = None) -> Skills:
    """The skills of a trained run (its last checkpoint), one seed's (default: its first).
    ``env``: the environment object it trained on, where its name alone does not make it."""
    run_dir, env = _run_dir_and_env(run, env)
    opened = open_run(run_dir, env=None if env is None else environment(env), checkpoint=True)
    state, _ = load_state(opened)
    seeds = opened.seeds
    if seed is not None and seed not in seeds:
        raise ConfigError(f"{run_dir} trained seeds {seeds}, not {seed}")
    return Skills(opened, state, seeds.index(seed) if seed is not None else 0)


def evaluate(run: PathLike | TrainedRun | Skills, *, episodes: int | None = None,
             deterministic: bool | None = None, episode_length: int | None = None, env: Any = None) -> dict:
    """A run's coverage per seed under both protocols (``docs/coverage.md``), evaluated afresh from
    its last checkpoint, as ``discodance eval`` does, without writing anything: {"coverage",
    "buckets", "reachable", "protocols": {"sampled": ..., "policy-mean": ...}}. ``episodes``:
    rollouts per skill (default: the run's); ``episode_length``: rollouts of that many steps (default:
    the run's episode length), to compare runs trained at different lengths under one horizon."""
    if isinstance(run, Skills):
        opened = run.run
    else:
        run_dir, env = _run_dir_and_env(run, env)
        opened = open_run(run_dir, env=None if env is None else environment(env), checkpoint=True)
    if episodes is not None or deterministic is not None:
        changes = {"eval_episodes": episodes or opened.cfg.eval_episodes,
                   "eval_deterministic": opened.cfg.eval_deterministic if deterministic is None else deterministic}
        if episodes is not None and episodes < 1:
            raise ConfigError(f"episodes must be at least 1, got {episodes}")
        opened = Run(opened.dir, opened.cfg.replace(**changes).validated(), opened.env,
                     build_engine(opened.cfg.replace(**changes), opened.env))
    state, meta = load_state(opened)
    if episode_length is not None and episode_length != opened.env.episode_length:
        opened = at_episode_length(opened, episode_length)
    result = evaluate_state(opened, state, meta["chunk"])
    return {"coverage": [float(c) for c in result["coverage"]], "buckets": [int(b) for b in result["buckets"]],
            "reachable": int(result["reachable"]) if result.get("reachable") is not None else None,
            "protocols": {name: {"coverage": [float(c) for c in p["coverage"]],
                                 "buckets": [int(b) for b in p["buckets"]]}
                          for name, p in result["protocols"].items()}}


__all__ = ["train", "resume", "start", "reopen", "load", "evaluate", "configure", "environment", "Skills", "TrainedRun"]
