"""A replay buffer as one packed array: a ring of rows [s, a, s', z] (z: a discrete
skill's index, or a continuous skill's vector).

One array means one in-place write per step and one gather per batch inside the compiled
loop. A transition that must not be kept is written to one spare row past the end, which
is never sampled: reading the old row back instead would make XLA copy the whole buffer
at every step. Memory: capacity x (2 obs_dim + action_dim + 1) float32 per seed, 28 MB for the
2D mazes at the paper's 1e6 capacity.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp


class Replay(NamedTuple):
    data: jax.Array   # (capacity + 1, row) float32; the last row is the spare
    next: jax.Array   # () int32: the row written next
    size: jax.Array   # () int32: rows filled


class Batch(NamedTuple):
    obs: jax.Array
    action: jax.Array
    next_obs: jax.Array
    skill: jax.Array
    tag: jax.Array | float = 0.0  # a per-transition flag (UPSIDE: 1 in the diffusing part)


def init_replay(capacity: int, obs_dim: int, action_dim: int, skill_dim: int = 1, tagged: bool = False) -> Replay:
    """``tagged`` adds one column for a per-transition flag (``Batch.tag``)."""
    return Replay(data=jnp.zeros((capacity + 1, 2 * obs_dim + action_dim + skill_dim + int(tagged)), jnp.float32),
                  next=jnp.zeros((), jnp.int32), size=jnp.zeros((), jnp.int32))


def insert(replay: Replay, obs, action, next_obs, skill, keep=True, tag=None) -> Replay:
    """Write one transition; with ``keep`` false the buffer is left as it was."""
    parts = [obs, action, next_obs, jnp.atleast_1d(jnp.asarray(skill, jnp.float32))]
    if tag is not None:
        parts.append(jnp.atleast_1d(jnp.asarray(tag, jnp.float32)))
    row = jnp.concatenate(parts)
    capacity = replay.data.shape[0] - 1
    step = jnp.asarray(keep, jnp.int32)
    return Replay(data=replay.data.at[jnp.where(keep, replay.next, capacity)].set(row),
                  next=(replay.next + step) % capacity,
                  size=jnp.minimum(replay.size + step, capacity))


def sample(replay: Replay, key, batch_size: int, obs_dim: int, action_dim: int, discrete: bool = True,
           tagged: bool = False) -> Batch:
    idx = jax.random.randint(key, (batch_size,), 0, jnp.maximum(replay.size, 1))
    rows = replay.data[idx]
    a, b, c = obs_dim, obs_dim + action_dim, 2 * obs_dim + action_dim
    end = rows.shape[1] - int(tagged)
    skill = rows[:, c].astype(jnp.int32) if discrete else rows[:, c:end]
    return Batch(obs=rows[:, :a], action=rows[:, a:b], next_obs=rows[:, b:c], skill=skill,
                 tag=rows[:, -1] if tagged else 0.0)
