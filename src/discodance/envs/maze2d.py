"""The 2D point mazes of EDL / DISCO-DANCE in pure JAX.

The state is the position p = (x, y); an action is a displacement (dx, dy), clipped to
[-r, r] per axis. A move that would cross a wall stops at the earliest blocked crossing,
backs off from the wall by a small random amount and slides along it with the rest of
the motion, up to recursion depth 3 (docs/environments.md states the rule in full).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from discodance.core.types import Env, EnvState
from discodance.envs.layouts import MazeLayout

MAX_DEPTH = 3
BACKOFF_MAX = 0.01
# The release backs off by u ~ U[0, 0.01). We keep u >= 1e-5 so that, in float32, a point
# that stopped at a wall always rounds into the cell it came from (see docs/deviations.md).
BACKOFF_MIN = 1e-5
START_PROBE = 0.05
# Crossings of the two axes closer than this (as fractions of the motion) count as simultaneous.
TIE_TOLERANCE = 1e-4
_PAD = 2  # cells of wall-free padding around the grid in the lookup tables
# Tie-break for crossings at the same fraction: the side names in alphabetical order.
_RANK = {"down": 0, "left": 1, "right": 2, "up": 3}


class WallTables:
    """Per-cell wall flags as JAX arrays, padded so that any nearby cell can be looked up."""

    def __init__(self, layout: MazeLayout):
        sides = layout.wall_sides()
        pad = lambda a: jnp.asarray(np.pad(a, _PAD))
        self.right, self.left = pad(sides["right"]), pad(sides["left"])
        self.up, self.down = pad(sides["up"]), pad(sides["down"])
        self.origin = jnp.asarray([layout.x_cells[0] - _PAD, layout.y_cells[0] - _PAD], jnp.float32)
        self.shape = self.right.shape

    def lookup(self, table: jax.Array, cell: jax.Array) -> jax.Array:
        """Whether integer-valued cells (..., 2) have the wall of ``table``."""
        idx = (cell - self.origin).astype(jnp.int32)
        ix = jnp.clip(idx[..., 0], 0, self.shape[0] - 1)
        iy = jnp.clip(idx[..., 1], 0, self.shape[1] - 1)
        return table[ix, iy]


def _axis_lines(p, a, axis):
    """The (at most two) half-integer lines the motion crosses on one axis.

    Returns the fraction f of the motion at each candidate crossing, whether the
    candidate is real, the line's coordinate and the motion's direction (+1/-1).
    """
    d = a[axis]
    c0, c1 = jnp.round(p[axis]), jnp.round(p[axis] + d)
    direction = jnp.where(d > 0, 1.0, -1.0)
    j = jnp.arange(2, dtype=jnp.float32)
    line = c0 + direction * (j + 0.5)
    valid = j < jnp.abs(c1 - c0)
    f = (line - p[axis]) / jnp.where(d == 0, 1.0, d)
    return f, valid, line, direction


def _cells_before(c0, direction, f_other, valid_other, f):
    """The cell on the other axis at fractions f: its start cell, advanced by each of its
    crossings that come earlier. Returns (cell if the other axis's near-ties have not
    happened yet, cell if they have)."""
    before = (valid_other[None, :] & (f_other[None, :] < f[:, None] - TIE_TOLERANCE)).sum(-1)
    by_tie = (valid_other[None, :] & (f_other[None, :] < f[:, None] + TIE_TOLERANCE)).sum(-1)
    return c0 + direction * before, c0 + direction * by_tie


def earliest_blocked_crossing(p, a, tables: WallTables):
    """The earliest blocked wall crossing of the straight motion p -> p + a.

    A crossing is blocked when the cell being left has a wall on the side crossed. That
    cell is exact on the crossing's axis; on the other axis it is found from the order
    of the two axes' crossings. Crossings of both axes at (nearly) the same fraction
    block if either order would be blocked, so the point cannot squeeze diagonally
    through the junction of two walls.

    Returns (blocked, f, axis, line, cell): whether any crossing is blocked, its fraction
    along the motion, the axis of the wall's normal (0: a vertical wall), the wall line's
    coordinate on that axis and the cell being left. Ties in f go to the side name first
    in the alphabet.
    """
    fx, vx, lx, dx = _axis_lines(p, a, 0)
    fy, vy, ly, dy = _axis_lines(p, a, 1)
    c0 = jnp.round(p)
    # crossings of vertical lines (x): the cell's x is the line's near side
    near_x = lx - 0.5 * dx
    y_early, y_late = _cells_before(c0[1], dy, fy, vy, fx)
    wall_x = lambda y: jnp.where(dx > 0, tables.lookup(tables.right, jnp.stack([near_x, y], -1)),
                                 tables.lookup(tables.left, jnp.stack([near_x, y], -1)))
    blocked_x = vx & (wall_x(y_early) | wall_x(y_late))
    # crossings of horizontal lines (y)
    near_y = ly - 0.5 * dy
    x_early, x_late = _cells_before(c0[0], dx, fx, vx, fy)
    wall_y = lambda x: jnp.where(dy > 0, tables.lookup(tables.up, jnp.stack([x, near_y], -1)),
                                 tables.lookup(tables.down, jnp.stack([x, near_y], -1)))
    blocked_y = vy & (wall_y(x_early) | wall_y(x_late))

    f = jnp.concatenate([fx, fy])
    blocked = jnp.concatenate([blocked_x, blocked_y])
    rank = jnp.concatenate([jnp.where(dx > 0, _RANK["right"], _RANK["left"]) * jnp.ones(2, jnp.int32),
                            jnp.where(dy > 0, _RANK["up"], _RANK["down"]) * jnp.ones(2, jnp.int32)])
    line = jnp.concatenate([lx, ly])
    cell = jnp.concatenate([jnp.stack([near_x, y_early], -1), jnp.stack([x_early, near_y], -1)])
    key = jnp.where(blocked, f, jnp.inf)
    first = blocked & (key == key.min())
    idx = jnp.argmin(jnp.where(first, rank, 99))
    return blocked.any(), key[idx], (idx >= 2).astype(jnp.int32), line[idx], cell[idx]


def _collide(p, a, finished, backoff, tables: WallTables):
    """One recursion level of the wall rule: move p by a up to the earliest blocked crossing,
    back off by ``backoff`` (None at the last level: stop on the wall line) and return what is
    left of the motion along the wall. ``finished``: an earlier level ended the move."""
    blocked, f, axis, line, cell = earliest_blocked_crossing(p, a, tables)
    stop = p + f * a
    stop = stop.at[axis].set(line)  # exactly on the wall line
    if backoff is not None:
        direction = jnp.sign(a[axis])
        stop = stop.at[axis].add(-direction * backoff)
        remaining = jnp.where(axis == 0, jnp.array([0.0, 1.0]), jnp.array([1.0, 0.0])) * (1 - f) * a
    else:
        remaining = jnp.zeros(2)
    # Float32 guard: the stop lies in the cell being left. Keeping it BACKOFF_MIN inside
    # that cell means rounding can never place it beyond the wall (e.g. at a corner tie).
    stop = jnp.clip(stop, cell - 0.5 + BACKOFF_MIN, cell + 0.5 - BACKOFF_MIN)
    new_p = jnp.where(blocked, stop, p + a)
    p = jnp.where(finished, p, new_p)
    finished = finished | ~blocked | (backoff is None)
    a = jnp.where(finished, jnp.zeros(2), remaining)
    return p, a, finished


def move_with_path(p, a, backoff, tables: WallTables):
    """One displacement with collisions; returns the final position and the path.

    ``backoff`` holds the MAX_DEPTH uniform back-off distances. The path has the
    start, the point reached after each recursion level, shape (MAX_DEPTH + 2, 2).
    The levels that back off are a scan (one copy of the rule in the compiled program).
    """
    def level(carry, u):
        p, a, finished = _collide(*carry, u, tables)
        return (p, a, finished), p

    (q, a, finished), points = jax.lax.scan(level, (p, a, jnp.asarray(False)), backoff)
    q, _, _ = _collide(q, a, finished, None, tables)
    return q, jnp.concatenate([p[None], points, q[None]])


def move(p, a, backoff, tables: WallTables):
    """The position after displacing p by a, with the maze's wall rule."""
    return move_with_path(p, a, backoff, tables)[0]


