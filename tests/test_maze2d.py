"""Maze dynamics against the wall data: no move crosses a wall, hand-worked slides."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import discodance
from discodance.envs.maze2d import BACKOFF_MIN, move_with_path

MAZES = ["empty", "y", "w", "s", "bottleneck"]


def crossed_walls(path, walls):
    """Wall segments properly crossed by the polyline ``path`` (k, 2). Passing within 1e-4
    of a wall's end point is not counted: float32 cannot tell such corner passes apart."""
    hits = []
    for p, q in zip(path[:-1], path[1:]):
        for wall in walls:
            (ax, ay), (bx, by) = wall
            axis = 0 if ax == bx else 1  # the wall's normal: 0 for a vertical wall
            line, (lo, hi) = wall[0][axis], sorted((wall[0][1 - axis], wall[1][1 - axis]))
            if (p[axis] - line) * (q[axis] - line) < 0:
                t = (line - p[axis]) / (q[axis] - p[axis])
                along = p[1 - axis] + t * (q[1 - axis] - p[1 - axis])
                if lo + 1e-4 < along < hi - 1e-4:
                    hits.append(wall)
    return hits


def random_paths(env, key, n_envs=128, n_steps=120):
    """Positions and move paths of random-action walks, (steps*envs, depth+2, 2)."""
    tables, r = env.tables, env.action_range
    move = jax.vmap(lambda p, a, b: move_with_path(p, a, b, tables))

    def body(p, k):
        ka, kb, kc = jax.random.split(k, 3)
        a = jax.random.uniform(ka, (n_envs, 2), minval=-r, maxval=r)
        # a share of extreme and axis-aligned actions, where corner cases live
        a = jnp.where(jax.random.bernoulli(kc, 0.3, (n_envs, 2)), jnp.sign(a) * r, a)
        b = jax.random.uniform(kb, (n_envs, 3), minval=BACKOFF_MIN, maxval=0.01)
        new_p, path = move(p, a, b)
        return new_p, path

    starts = jax.vmap(env.sample_start)(jax.random.split(key, n_envs))
    _, paths = jax.lax.scan(body, starts, jax.random.split(key, n_steps))
    return np.asarray(paths).reshape(-1, paths.shape[-2], 2)


@pytest.mark.parametrize("name", MAZES)
def test_random_moves_never_cross_a_wall(name):
    env = discodance.envs.make(f"maze/{name}")
    paths = random_paths(env, jax.random.PRNGKey(MAZES.index(name)))
    walls = np.asarray(env.walls, float)
    bad = [i for i, path in enumerate(paths[:4000]) if crossed_walls(path, walls)]
    assert not bad, f"{len(bad)} moves crossed a wall, first: {paths[bad[0]]}"
    # every position lies in a reachable cell of the layout
    layout = env.layout
    reach = layout.reachable_cells()
    end = paths[:, -1]
    ix = np.round(end[:, 0]).astype(int) - layout.x_cells[0]
    iy = np.round(end[:, 1]).astype(int) - layout.y_cells[0]
    assert (ix >= 0).all() and (iy >= 0).all()
    assert reach[ix, iy].all()


def test_slide_along_a_wall():
    """Bottleneck, from (4, 2) by (1, 0.5): the wall x = 4.5 (y in [1.5, 4.5]) is hit halfway,
    at (4.5, 2.25); back off by u in x and slide the remaining half of dy: (4.5 - u, 2.5)."""
    env = discodance.envs.make("maze/bottleneck")
    p, path = move_with_path(jnp.array([4.0, 2.0]), jnp.array([1.0, 0.5]), jnp.array([0.005, 0.006, 0.007]),
                             env.tables)
    np.testing.assert_allclose(p, [4.495, 2.5], atol=1e-6)
    np.testing.assert_allclose(path[1], [4.495, 2.25], atol=1e-6)


