"""Choosing the guide skill z*: the skill that owns the random-walk arrival state in the
lowest-density region (paper Eq. 3, Section 3.1; Appendix C and E.3 for the variants).

    z* = argmax_p max_r (1/k) sum_{s^j in N_k(s_pr)} ||s_pr - s^j||        (Eq. 3)

Every function here scores points by *sparseness* (higher = lower density) so that all
density estimators plug into the same argmax:

* ``knn_scores``  mean distance to the k nearest other points (the paper's choice)
* ``kde_scores``  minus the log of a Gaussian kernel density estimate
* ``cell_scores`` minus the number of points in the point's grid cell (Go-Explore cells)
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

DENSITIES = ("knn", "kde", "cells")
_BLOCK = 512  # query points per block, so that the distance matrix stays small


def _blocked_rows(fn, points):
    """Apply ``fn(query_block) -> (block,)`` over all points in blocks of _BLOCK rows."""
    n = points.shape[0]
    pad = (-n) % _BLOCK
    queries = jnp.pad(points, ((0, pad), (0, 0))).reshape(-1, min(_BLOCK, n + pad), points.shape[1])
    offsets = jnp.arange(queries.shape[0]) * queries.shape[1]
    out = jax.lax.map(lambda qo: fn(qo[0], qo[1]), (queries, offsets))
    return out.reshape(-1)[:n]


def _sq_distances(queries, points):
    return jnp.maximum(jnp.square(queries[:, None, :] - points[None, :, :]).sum(-1), 0.0)


def knn_scores(points, valid, k: int):
    """Mean Euclidean distance of each point to its k nearest *other* valid points.

    (The release counts the query itself among its k = 5 neighbours at distance 0; that
    ranks points exactly as k = 4 other neighbours do, which is our default.)
    Invalid points score -inf.
    """
    n = points.shape[0]
    k = min(k, n - 1)

    def block(queries, offset):
        d2 = _sq_distances(queries, points)
        rows = offset + jnp.arange(queries.shape[0])
        is_self = rows[:, None] == jnp.arange(n)[None, :]
        d2 = jnp.where(is_self | ~valid[None, :], jnp.inf, d2)
        nearest = -jax.lax.top_k(-d2, k)[0]
        return jnp.sqrt(nearest).mean(-1)

    scores = _blocked_rows(block, points)
    return jnp.where(valid, scores, -jnp.inf)


def kde_scores(points, valid, bandwidth: float | None = None):
    """Minus the log Gaussian KDE density at each point, fitted on the valid points.

    Bandwidth by Scott's rule (n^(-1/(d+4)) times the points' mean standard deviation)
    unless given.
    """
    n_valid = jnp.maximum(valid.sum(), 1)
    d = points.shape[1]
    if bandwidth is None:
        mean = (points * valid[:, None]).sum(0) / n_valid
        std = jnp.sqrt((jnp.square(points - mean) * valid[:, None]).sum(0) / n_valid).mean()
        h = jnp.maximum(std * n_valid ** (-1.0 / (d + 4)), 1e-6)
    else:
        h = jnp.asarray(bandwidth, jnp.float32)

    def block(queries, offset):
        d2 = _sq_distances(queries, points)
        logk = jnp.where(valid[None, :], -0.5 * d2 / h**2, -jnp.inf)
        return jax.scipy.special.logsumexp(logk, axis=-1)

    log_density = _blocked_rows(block, points) - jnp.log(n_valid) - d * jnp.log(h * jnp.sqrt(2 * jnp.pi))
    return jnp.where(valid, -log_density, -jnp.inf)


def cell_scores(points, valid, cell_size: float):
    """Minus the number of valid points sharing each point's grid cell (Appendix C)."""
    cells = jnp.floor(points / cell_size)

    def block(queries, offset):
        qc = jnp.floor(queries / cell_size)
        same = (qc[:, None, :] == cells[None, :, :]).all(-1) & valid[None, :]
        return same.sum(-1).astype(jnp.float32)

    counts = _blocked_rows(block, points)
    return jnp.where(valid, -counts, -jnp.inf)


def sparseness_scores(points, valid, density: str, knn_k: int = 4, kde_bandwidth: float | None = None,
                      cell_size: float = 0.5):
    """Score points (N, d) with the named density estimator; higher = lower density."""
    if density == "knn":
        return knn_scores(points, valid, knn_k)
    if density == "kde":
        return kde_scores(points, valid, kde_bandwidth)
    if density == "cells":
        return cell_scores(points, valid, cell_size)
    raise ValueError(f"unknown density {density!r}; choose from {DENSITIES}")


def select_guide(points, point_skill, valid, **density_kwargs):
    """Eq. 3: the skill owning the sparsest valid point. Returns (skill index, its score)."""
    scores = sparseness_scores(points, valid, **density_kwargs)
    best = jnp.argmax(scores)
    return point_skill[best].astype(jnp.int32), scores[best]
