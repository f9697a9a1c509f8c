"""What a run's program would hold in memory, checked before anything is compiled or allocated.

Impossible sizes (``--set episode_length=100000000``, ``max_skills=100000000``) would otherwise
hang in compilation or exhaust the machine's memory. ``check`` estimates the largest buffers
of the training program from the shapes JAX infers without allocating (``jax.eval_shape``)
and a count of the rollouts, and refuses a run that would not fit, naming the part and the
settings that size it.
"""

from __future__ import annotations

import os

import jax
import numpy as np

from discodance.core.errors import ConfigError

# The share of the device's memory a run may plan to fill (the rest: XLA's own buffers, Python).
USABLE = 0.8
_FLOAT = 4


def device_memory() -> int:
    """Bytes of memory of the default device: the GPU's, or the machine's RAM on a CPU."""
    stats = jax.devices()[0].memory_stats() or {}
    if "bytes_limit" in stats:
        return int(stats["bytes_limit"])
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def _bytes(tree) -> int:
    return sum(int(np.prod(x.shape)) * x.dtype.itemsize for x in jax.tree.leaves(tree))


def estimate(engine, keys, budgets) -> list[tuple[str, int, str]]:
    """(part, bytes, the settings that size it) for the largest buffers of the program."""
    cfg, p = engine.pieces.cfg, engine.pieces
    state = jax.eval_shape(engine.init, keys, budgets)
    replay = _bytes(state.replay)
    rest = _bytes(state) - replay
    positions = _bytes(jax.eval_shape(engine.evaluate, state, keys))
    rollouts = cfg.seeds * p.capacity * cfg.eval_episodes
    parts = [("the replay buffer", replay, f"replay_size={cfg.replay_size}, seeds={cfg.seeds}"),
             ("the networks, optimiser states and skill set", rest,
              f"max_skills={cfg.max_skills}, hidden_dim={cfg.hidden_dim}, seeds={cfg.seeds}"),
             # the stacked positions, their copy into (K, E, L, d), and each rollout's state and layers
             ("the evaluation rollouts", 3 * positions + rollouts * (p.obs_dim + 4 * cfg.hidden_dim) * _FLOAT,
              f"max_skills={cfg.max_skills} x eval_episodes={cfg.eval_episodes} x "
              f"episode_length={p.T}, seeds={cfg.seeds}")]
    # an episode's random keys, drawn at once for its scan
    parts.append(("one episode's random keys", cfg.seeds * 2 * (engine.loop.segment_length + 1) * 2 * 4,
                  f"episode_length={engine.loop.segment_length}"))
    if p.guidance and cfg.guide.reward:
        search = cfg.seeds * p.capacity * cfg.guide.walk_repeats
        parts.append(("the guide search's rollouts and random walks",
                      3 * search * (p.T + 1 + p.guidance.walk_length) * p.disc_dim * _FLOAT + search * (p.obs_dim + 4 * cfg.hidden_dim) * _FLOAT,
                      f"max_skills={cfg.max_skills} x guide.walk_repeats={cfg.guide.walk_repeats} x (episode_length={p.T} "
                      f"+ guide.walk_fraction={cfg.guide.walk_fraction} x episode_length), seeds={cfg.seeds}"))
    return parts


def check(engine, keys, budgets, available: int | None = None) -> None:
    """Refuse a program whose buffers would not fit in ``available`` bytes (the device's)."""
    parts = estimate(engine, keys, budgets)
    total = sum(b for _, b, _ in parts)
    available = device_memory() if available is None else available
    if total > USABLE * available:
        name, size, settings = max(parts, key=lambda part: part[1])
        raise ConfigError(f"this run would need {_gib(total)} of memory and the device has {_gib(available)}: "
                          f"{name} alone would take {_gib(size)} ({settings}); lower one of these settings")


def _gib(n: int) -> str:
    return f"{n / 2**30:,.1f} GiB"