class Maze2D(Env):
    """A 2D maze environment; ``discodance.envs.make("maze/bottleneck")`` builds one.

    Attributes: ``walls`` (n, 2, 2) unit wall segments; ``extent`` ((xmin, xmax),
    (ymin, ymax)); ``episode_length``; ``action_range`` r (actions are clipped to [-r, r]).
    """

    pure_jax = True
    obs_dim = 2
    action_dim = 2

    def __init__(self, layout: MazeLayout, name: str, episode_length: int | None = None,
                 action_range: float | None = None):
        self.layout = layout
        self.name = name
        self.walls = layout.walls
        self.extent = layout.extent
        self.episode_length = int(episode_length or layout.episode_length)
        self.action_range = float(action_range or layout.action_range)
        self.tables = WallTables(layout)
        self._start_cell = jnp.asarray(layout.start_cell, jnp.float32)
        self._fixed_start = None if layout.fixed_start is None else jnp.asarray(layout.fixed_start, jnp.float32)
        # what makes two mazes the same environment: equal mazes share their jitted step and reset
        self._key = (np.asarray(layout.walls, np.float64).tobytes(), layout.x_cells, layout.y_cells,
                     layout.start_cell, layout.fixed_start, self.episode_length, self.action_range)

    def __eq__(self, other):
        return isinstance(other, Maze2D) and self._key == other._key

    def __hash__(self):
        return hash(self._key)

    def coverage_buckets(self, bins: int):
        return self.layout.reachable_buckets(bins)

    def position(self, obs):
        return obs[..., :2]

    def sample_start(self, key):
        """A start position: uniform in the start cell, rejecting points within
        START_PROBE of one of its walls (or the layout's fixed start)."""
        if self._fixed_start is not None:
            return self._fixed_start

        def candidate(k):
            u = jax.random.uniform(k, (2,), minval=-0.5, maxval=0.5)
            p = self._start_cell + u
            blocked = earliest_blocked_crossing(p, START_PROBE * jnp.sign(u), self.tables)[0]
            return p, blocked

        def body(carry):
            k, _, _ = carry
            k, sub = jax.random.split(k)
            p, blocked = candidate(sub)
            return k, p, blocked

        _, p, _ = jax.lax.while_loop(lambda c: c[2], body, (key, self._start_cell, jnp.asarray(True)))
        return p

    # Reset and step are jitted (the maze a static argument, equal mazes one) so that a training
    # program traces the wall rule once, not at every place it steps; XLA inlines the calls, so
    # the compiled program is the same.
    @functools.partial(jax.jit, static_argnums=0)
    def reset(self, key) -> EnvState:
        key, start_key = jax.random.split(key)
        p = self.sample_start(start_key)
        zero = jnp.zeros((), jnp.float32)
        return EnvState(obs=p, reward=zero, done=jnp.asarray(False), t=jnp.zeros((), jnp.int32), key=key)

    @functools.partial(jax.jit, static_argnums=0)
    def step(self, state: EnvState, action) -> EnvState:
        key, noise_key = jax.random.split(state.key)
        backoff = jax.random.uniform(noise_key, (MAX_DEPTH,), minval=BACKOFF_MIN, maxval=BACKOFF_MAX)
        a = jnp.clip(action, -self.action_range, self.action_range)
        p = move(state.obs, a, backoff, self.tables)
        t = state.t + 1
        return EnvState(obs=p, reward=jnp.zeros((), jnp.float32), done=t >= self.episode_length, t=t, key=key)
