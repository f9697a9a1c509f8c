"""The types every layer shares: the environment interface and its state, and a replay batch.

Environments follow Brax's functional convention: ``state = env.reset(key)``, ``state =
env.step(state, action)``, both jit-compiled and vmapped by the training loop. Two kinds
implement it (docs/environments.md):

* pure-JAX environments (the 2D mazes): reset and step are JAX code;
* host-stepped simulators (``envs/host.py``): reset and step call a NumPy simulator on the host
  through ``jax.pure_callback``, batched over every vmapped seed and rollout, with the
  simulator's state carried in the environment state. The training step stays one compiled
  program either way.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import jax


class EnvState(NamedTuple):
    """What an environment hands back after ``reset`` and ``step``.

    ``obs`` is the observation, ``reward`` the task reward (0 in pretraining),
    ``done`` true once the time limit is reached, ``t`` the step count in the
    episode, and ``key`` the environment's own random key (for its noise).
    Host-stepped environments add their simulator state (``envs/host.py: HostState``).
    """

    obs: jax.Array
    reward: jax.Array
    done: jax.Array
    t: jax.Array
    key: jax.Array


class Env(Protocol):
    """The attributes and calls the trainer, evaluation and plots rely on."""

    name: str
    obs_dim: int
    action_dim: int
    action_range: float
    episode_length: int
    pure_jax: bool  # False: stepped on the host (envs/host.py)
    extent: tuple[tuple[float, float], tuple[float, float]]

    # Optional capabilities, with the value of an environment that does not have them (an
    # environment subclassing ``Env`` inherits these; the package reads them as attributes):
    can_terminate: bool = False
    """A host-stepped environment whose episodes can end early: its states carry ``terminal`` and
    ``ended``, and the training loop stores terminal transitions as such and nothing after them."""
    rewarded: bool = False
    """Each step carries a task's reward (finetuning)."""
    walls: tuple = ()
    """Wall segments ((x0, y0), (x1, y1)) the figures draw (the 2D mazes, the Ant mazes)."""
    sim = None
    """A host-stepped environment's simulator (envs/host.py: ``HostSimulator``)."""

    def reset(self, key: jax.Array) -> EnvState: ...

    def step(self, state: EnvState, action: jax.Array) -> EnvState: ...

    def position(self, obs: jax.Array) -> jax.Array:
        """The (x, y) position used for coverage and the x-y discriminator, shape (..., 2)."""
        ...

    def coverage_buckets(self, bins: int):
        """(bins, bins) bool indexed [ix, iy]: which buckets of ``extent`` coverage counts."""
        ...


def select(flag, new, old):
    """``new`` where ``flag`` holds, else ``old``, leaf by leaf (a seed past its budget, a step
    that does not move, a growth that does not happen keep their old state)."""
    return jax.tree.map(lambda n, o: jax.numpy.where(flag, n, o), new, old)


def step_or_hold(env, state, action, move):
    """``env.step(state, action)`` where ``move`` holds, else ``state`` unchanged. A host-stepped
    environment is told which rows to hold (a Gymnasium environment cannot step and go back)."""
    if env.pure_jax:
        return select(move, env.step(state, action), state)
    return env.step(state, action, move)


# The evaluation protocols every evaluation runs, with the same resets (docs/coverage.md): each
# skill's actions sampled from its policy, or the policy's mean (name -> deterministic).
ACTIONS = {"sampled": False, "policy-mean": True}


def actions_name(deterministic) -> str:
    """The protocol's name of an evaluation with (``deterministic``) or without the policy mean."""
    return "policy-mean" if deterministic else "sampled"


# The replay column of environments that can terminate (``can_terminate``): the transition ends
# its episode in a terminal state, whose value the critic does not bootstrap.
TERMINAL = "terminal"
# The replay column of a finetuning run's task reward (docs/finetuning.md).
REWARD = "reward"


class Batch(NamedTuple):
    """Transitions sampled from the replay: s, a, s', the skill z (a slot index or a vector),
    and the per-transition columns a method asked the replay to keep (``extra``, by name)."""

    obs: jax.Array
    action: jax.Array
    next_obs: jax.Array
    skill: jax.Array
    extra: dict = {}
