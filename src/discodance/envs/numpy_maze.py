"""The 2D mazes stepped on the host in NumPy: ``numpy-maze/<maze>``, a ``HostSimulator``.

The same dynamics as ``envs/maze2d.py`` (docs/environments.md states the wall rule), written
again as plain per-point code in float64. It serves two ends: an environment that exercises
the host-stepped path of the training program end to end (``envs/host.py``), and an
independent implementation of the wall rule that the pure-JAX maze is tested against
(``tests/test_host_env.py``). Its randomness differs from the JAX maze's (each step draws its
back-off from its own seed), so runs match the pure-JAX maze's in distribution, not bit for bit.
"""

from __future__ import annotations

import numpy as np

from discodance.envs.host import HostSimulator
from discodance.envs.layouts import MazeLayout
from discodance.envs.maze2d import BACKOFF_MAX, BACKOFF_MIN, MAX_DEPTH, START_PROBE, TIE_TOLERANCE

# Tie-break for crossings at the same fraction: the side names in alphabetical order (as maze2d).
_RANK = {"down": 0, "left": 1, "right": 2, "up": 3}


class Walls:
    """Which sides of each cell have a wall; cells outside the grid have none."""

    def __init__(self, layout: MazeLayout):
        self.sides = layout.wall_sides()
        self.x0, self.y0 = layout.x_cells[0], layout.y_cells[0]
        self.shape = self.sides["right"].shape

    def has(self, side: str, x: float, y: float) -> bool:
        i, j = int(round(x)) - self.x0, int(round(y)) - self.y0
        return 0 <= i < self.shape[0] and 0 <= j < self.shape[1] and bool(self.sides[side][i, j])


def _crossings(p: float, d: float):
    """The fractions of the motion p -> p + d at which it crosses half-integer lines, and the lines."""
    c0, c1 = round(p), round(p + d)
    step = 1.0 if d > 0 else -1.0
    lines = [c0 + step * (j + 0.5) for j in range(int(abs(c1 - c0)))]
    return [(line - p) / d for line in lines], lines


def earliest_blocked_crossing(p, a, walls: Walls):
    """(blocked, f, axis, line, cell) of the earliest blocked crossing of p -> p + a, as
    ``maze2d.earliest_blocked_crossing``: the cell being left is exact on the crossing's axis
    and found from the order of crossings on the other; near-simultaneous crossings of both
    axes block if either order would."""
    start = (round(p[0]), round(p[1]))
    found = []  # (f, rank, axis, line, cell)
    for axis in (0, 1):
        other = 1 - axis
        fs, lines = _crossings(p[axis], a[axis])
        other_fs, _ = _crossings(p[other], a[other]) if a[other] != 0 else ([], [])
        other_step = 1.0 if a[other] > 0 else -1.0
        forward = a[axis] > 0
        side = ("right" if forward else "left") if axis == 0 else ("up" if forward else "down")
        for f, line in zip(fs, lines):
            near = line - (0.5 if forward else -0.5)
            early = start[other] + other_step * sum(g < f - TIE_TOLERANCE for g in other_fs)
            late = start[other] + other_step * sum(g < f + TIE_TOLERANCE for g in other_fs)
            cells = [(near, c) if axis == 0 else (c, near) for c in (early, late)]
            if any(walls.has(side, *cell) for cell in cells):
                found.append((f, _RANK[side], axis, line, np.array(cells[0], float)))
    if not found:
        return False, np.inf, 0, 0.0, None
    f, _, axis, line, cell = min(found, key=lambda c: (c[0], c[1]))
    return True, f, axis, line, cell


def move(p, a, backoff, walls: Walls):
    """The position after displacing p by a with the wall rule: stop at the earliest blocked
    crossing, back off by ``backoff[depth]`` and slide with the rest of the motion, up to
    MAX_DEPTH times."""
    p, a = np.array(p, float), np.array(a, float)
    for depth in range(MAX_DEPTH + 1):
        blocked, f, axis, line, cell = earliest_blocked_crossing(p, a, walls)
        if not blocked:
            return p + a
        stop = p + f * a
        stop[axis] = line
        if depth < MAX_DEPTH:
            stop[axis] -= np.sign(a[axis]) * backoff[depth]
            remaining = (1 - f) * a
            remaining[axis] = 0.0
        # the stop lies inside the cell being left, as in maze2d
        p = np.clip(stop, cell - 0.5 + BACKOFF_MIN, cell + 0.5 - BACKOFF_MIN)
        if depth == MAX_DEPTH:
            return p
        a = remaining
    return p


class NumpyMaze(HostSimulator):
    """A maze as a ``HostSimulator``: the state is (x, y), the observation too."""

    obs_dim = 2
    action_dim = 2
    state_dim = 2

    def __init__(self, layout: MazeLayout, name: str, episode_length: int | None = None,
                 action_range: float | None = None):
        self.layout, self.name, self.walls, self.extent = layout, name, layout.walls, layout.extent
        self.episode_length = int(episode_length or layout.episode_length)
        self.action_range = float(action_range or layout.action_range)
        self._walls = Walls(layout)

    def coverage_buckets(self, bins: int):
        return self.layout.reachable_buckets(bins)

    def position(self, obs):
        return obs[..., :2]

    def _start(self, rng) -> np.ndarray:
        """Uniform in the start cell, rejecting points within START_PROBE of one of its walls."""
        if self.layout.fixed_start is not None:
            return np.array(self.layout.fixed_start, float)
        while True:
            u = rng.uniform(-0.5, 0.5, 2)
            p = np.array(self.layout.start_cell, float) + u
            if not earliest_blocked_crossing(p, START_PROBE * np.sign(u), self._walls)[0]:
                return p

    def reset(self, seeds):
        return np.stack([self._start(np.random.default_rng(int(s))) for s in seeds])

    def step(self, states, actions, seeds):
        actions = np.clip(actions.astype(float), -self.action_range, self.action_range)
        out = np.empty_like(states)
        for i, (p, a, s) in enumerate(zip(states, actions, seeds)):
            backoff = np.random.default_rng(int(s)).uniform(BACKOFF_MIN, BACKOFF_MAX, MAX_DEPTH)
            out[i] = move(p, a, backoff, self._walls)
        return out

    def observe(self, states):
        return states.astype(np.float32)
