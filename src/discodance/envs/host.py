"""Host-stepped environments: a simulator stepped on the host (NumPy, MuJoCo, dm_control) as an
``Env`` of the compiled training program (docs/environments.md, "Simulators on the host").

A simulator implements ``HostSimulator``: functional and batched, its whole state one float64
vector per environment. ``HostEnv`` wraps it: its ``reset`` and ``step`` call the simulator
through ``jax.pure_callback``, so the training chunk, the guide search and the evaluation
stay one compiled program each, and every vmapped seed and rollout reaches the simulator as
one batch per step; rows that ``step`` is told to hold are not stepped. A simulator that can
end an episode early (``can_terminate``) reports it per state (``flags``). The simulator's
state travels in the environment state (as the bits of
its float64 values), so rollouts from fresh resets, bit-exact resumes and every method's loop
work unchanged. Randomness comes from JAX: each call gets one uint32 seed per environment,
drawn from the environment state's key.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import jax
import jax.numpy as jnp
import numpy as np

from discodance.core.types import Env


class HostSimulator(Protocol):
    """What a host simulator provides; every call is batched over a leading axis B."""

    name: str
    obs_dim: int
    action_dim: int
    action_range: float   # actions are in [-r, r]^action_dim
    episode_length: int
    extent: tuple[tuple[float, float], tuple[float, float]]
    state_dim: int        # float64 numbers of one environment's full state

    def reset(self, seeds: np.ndarray) -> np.ndarray:
        """(B,) uint32 -> (B, state_dim) float64 start states."""
        ...

    def step(self, states: np.ndarray, actions: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        """(B, state_dim), (B, action_dim) float32, (B,) uint32 -> (B, state_dim): one step each."""
        ...

    def observe(self, states: np.ndarray) -> np.ndarray:
        """(B, state_dim) -> (B, obs_dim) float32 observations."""
        ...

    def position(self, obs):
        """The (x, y) used for coverage and the discriminator, (..., 2); on JAX arrays."""
        ...

    def coverage_buckets(self, bins: int) -> np.ndarray:
        """(bins, bins) bool: the buckets over ``extent`` that coverage counts."""
        ...

    # Optional capabilities, with the value of a simulator that does not have them (a simulator
    # subclassing ``HostSimulator`` inherits these; the package reads them as attributes):
    can_terminate: bool = False
    """Episodes can end early (Gymnasium's): ``step`` also reports terminations."""
    rewarded: bool = False
    """A task reward (finetuning, docs/finetuning.md): ``reward(states) -> (B,)``, the reward of the
    step that led to each state (0 after a reset)."""
    walls: tuple = ()
    """Wall segments ((x0, y0), (x1, y1)) the figures draw."""
    layout = None
    """The maze layout (a 2D maze stepped on the host)."""
    model = None
    """The MuJoCo model (the Ant mazes, DMC): rendered frames and videos."""
    domain: str = ""
    """DMC's domain (its camera)."""
    range_source = None
    """Where a Gymnasium environment's coverage range comes from (docs/coverage.md)."""
    goal_distance = None
    """The Ant mazes: ``goal_distance(xy) -> shortest-path distance to the goal``."""
    rendering_env = None
    """A Gymnasium environment: ``rendering_env()`` makes one that renders frames."""


class HostState(NamedTuple):
    """``core.types.EnvState``'s fields and the simulator's state."""

    obs: jax.Array
    reward: jax.Array
    done: jax.Array
    t: jax.Array
    key: jax.Array
    sim: jax.Array       # (2 state_dim,) uint32: the float64 state's bits (JAX runs in float32)
    terminal: jax.Array  # () bool: the episode terminated (a simulator that can, e.g. Gymnasium's)
    ended: jax.Array     # () bool: terminated or truncated before the episode length; later steps hold


def _pack(states: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(states, np.float64).view(np.uint32)


def _unpack(bits: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(bits, np.uint32).view(np.float64)


class HostEnv(Env):
    """A ``HostSimulator`` as an ``Env``: jit- and vmap-able, stepped on the host."""

    pure_jax = False

    def __init__(self, sim: HostSimulator):
        self.sim = sim
        self.name, self.obs_dim, self.action_dim = sim.name, sim.obs_dim, sim.action_dim
        self.action_range, self.episode_length, self.extent = sim.action_range, sim.episode_length, sim.extent
        self.coverage_buckets = sim.coverage_buckets
        # what the figures draw and what the training loop needs to know (HostSimulator's optional
        # capabilities): a simulator with a task (finetuning) rewards each step, ``sim.reward(states)``
        self.layout, self.walls = sim.layout, sim.walls
        self.can_terminate, self.rewarded = bool(sim.can_terminate), bool(sim.rewarded)
        self._out = (jax.ShapeDtypeStruct((2 * sim.state_dim,), jnp.uint32),
                     jax.ShapeDtypeStruct((sim.obs_dim,), jnp.float32),
                     jax.ShapeDtypeStruct((2,), jnp.bool_),
                     jax.ShapeDtypeStruct((), jnp.float32))

    def position(self, obs):
        return self.sim.position(obs)

    # the host side: any leading batch shape, flattened for the simulator
    def _host_reset(self, seeds):
        lead = seeds.shape
        states = self.sim.reset(np.asarray(seeds, np.uint32).reshape(-1))
        return self._host_out(states, lead)

    def _host_step(self, bits, actions, seeds, move):
        lead = seeds.shape
        states = _unpack(np.asarray(bits).reshape(-1, 2 * self.sim.state_dim)).copy()
        move = np.asarray(move, bool).reshape(-1)
        if move.any():
            actions = np.asarray(actions, np.float32).reshape(-1, self.action_dim)
            states[move] = self.sim.step(states[move], actions[move], np.asarray(seeds, np.uint32).reshape(-1)[move])
        return self._host_out(states, lead)

    def _host_out(self, states, lead):
        obs = np.asarray(self.sim.observe(states), np.float32)
        flags = self.sim.flags(states) if self.can_terminate else np.zeros((len(states), 2), bool)
        reward = self.sim.reward(states) if self.rewarded else np.zeros(len(states))
        return (_pack(states).reshape(lead + (-1,)), obs.reshape(lead + (self.obs_dim,)),
                np.asarray(flags, bool).reshape(lead + (2,)), np.asarray(reward, np.float32).reshape(lead))

    # the JAX side
    def reset(self, key) -> HostState:
        key, k = jax.random.split(key)
        seed = jax.random.bits(k, (), jnp.uint32)
        sim, obs, flags, _ = jax.pure_callback(self._host_reset, self._out, seed, vmap_method="broadcast_all")
        zero = jnp.zeros((), jnp.float32)
        return HostState(obs=obs, reward=zero, done=jnp.asarray(False), t=jnp.zeros((), jnp.int32), key=key, sim=sim,
                         terminal=flags[0], ended=flags[1])

    def step(self, state: HostState, action, move=True) -> HostState:
        """One step; with ``move`` false the state holds (the simulator is not stepped)."""
        key, k = jax.random.split(state.key)
        seed = jax.random.bits(k, (), jnp.uint32)
        move = jnp.asarray(move, bool)
        sim, obs, flags, reward = jax.pure_callback(self._host_step, self._out, state.sim, action, seed, move,
                                                    vmap_method="broadcast_all")
        t = state.t + move.astype(jnp.int32)
        key = jnp.where(move, key, state.key)
        reward = jnp.where(move, reward, 0.0)  # a held step earns nothing
        return HostState(obs=obs, reward=reward, done=t >= self.episode_length, t=t, key=key,
                         sim=sim, terminal=flags[0], ended=flags[1])
