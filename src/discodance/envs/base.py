"""The environment interface every discodance environment follows.

Functional, in the style of Brax: ``state = env.reset(key)``, ``state = env.step(state, action)``.
The state is a pytree; for pure-JAX environments (``env.pure_jax``) both calls jit-compile and
vmap, so the training loop runs them inside ``lax.scan``. Simulator environments (MuJoCo,
DeepMind Control) keep the same two calls but step on the host, batched over environments.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import jax


class EnvState(NamedTuple):
    """What an environment hands back after ``reset`` and ``step``.

    ``obs`` is the observation, ``reward`` the task reward (0 in pretraining),
    ``done`` true once the time limit is reached, ``t`` the step count in the
    episode, and ``key`` the environment's own random key (for its noise).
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
    pure_jax: bool
    extent: tuple[tuple[float, float], tuple[float, float]]

    def reset(self, key: jax.Array) -> EnvState: ...

    def step(self, state: EnvState, action: jax.Array) -> EnvState: ...

    def position(self, obs: jax.Array) -> jax.Array:
        """The (x, y) position used for coverage and the x-y discriminator, shape (..., 2)."""
        ...
