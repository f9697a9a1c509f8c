"""State coverage: the paper's metric for the 2D mazes (Section 4.1, Appendix D.2).

The maze's own extent is cut into 10 x 10 equal buckets. A bucket is visited when any
point of any evaluation rollout falls in it; each transition s_t -> s_t+1 is densified
to 30 evenly spaced points along its segment (endpoints included). Coverage is the
visited share of the buckets the environment counts, in percent: on the 2D mazes those a
point can reach (flood fill from the start cell: 68 for Y/W/S, 100 for Empty and
Bottleneck), on the Ant mazes all 100. See docs/coverage.md for the choices and the release's bugs.
"""

from __future__ import annotations

import numpy as np

BINS = 10
POINTS_PER_SEGMENT = 30


def reachable_buckets(env, bins: int = BINS) -> np.ndarray:
    """Boolean (bins, bins) indexed [ix, iy]: the buckets coverage counts, as the environment
    says (``env.coverage_buckets``): on the 2D mazes those overlapping a reachable cell, on
    the Ant mazes all of them."""
    return np.asarray(env.coverage_buckets(bins), bool)


def densify(positions: np.ndarray, points_per_segment: int = POINTS_PER_SEGMENT) -> np.ndarray:
    """Points evenly spaced along each segment of trajectories (..., T, 2), as (N, 2)."""
    positions = np.asarray(positions, np.float64)
    traj = positions.reshape(-1, positions.shape[-2], 2)
    if traj.shape[1] < 2:
        return traj.reshape(-1, 2)
    t = np.linspace(0.0, 1.0, points_per_segment)[None, None, :, None]
    start, end = traj[:, :-1, None, :], traj[:, 1:, None, :]
    return (start + t * (end - start)).reshape(-1, 2)


def observed_extent(positions: list) -> tuple[tuple[float, float], tuple[float, float]]:
    """((xmin, xmax), (ymin, ymax)) of a list of trajectory arrays (..., T, 2): the range coverage
    counts over where an environment states none (a Gymnasium environment's unbounded position).
    An axis without spread is widened by 1e-6 on each side."""
    pts = np.concatenate([np.asarray(p, np.float64).reshape(-1, 2) for p in positions])
    lo, hi = pts.min(0), pts.max(0)
    flat = hi - lo < 1e-12
    lo, hi = np.where(flat, lo - 1e-6, lo), np.where(flat, hi + 1e-6, hi)
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))


def visited_buckets(env, positions, bins: int = BINS, extent=None) -> np.ndarray:
    """Boolean (bins, bins) indexed [ix, iy]: buckets any densified point falls in, over
    ``extent`` (default: the environment's).

    Buckets are half-open [lo, lo + width), except that the last row and column also
    hold their outer edge, so points lying on the outer wall count.
    """
    (xmin, xmax), (ymin, ymax) = extent or env.extent
    pts = densify(positions)
    fx = (pts[:, 0] - xmin) / (xmax - xmin) * bins
    fy = (pts[:, 1] - ymin) / (ymax - ymin) * bins
    inside = (fx >= 0) & (fx <= bins) & (fy >= 0) & (fy <= bins)
    ix = np.minimum(np.floor(fx[inside]).astype(int), bins - 1)
    iy = np.minimum(np.floor(fy[inside]).astype(int), bins - 1)
    out = np.zeros((bins, bins), bool)
    out[ix, iy] = True
    return out


def coverage_counts(env, positions, bins: int = BINS, extent=None) -> tuple[int, int]:
    """(visited reachable buckets, reachable buckets) for trajectories (..., T, 2)."""
    reach = reachable_buckets(env, bins)
    visited = visited_buckets(env, positions, bins, extent) & reach
    return int(visited.sum()), int(reach.sum())


def coverage(env, positions, bins: int = BINS) -> float:
    """State coverage in percent of the reachable buckets, for trajectories (..., T, 2).

    Pass the union of every skill's evaluation rollouts, each including its start state.
    """
    visited, reachable = coverage_counts(env, positions, bins)
    return 100.0 * visited / reachable
