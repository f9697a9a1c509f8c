"""Any Gymnasium environment: ``gym/<id>`` and ``from_gymnasium(env_or_id)``, stepped on the host
(``envs/host.py``) through Gymnasium's vector API (docs/environments.md, "Your own environment").

* **Actions**: a Box action space, rescaled from the policy's [-1, 1] to its bounds (an unbounded
  one is refused: wrap it in ``gymnasium.wrappers.RescaleAction`` or ``ClipAction``).
* **Observations**: a Box, or a Dict of Boxes (nested Dicts too), flattened to one float32
  vector: a Dict's entries in its key order (Gymnasium sorts a Dict's keys), each entry's
  array in C order.
* **Episodes**: the environment's time limit is set to discodance's episode length T (the
  spec's ``max_episode_steps`` unless ``episode_length`` is given); reaching it truncates and
  the last state bootstraps, as everywhere in discodance. A *termination* ends the skill's
  episode early: its transition is stored as terminal (no bootstrap), and the episode holds its
  last state until T, those held steps written nowhere (not to the replay, not moving the
  trajectory). A skill is one trajectory from one reset, as every objective here assumes.
* **Autoreset**: the vector environment runs in Gymnasium's SAME_STEP mode, where a sub-
  environment that ends is reset within that step and its last observation comes in
  ``info["final_obs"]``; the adapter takes that one and holds it.
* **The discriminator's input** is the whole observation, or a position: a list of observation
  indices (``position=(0, 1)``, ``--set position=0,1``) or, from Python, a function of the
  observation (JAX arrays). With a 2-D position coverage counts 10 x 10 buckets over the
  stated range (``coverage_range``), else over the position's Box bounds where they are
  finite, else over the range the evaluation itself observed (eval.json records which).

A Gymnasium environment's state lives in its Python object, so it can only be stepped forward.
The simulator state discodance carries is a handle (which vector environment, which row, its
generation), the episode's end flags, the last reward and the last observation; stepping a
stale handle, i.e. branching from a past state, is refused. Each batch size (the training seeds, an evaluation's rollouts) gets its own vector
environment; held rows (UPSIDE's absent ancestors, ended episodes) are not stepped.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import json
import math
import sys
from typing import Callable

import numpy as np

from discodance.core.errors import ConfigError
from discodance.core.extras import need
from discodance.envs.host import HostSimulator

PREFIX = "gym/"
# The modules a ``gym/<module>:<id>`` name may import in this process: those its user named, on
# the command line (``--import``, or ``--env`` of a new run) or in Python. A name read from a run
# directory (config.json is data) imports nothing else (``maker(..., trusted=False)``).
_TRUSTED: set[str] = set()


def trust_module(module: str) -> None:
    """Let ``gym/<module>:<id>`` names read from run directories import ``module``."""
    _TRUSTED.add(module)


def module_of(name: str) -> str:
    """The module a Gymnasium environment name imports: ``gym/pkg.envs:My-v0`` -> ``pkg.envs``; '' if none."""
    rest = name[len(PREFIX):] if name.startswith(PREFIX) else name
    return rest.rpartition(":")[0]
# the handle's fields ahead of the observation in the simulator's state vector
POOL, ROW, GENERATION, TERMINAL, ENDED, REWARD, OBS = range(7)


def _gymnasium():
    return need("gymnasium")


def parse_position(text: str) -> tuple[int, ...] | None:
    """``"0,1"`` -> (0, 1); ``""`` -> None (the whole observation)."""
    if not text.strip():
        return None
    try:
        indices = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise ConfigError(f"position={text!r}: expected observation indices separated by commas, e.g. 0,1") from None
    if not indices or min(indices) < 0 or len(set(indices)) != len(indices):
        raise ConfigError(f"position={text!r}: indices must be distinct and non-negative")
    return indices


def parse_range(text: str):
    """``"-1,1,-2,2"`` -> ((-1, 1), (-2, 2)); ``""`` -> None."""
    if not text.strip():
        return None
    try:
        x0, x1, y0, y1 = (float(part) for part in text.split(","))
    except ValueError:
        raise ConfigError(f"coverage_range={text!r}: expected xmin,xmax,ymin,ymax") from None
    if not (x0 < x1 and y0 < y1 and all(map(math.isfinite, (x0, x1, y0, y1)))):
        raise ConfigError(f"coverage_range={text!r}: needs finite xmin < xmax and ymin < ymax")
    return (x0, x1), (y0, y1)


def parse_kwargs(text: str) -> dict:
    """``env_kwargs`` as a JSON object."""
    if not text.strip():
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise ConfigError(f"env_kwargs={text!r} is not JSON ({e.msg}): give an object, e.g. "
                          f"'{{\"exclude_current_positions_from_observation\": false}}'") from None
    if not isinstance(value, dict):
        raise ConfigError(f"env_kwargs={text!r}: expected a JSON object of keyword arguments")
    return value


# ---------------------------------------------------------------- spaces
def _check_observation_space(space, where: str = "the observation space") -> int:
    """The flat size of a Box or a Dict of Boxes; anything else is refused."""
    spaces = _gymnasium().spaces
    if isinstance(space, spaces.Dict):
        return sum(_check_observation_space(s, f"{where}[{k!r}]") for k, s in space.spaces.items())
    if isinstance(space, spaces.Box):
        return int(np.prod(space.shape, dtype=np.int64))
    raise ConfigError(f"{where} is {space}: discodance takes a Box or a Dict of Boxes; wrap the environment "
                      f"(e.g. gymnasium.wrappers.FlattenObservation) to give it one")


def flatten_obs(space, obs, batch: int) -> np.ndarray:
    """(batch, flat size) float32 of a batch of observations of ``space``, in the documented order."""
    spaces = _gymnasium().spaces
    if isinstance(space, spaces.Dict):
        return np.concatenate([flatten_obs(s, obs[k], batch) for k, s in space.spaces.items()], axis=1)
    return np.asarray(obs, np.float32).reshape(batch, -1)


def _bounds(space) -> tuple[np.ndarray, np.ndarray]:
    spaces = _gymnasium().spaces
    if isinstance(space, spaces.Dict):
        parts = [_bounds(s) for s in space.spaces.values()]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    return (np.broadcast_to(space.low, space.shape).astype(np.float64).ravel(),
            np.broadcast_to(space.high, space.shape).astype(np.float64).ravel())


# ---------------------------------------------------------------- the simulator
@dataclasses.dataclass
class _Pool:
    """One vector environment of a batch size, and each row's generation."""
    vec: object
    generation: np.ndarray


