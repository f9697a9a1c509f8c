"""The UPSIDE horizon diagnostic reads a node's depth from its padded execution and cuts it."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "scripts"))
import upside_horizon as horizon  # noqa: E402  (a script of the repository, not of the package)

T, OWN, MAX_DEPTH = 5, 10, 4  # 4 ancestor slots of 5 steps, then 10 own steps


def execution(rng, depth, still_steps=0):
    """start, (depth - 1) used ancestor slots, padding at the last position, own part; the
    last ``still_steps`` real ancestor steps do not move (an agent stuck at a wall)."""
    used = np.cumsum(rng.uniform(-1, 1, (1 + (depth - 1) * T, 2)), axis=0)
    if still_steps:
        used[-still_steps:] = used[-still_steps - 1]
    padding = np.repeat(used[-1:], (MAX_DEPTH - depth + 1) * T, axis=0)
    own = used[-1] + np.cumsum(rng.uniform(-1, 1, (OWN, 2)), axis=0)
    padded, real = (np.concatenate(p).astype(np.float32) for p in ((used, padding, own), (used, own)))
    return padded, real  # float32, as the rollouts are read


def test_depth_from_padding_and_cut_to_the_horizon():
    rng = np.random.default_rng(0)
    runs = [execution(rng, 3), execution(rng, 3, still_steps=T)]  # node 0: two episodes
    root_child = [execution(rng, 1)]                                     # node 1: no ancestors
    positions = np.stack([np.stack([r[0] for r in runs]), np.stack([root_child[0][0]] * 2)])
    (whole, depth), (root, root_depth) = (horizon.without_padding(p, T, OWN, MAX_DEPTH) for p in positions)
    assert (depth, root_depth) == (3, 1)
    np.testing.assert_array_equal(whole[0], runs[0][1])  # padding removed: 1 + 2*5 + 10 positions
    assert root.shape == (2, 1 + OWN, 2)
    held = horizon.held_after(whole, 12, positions.shape[-2])
    assert held.shape == positions.shape[1:]
    np.testing.assert_array_equal(held[1, :13], runs[1][1][:13])  # the first 12 steps: ancestors, 2 own
    assert (held[:, 13:] == held[:, 12:13]).all()  # then still at the 12th step's position
