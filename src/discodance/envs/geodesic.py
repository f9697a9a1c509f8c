"""Obstacle-aware distances in a walled maze: the Ant goal-reaching task's reward, minus the
shortest collision-free distance to the goal normalised so that its lowest value is -1 (the paper,
Section 4.2.2; docs/finetuning.md).

The free area is cut into square cells (0.05 m by default); a cell whose centre lies inside a
wall box (grown by ``inflate``) is blocked. ``scipy.sparse.csgraph.dijkstra`` on the 8-connected
graph of the free cells (edges of length ``cell`` and ``cell * sqrt(2)``; a diagonal step needs
both cells beside it free, so no path cuts a wall's corner) gives every cell's shortest-path
distance to the goal's cell. A distance looked up at (x, y) is its cell's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DistanceField:
    distance: np.ndarray   # (nx, ny) metres to the goal along free cells; inf where unreachable or blocked
    origin: tuple[float, float]
    cell: float

    def at(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) positions -> (...) distances of their cells (positions outside the grid take
        the nearest edge cell)."""
        xy = np.asarray(xy, np.float64)
        nx, ny = self.distance.shape
        ix = np.clip(np.floor((xy[..., 0] - self.origin[0]) / self.cell).astype(int), 0, nx - 1)
        iy = np.clip(np.floor((xy[..., 1] - self.origin[1]) / self.cell).astype(int), 0, ny - 1)
        return self.distance[ix, iy]

    @property
    def farthest(self) -> float:
        """The largest finite distance: the reward's normaliser."""
        return float(np.max(self.distance[np.isfinite(self.distance)]))


def blocked_cells(walls, free, cell: float, inflate: float = 0.0) -> np.ndarray:
    """(nx, ny) bool over ``free`` ((x0, x1), (y0, y1)): cells whose centre lies in a wall box
    ``((cx, cy), (hx, hy), ...)`` grown by ``inflate``."""
    (x0, x1), (y0, y1) = free
    xs = x0 + cell * (np.arange(int(round((x1 - x0) / cell))) + 0.5)
    ys = y0 + cell * (np.arange(int(round((y1 - y0) / cell))) + 0.5)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    blocked = np.zeros(gx.shape, bool)
    for (cx, cy), (hx, hy), *_ in walls:
        blocked |= (np.abs(gx - cx) < hx + inflate) & (np.abs(gy - cy) < hy + inflate)
    return blocked


def distance_field(walls, free, goal: tuple[float, float], cell: float = 0.05, inflate: float = 0.0) -> DistanceField:
    """Shortest 8-connected path length from every free cell of ``free`` to ``goal``'s cell."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    blocked = blocked_cells(walls, free, cell, inflate)
    nx, ny = blocked.shape
    index = np.arange(nx * ny).reshape(nx, ny)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"))
    rows, cols, lengths = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):  # each neighbour pair once
        i2, j2 = i + dx, j + dy
        inside = (i2 < nx) & (j2 >= 0) & (j2 < ny)
        a, b, a2, b2 = i[inside], j[inside], i2[inside], j2[inside]
        ok = ~blocked[a, b] & ~blocked[a2, b2]
        if dx and dy:  # a diagonal step passes between two side cells: both must be free
            ok &= ~blocked[a2, b] & ~blocked[a, b2]
        rows.append(index[a, b][ok]), cols.append(index[a2, b2][ok])
        lengths.append(np.full(int(ok.sum()), cell * np.hypot(dx, dy)))
    rows, cols, lengths = (np.concatenate(v) for v in (rows, cols, lengths))
    graph = coo_matrix((lengths, (rows, cols)), shape=(nx * ny, nx * ny)).tocsr()
    origin = (free[0][0], free[1][0])
    gx, gy = _cell(blocked.shape, origin, cell, goal)
    if blocked[gx, gy]:
        raise ValueError(f"the goal {goal} lies in a wall")
    distance = dijkstra(graph, directed=False, indices=index[gx, gy]).reshape(nx, ny)
    distance[blocked] = np.inf
    return DistanceField(distance, origin, cell)


def _cell(shape, origin, cell: float, xy) -> tuple[int, int]:
    ix = int(np.clip(np.floor((xy[0] - origin[0]) / cell), 0, shape[0] - 1))
    iy = int(np.clip(np.floor((xy[1] - origin[1]) / cell), 0, shape[1] - 1))
    return ix, iy