class GymSim(HostSimulator):
    """A ``HostSimulator`` (envs/host.py) of Gymnasium environments made by ``make_one``."""

    can_terminate = True

    def __init__(self, make_one: Callable[[], object], name: str, episode_length: int | None = None,
                 position=None, coverage_range=None):
        gym = _gymnasium()
        self.name, self._make_one = name, make_one
        probe = make_one()
        self.observation_space, self.action_space = probe.observation_space, probe.action_space
        spec_limit = getattr(getattr(probe, "spec", None), "max_episode_steps", None)
        probe.close()
        if not isinstance(self.action_space, gym.spaces.Box):
            raise ConfigError(f"{name} has a {type(self.action_space).__name__} action space; discodance's "
                              f"agents act in a continuous Box (SAC). Use an environment with a Box action space")
        lo, hi = (np.broadcast_to(b, self.action_space.shape).astype(np.float64).ravel()
                  for b in (self.action_space.low, self.action_space.high))
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            raise ConfigError(f"{name}'s action space {self.action_space} is unbounded: wrap the environment in "
                              f"gymnasium.wrappers.RescaleAction (or ClipAction) to give it bounds")
        self._lo, self._hi = lo, hi
        self.obs_dim = _check_observation_space(self.observation_space)
        self.action_dim, self.action_range = lo.size, 1.0
        self.episode_length = episode_length or spec_limit
        if not self.episode_length:
            raise ConfigError(f"{name} has no time limit (its spec sets no max_episode_steps): "
                              f"set episode_length to the skill trajectory length you want")
        self.state_dim = OBS + self.obs_dim
        self._pools: list[_Pool] = []
        self._clock = 0

        self._position, self.position_indices = None, None
        if callable(position):
            self._position = position
        elif position is not None:
            indices = tuple(int(i) for i in position)
            if max(indices) >= self.obs_dim:
                raise ConfigError(f"position {','.join(map(str, indices))} of {name}: its observation has "
                                  f"{self.obs_dim} entries (indices 0..{self.obs_dim - 1})")
            self.position_indices = indices
        self.extent, self.range_source = None, None
        if self._position_dim() == 2:
            low, high = _bounds(self.observation_space)
            idx = list(self.position_indices or ())
            if coverage_range is not None:
                self.extent = tuple(tuple(map(float, axis)) for axis in coverage_range)
                self.range_source = "stated"
            elif idx and np.isfinite(low[idx]).all() and np.isfinite(high[idx]).all():
                self.extent = ((float(low[idx[0]]), float(high[idx[0]])), (float(low[idx[1]]), float(high[idx[1]])))
                self.range_source = "bounds"
            else:
                self.range_source = "observed"
        elif coverage_range is not None:
            raise ConfigError("coverage_range needs a 2-D position: set position to two observation indices "
                              "(e.g. position=0,1)")

    def _position_dim(self) -> int:
        if self.position_indices is not None:
            return len(self.position_indices)
        if self._position is not None:
            import jax.numpy as jnp
            return int(np.shape(self._position(jnp.zeros(self.obs_dim)))[-1])
        return self.obs_dim

    def rendering_env(self):
        """A new copy of the environment that renders frames as arrays (``render()`` -> (H, W, 3)),
        for a video of the skills; ConfigError where it cannot."""
        try:
            env = self._make_one(render_mode="rgb_array")
        except TypeError:  # a function of the user's, which takes no render_mode: it may render already
            env = self._make_one()
        if getattr(env, "render_mode", None) != "rgb_array":
            env.close()
            raise ConfigError(f"{self.name} does not render frames as arrays: make it with render_mode='rgb_array' "
                              f"(from_gymnasium(lambda: gymnasium.make(..., render_mode='rgb_array')))")
        return env

    # ---- the HostSimulator calls
    def reset(self, seeds: np.ndarray) -> np.ndarray:
        pool_id = self._pool_for(len(seeds))
        pool = self._pools[pool_id]
        obs, _ = pool.vec.reset(seed=[int(s) for s in seeds])
        pool.generation[:] = self._tick()
        states = np.zeros((len(seeds), self.state_dim))
        states[:, POOL], states[:, ROW], states[:, GENERATION] = pool_id, np.arange(len(seeds)), pool.generation
        states[:, OBS:] = flatten_obs(self.observation_space, obs, len(seeds))
        return states

    def step(self, states: np.ndarray, actions: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        out = np.array(states, np.float64)
        for pool_id in np.unique(states[:, POOL]).astype(int):
            mine = np.flatnonzero(states[:, POOL] == pool_id)
            self._step_pool(pool_id, out, mine, actions[mine])
        return out

    def observe(self, states: np.ndarray) -> np.ndarray:
        return np.asarray(states[:, OBS:], np.float32)

    def flags(self, states: np.ndarray) -> np.ndarray:
        """(B, 2) bool: terminated, ended (terminated or truncated before T) at or before each state."""
        return states[:, [TERMINAL, ENDED]] > 0.5

    def reward(self, states: np.ndarray) -> np.ndarray:
        """(B,) the environment's reward for the step that led to each state (0 after a reset)."""
        return np.asarray(states[:, REWARD], np.float32)

    def position(self, obs):
        if self._position is not None:
            return self._position(obs)
        if self.position_indices is not None:
            return obs[..., list(self.position_indices)]
        return obs

    def coverage_buckets(self, bins: int):
        return np.ones((bins, bins), bool) if self.range_source else None

    def close(self) -> None:
        for pool in self._pools:
            pool.vec.close()
        self._pools = []

    # ---- helpers
    def _tick(self) -> int:
        self._clock += 1
        return self._clock

    def _pool_for(self, batch: int) -> int:
        for i, pool in enumerate(self._pools):
            if len(pool.generation) == batch:
                return i
        gym = _gymnasium()
        vec = gym.vector.SyncVectorEnv([self._make_one] * batch, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
        self._pools.append(_Pool(vec, np.zeros(batch)))
        return len(self._pools) - 1

    def _step_pool(self, pool_id: int, out: np.ndarray, mine: np.ndarray, actions: np.ndarray) -> None:
        """Step rows ``mine`` of ``out`` (all of one pool) in place; ended rows hold."""
        pool = self._pools[pool_id]
        rows = out[mine, ROW].astype(int)
        stale = out[mine, GENERATION] != pool.generation[rows]
        if stale.any():
            raise RuntimeError(f"{self.name}: a Gymnasium environment was asked to step from a past state (row "
                               f"{rows[stale][0]}); its state lives in its Python object, so it can only go forward")
        moving = out[mine, ENDED] < 0.5
        control = self._lo + (np.clip(actions, -1.0, 1.0) + 1.0) / 2.0 * (self._hi - self._lo)
        control = control.reshape((-1,) + self.action_space.shape).astype(self.action_space.dtype)
        space, n = self.observation_space, len(pool.generation)
        if moving.all() and np.array_equal(rows, np.arange(n)):
            obs, reward, terminated, truncated, info = pool.vec.step(control)
            stepped, flat = np.arange(n), flatten_obs(space, obs, n)
            for j in np.flatnonzero(terminated | truncated):  # SAME_STEP: ``obs`` is already the next start
                flat[j] = flatten_obs(space, _one(info["final_obs"][j]), 1)[0]
        else:  # a subset of the rows (the rest hold): each sub-environment on its own
            stepped = np.flatnonzero(moving)
            results = [pool.vec.envs[rows[j]].step(control[j]) for j in stepped]
            for j, (_, _, terminated, truncated, _) in zip(stepped, results):
                if terminated or truncated:  # as SAME_STEP would, so that the vector environment can step it later
                    pool.vec.envs[rows[j]].reset()
            obs, reward, terminated, truncated, _ = zip(*results) if results else ([], [], [], [], [])
            flat = np.array([flatten_obs(space, _one(o), 1)[0] for o in obs]).reshape(len(stepped), self.obs_dim)
            terminated, truncated = np.asarray(terminated, bool), np.asarray(truncated, bool)
        written = mine[stepped]
        out[written, OBS:] = flat
        out[written, REWARD] = np.asarray(reward, np.float64)
        out[written, TERMINAL], out[written, ENDED] = terminated, terminated | truncated
        out[written, GENERATION] = pool.generation[rows[stepped]] = self._tick()


def _one(obs):
    """One observation as a batch of one (a dict's entries too)."""
    if isinstance(obs, dict):
        return {k: _one(v) for k, v in obs.items()}
    return np.asarray(obs)[None]


def as_gymnasium(sim: GymSim):
    """What the adapter exposes, as one Gymnasium environment: the flattened observation (a Box
    with the flattened bounds), actions in [-1, 1], terminated as the adapter reports it and
    truncated at the episode length. For Gymnasium's environment checker, and for looking at
    what discodance's agents see."""
    gym = _gymnasium()
    low, high = _bounds(sim.observation_space)

    class AdapterView(gym.Env):
        metadata = {"render_modes": []}

        def __init__(self):
            self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
            self.action_space = gym.spaces.Box(-1.0, 1.0, (sim.action_dim,), np.float32)
            self._states, self._t = None, 0

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            self._states = sim.reset(np.array([self.np_random.integers(2 ** 32)], np.uint32))
            self._t = 0
            return sim.observe(self._states)[0], {}

        def step(self, action):
            self._states = sim.step(self._states, np.asarray(action, np.float32)[None], np.zeros(1, np.uint32))
            self._t += 1
            terminal, ended = sim.flags(self._states)[0]
            return (sim.observe(self._states)[0], float(sim.reward(self._states)[0]), bool(terminal),
                    bool((ended and not terminal) or self._t >= sim.episode_length), {})

    return AdapterView()


# ---------------------------------------------------------------- making one
def maker(env_or_id, env_kwargs: dict | None = None, episode_length: int | None = None,
          trusted: bool = True) -> tuple[Callable, str]:
    """A function that makes one environment, and the environment's name (``gym/<id>``).

    ``env_or_id``: a registered id (``"Ant-v5"``, or ``"my_package.envs:MyEnv-v0"`` to import the
    module that registers it), a function returning a new environment, or an environment
    with a spec (made again from its spec for each copy). ``trusted=False``: the id was read
    from a run directory, and a module it names is imported only if the user named it too
    (``trust_module``) or it is imported already."""
    kwargs = dict(env_kwargs or {})
    if isinstance(env_or_id, str):
        name, (module, _, env_id) = PREFIX + env_or_id, env_or_id.rpartition(":")
        if module and not trusted and module not in _TRUSTED and module not in sys.modules:
            raise ConfigError(f"{name} imports the Python module {module!r}, and discodance imports nothing a run "
                              f"directory names: if you trust that module, name it on the command line, "
                              f"`discodance --import {module} ...`")
    gym = _gymnasium()
    if isinstance(env_or_id, str):
        if module:  # "my_package.envs:MyEnv-v0": the module registers the id
            try:
                importlib.import_module(module)
            except ImportError as e:
                raise ConfigError(f"{name}: cannot import {module!r} ({e}); install it or put it on PYTHONPATH") from None
        try:
            spec = gym.spec(env_id)
        except gym.error.Error as e:
            raise ConfigError(_unregistered(env_id, e)) from None
        limit = episode_length or spec.max_episode_steps

        def make_one(**extra):  # (extra: render_mode="rgb_array", for a video)
            try:
                return gym.make(env_id, max_episode_steps=limit, **kwargs, **extra)
            except (ImportError, gym.error.DependencyNotInstalled) as e:
                raise ConfigError(f"{name} needs a package that is not installed ({e}); for Gymnasium's MuJoCo "
                                  f"set: pip install 'gymnasium[mujoco]'") from None
            except TypeError as e:
                raise ConfigError(f"{name} refused env_kwargs {kwargs}: {e}") from None

        return make_one, name
    if kwargs:
        raise ConfigError("env_kwargs apply to an environment made by id; pass them to your own constructor")
    if callable(env_or_id) and not isinstance(env_or_id, gym.Env):
        probe = env_or_id()
        name = PREFIX + (probe.spec.id if getattr(probe, "spec", None) else type(probe.unwrapped).__name__)
        probe.close()
        return _limited(env_or_id, episode_length), name
    if isinstance(env_or_id, gym.Env):
        if env_or_id.spec is None:
            raise ConfigError("discodance makes one copy of the environment per seed and rollout: pass a function "
                              "that makes a new one (from_gymnasium(lambda: MyEnv(...))), or a registered id")
        spec = env_or_id.spec
        limit = episode_length or spec.max_episode_steps
        return (lambda: gym.make(spec, max_episode_steps=limit)), PREFIX + spec.id
    raise ConfigError(f"from_gymnasium takes an id, a function that makes an environment, or an environment; "
                      f"got {type(env_or_id).__name__}")


def _limited(make_one, episode_length):
    if not episode_length:
        return make_one
    gym = _gymnasium()
    return lambda: gym.wrappers.TimeLimit(make_one(), max_episode_steps=episode_length)


def _unregistered(env_id: str, error) -> str:
    import difflib
    gym = _gymnasium()
    close = difflib.get_close_matches(env_id, list(gym.registry), n=3)
    hint = f" Did you mean {' or '.join(close)}?" if close else ""
    return (f"gym/{env_id} is not a registered Gymnasium id ({error}).{hint} Install the package that registers "
            f"it, or name its module: gym/<module>:<id>")


def from_gymnasium(env_or_id, position=None, coverage_range=None, episode_length: int | None = None,
                   env_kwargs: dict | None = None, trusted: bool = True):
    """A Gymnasium environment as a discodance environment (``HostEnv``).

    ``position``: observation indices, or a function of the observation (JAX arrays), that the
    discriminator sees and coverage counts (default: the whole observation, no coverage);
    ``coverage_range``: ((xmin, xmax), (ymin, ymax)) for a 2-D position; ``episode_length``:
    T (default: the spec's time limit); ``env_kwargs``: for an id, the keyword arguments of
    ``gymnasium.make``; ``trusted``: as ``maker``'s."""
    from discodance.envs.host import HostEnv
    make_one, name = maker(env_or_id, env_kwargs, episode_length, trusted)
    if isinstance(position, str):
        position = parse_position(position)
    if isinstance(coverage_range, str):
        coverage_range = parse_range(coverage_range)
    return HostEnv(GymSim(make_one, name, episode_length=episode_length, position=position,
                          coverage_range=coverage_range))