def test_free_move_through_the_door():
    """(4, 1) -> (5, 1) passes the start room's door (x = 4.5, y in [0.5, 1.5])."""
    env = discodance.envs.make("maze/bottleneck")
    p, _ = move_with_path(jnp.array([4.0, 1.0]), jnp.array([1.0, 0.0]), jnp.full(3, 0.005), env.tables)
    np.testing.assert_allclose(p, [5.0, 1.0], atol=1e-6)


def test_corner_tie_goes_to_the_bottom_wall_then_the_left():
    """From (0.2, 0.2) by (-1, -1) both outer walls are met at f = 0.7. The tie goes to
    'down' (alphabetical): stop at y = -0.5, back off by 0.005; the remaining (-0.3, 0)
    is blocked at once by the left wall: back off by 0.006 from x = -0.5."""
    env = discodance.envs.make("maze/bottleneck")
    p, _ = move_with_path(jnp.array([0.2, 0.2]), jnp.array([-1.0, -1.0]), jnp.array([0.005, 0.006, 0.007]),
                          env.tables)
    np.testing.assert_allclose(p, [-0.494, -0.495], atol=1e-5)


def test_crossing_two_lines_in_one_step_is_blocked_at_the_first_wall():
    """Y maze: from (0, -4) by (0.95, 0): no wall between (0,-4) and (1,-4): free move."""
    env = discodance.envs.make("maze/y")
    p, _ = move_with_path(jnp.array([0.0, -4.0]), jnp.array([0.95, 0.0]), jnp.full(3, 0.005), env.tables)
    np.testing.assert_allclose(p, [0.95, -4.0], atol=1e-6)
    # from (0, -3) right: the wall x = 0.5 (y in [-3.5, -2.5]) blocks at once
    p, _ = move_with_path(jnp.array([0.0, -3.0]), jnp.array([0.95, 0.3]), jnp.full(3, 0.005), env.tables)
    np.testing.assert_allclose(p, [0.495, -2.7], atol=1e-5)


def test_actions_are_clipped_to_the_range():
    env = discodance.envs.make("maze/y")
    state = env.reset(jax.random.PRNGKey(0))
    big = env.step(state, jnp.array([5.0, -5.0]))
    clipped = env.step(state, jnp.array([0.95, -0.95]))
    np.testing.assert_array_equal(big.obs, clipped.obs)


@pytest.mark.parametrize("name", ["y", "bottleneck"])
def test_start_distribution(name):
    env = discodance.envs.make(f"maze/{name}")
    starts = np.asarray(jax.vmap(env.sample_start)(jax.random.split(jax.random.PRNGKey(1), 4000)))
    assert (np.abs(starts) <= 0.5).all()
    sides = env.layout.wall_sides()
    i, j = -env.layout.x_cells[0], -env.layout.y_cells[0]
    # within 0.05 of a walled side: never; open sides are not restricted
    for side, coord, sign in [("left", 0, -1), ("right", 0, 1), ("down", 1, -1), ("up", 1, 1)]:
        near = (sign * starts[:, coord]) > 0.45
        assert near.any() != bool(sides[side][i, j]), side
    assert abs(starts.mean(0)).max() < 0.1 or name == "y"


def test_empty_maze_has_the_release_fixed_start():
    env = discodance.envs.make("maze/empty")
    np.testing.assert_array_equal(env.reset(jax.random.PRNGKey(3)).obs, [0.0, -1.0])


def test_reset_step_jit_and_vmap_over_envs():
    env = discodance.envs.make("maze/bottleneck")
    keys = jax.random.split(jax.random.PRNGKey(0), 8)
    states = jax.jit(jax.vmap(env.reset))(keys)
    assert states.obs.shape == (8, 2)
    step = jax.jit(jax.vmap(env.step))
    for _ in range(env.episode_length):
        states = step(states, jnp.ones((8, 2)))
    assert bool(states.done.all()) and int(states.t[0]) == 50
    assert env.episode_length == 50 and discodance.envs.make("maze/s").episode_length == 30
    assert env.walls.shape == (61, 2, 2)
    assert env.extent == ((-0.5, 9.5), (-0.5, 9.5))
    assert discodance.envs.make("maze/w").action_range == 0.95
