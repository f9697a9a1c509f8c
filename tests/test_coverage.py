"""State coverage against values worked by hand."""

import numpy as np
import pytest

import discodance
from discodance.eval import coverage, coverage_counts, reachable_buckets
from discodance.eval.coverage import densify


@pytest.mark.parametrize("name,buckets", [("empty", 100), ("y", 68), ("w", 68), ("s", 68), ("bottleneck", 100)])
def test_reachable_buckets_come_from_the_layout(name, buckets):
    assert reachable_buckets(discodance.envs.make(f"maze/{name}")).sum() == buckets


def test_one_horizontal_step_in_the_bottleneck():
    """(0,0) -> (1,0): buckets are the unit cells; the segment touches cells x=0 and x=1."""
    env = discodance.envs.make("maze/bottleneck")
    assert coverage_counts(env, np.array([[0.0, 0.0], [1.0, 0.0]])) == (2, 100)
    assert coverage(env, np.array([[0.0, 0.0], [1.0, 0.0]])) == pytest.approx(2.0)


def test_vertical_step_is_densified():
    """Y maze, (0,0) -> (0,-1): buckets 0.5 wide; x = 0 is in column (0+0.5)/0.5 = 1,
    y runs from bucket row 9 (y=0) down to row 7 (y=-1): 3 of 68 buckets.
    (The release interpolates y as a function of x and gets this wrong.)"""
    env = discodance.envs.make("maze/y")
    assert coverage_counts(env, np.array([[0.0, 0.0], [0.0, -1.0]])) == (3, 68)
    assert coverage(env, np.array([[0.0, 0.0], [0.0, -1.0]])) == pytest.approx(300 / 68)


def test_densify_spacing():
    pts = densify(np.array([[0.0, 0.0], [2.9, 0.0]]))
    assert pts.shape == (30, 2)
    np.testing.assert_allclose(np.diff(pts[:, 0]), 0.1)


def test_outer_edge_counts_and_outside_points_do_not():
    env = discodance.envs.make("maze/bottleneck")
    on_edge = np.array([[[9.5, 9.5]]])  # top-right corner of the extent
    assert coverage_counts(env, on_edge) == (1, 100)
    outside = np.array([[[10.2, 3.0]]])
    assert coverage_counts(env, outside) == (0, 100)


def test_union_over_skills_and_rollouts():
    """Coverage is of the union: two skills visiting the same cell count it once."""
    env = discodance.envs.make("maze/bottleneck")
    skill_a = np.array([[0.0, 0.0], [0.0, 0.0]])
    skill_b = np.array([[0.0, 0.0], [0.0, 1.0]])
    trajs = np.stack([np.stack([skill_a, skill_a]), np.stack([skill_b, skill_a])])  # (skills, episodes, T, 2)
    assert coverage_counts(env, trajs) == (2, 100)


def test_full_coverage_of_the_s_maze():
    """A path through every reachable cell centre of S, in path order, covers all 68 buckets."""
    env = discodance.envs.make("maze/s")
    order = [(0, y) for y in range(0, -5, -1)] + [(1, -4), (2, -4)] + [(2, y) for y in range(-3, 1)]
    order += [(3, 0), (4, 0)] + [(4, y) for y in range(-1, -5, -1)]
    centres = np.array(order, float)
    # corner points of each cell too, so every 0.5 bucket of the cell is touched
    pts = np.concatenate([centres + d for d in ([0, 0], [-0.4, -0.4], [0.4, 0.4], [-0.4, 0.4], [0.4, -0.4])])
    assert coverage(env, pts[:, None, :]) == pytest.approx(100.0)
    assert coverage(env, centres[None]) < 100.0


def test_unreachable_buckets_never_count():
    """A point inside an enclosed cell of Y (1, -1) is not part of the coverage."""
    env = discodance.envs.make("maze/y")
    assert coverage_counts(env, np.array([[[1.0, -1.0]]])) == (0, 68)
