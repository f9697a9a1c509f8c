"""A replay buffer as one packed array: a ring of rows [s, a, s', z, extra...] (z: a discrete
skill's index, or a continuous skill's vector; extra: the per-transition columns a method
asks for by name, e.g. UPSIDE's mark of the diffusing part).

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

from discodance.core.types import Batch


class Replay(NamedTuple):
    data: jax.Array   # (capacity + 1, row) float32; the last row is the spare
    next: jax.Array   # () int32: the row written next
    size: jax.Array   # () int32: rows filled


def row_size(obs_dim: int, action_dim: int, skill_dim: int = 1, extra: tuple[str, ...] = ()) -> int:
    return 2 * obs_dim + action_dim + skill_dim + len(extra)


def init_replay(capacity: int, obs_dim: int, action_dim: int, skill_dim: int = 1,
                extra: tuple[str, ...] = ()) -> Replay:
    """``extra`` names one column each for per-transition values (``Batch.extra``)."""
    return Replay(data=jnp.zeros((capacity + 1, row_size(obs_dim, action_dim, skill_dim, extra)), jnp.float32),
                  next=jnp.zeros((), jnp.int32), size=jnp.zeros((), jnp.int32))


def insert(replay: Replay, obs, action, next_obs, skill, keep=True, extra: dict | None = None) -> Replay:
    """Write one transition; with ``keep`` false the buffer is left as it was. ``extra``:
    {name: value} for the columns the buffer was made with, in their order."""
    parts = [obs, action, next_obs, jnp.atleast_1d(jnp.asarray(skill, jnp.float32))]
    parts += [jnp.atleast_1d(jnp.asarray(v, jnp.float32)) for v in (extra or {}).values()]
    row = jnp.concatenate(parts)
    capacity = replay.data.shape[0] - 1
    step = jnp.asarray(keep, jnp.int32)
    return Replay(data=replay.data.at[jnp.where(keep, replay.next, capacity)].set(row),
                  next=(replay.next + step) % capacity,
                  size=jnp.minimum(replay.size + step, capacity))


def sample(replay: Replay, key, batch_size: int, obs_dim: int, action_dim: int, discrete: bool = True,
           extra: tuple[str, ...] = ()) -> Batch:
    idx = jax.random.randint(key, (batch_size,), 0, jnp.maximum(replay.size, 1))
    rows = replay.data[idx]
    a, b, c = obs_dim, obs_dim + action_dim, 2 * obs_dim + action_dim
    end = rows.shape[1] - len(extra)
    skill = rows[:, c].astype(jnp.int32) if discrete else rows[:, c:end]
    return Batch(obs=rows[:, :a], action=rows[:, a:b], next_obs=rows[:, b:c], skill=skill,
                 extra={name: rows[:, end + i] for i, name in enumerate(extra)})
