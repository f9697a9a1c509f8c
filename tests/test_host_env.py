"""The host-stepped environment interface (envs/host.py) on the NumPy maze: its dynamics equal
the pure-JAX maze's, it runs inside compiled and vmapped programs, and it trains end to end
with the pure-JAX maze's coverage."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from discodance import envs
from discodance.cli import main
from discodance.envs import maze2d, numpy_maze
from discodance.envs.layouts import PAPER_MAZES


@pytest.mark.parametrize("maze", PAPER_MAZES)
def test_numpy_wall_rule_is_the_jax_maze_rule(maze):
    """Random walks from the start: every move lands where the JAX maze's does (given the same
    back-off draws), collisions, slides and corners included."""
    env = envs.make(f"maze/{maze}")
    walls = numpy_maze.Walls(env.layout)
    rng = np.random.default_rng(1)
    n = 400
    move = jax.jit(jax.vmap(lambda p, a, b: maze2d.move(p, a, b, env.tables)))
    p = np.array(env.layout.start_cell, float) + rng.uniform(-0.4, 0.4, (n, 2))
    blocked = 0
    for _ in range(6):
        a = rng.uniform(-1, 1, (n, 2)) * env.action_range
        b = rng.uniform(maze2d.BACKOFF_MIN, maze2d.BACKOFF_MAX, (n, maze2d.MAX_DEPTH))
        ours = np.stack([numpy_maze.move(pi, ai, bi, walls) for pi, ai, bi in zip(p, a, b)])
        theirs = np.asarray(move(*(x.astype(np.float32) for x in (p, a, b))))
        np.testing.assert_allclose(ours, theirs, atol=1e-4)
        blocked += int((np.abs(ours - (p + a)).max(-1) > 1e-6).sum())
        p = ours
    assert blocked > n // 4  # the walk met walls often enough to test the rule


def test_host_env_steps_inside_jit_and_vmap():
    env = envs.make("numpy-maze/y")
    assert not env.pure_jax and env.obs_dim == 2 and env.episode_length == 30

    @jax.jit
    def rollout(keys):
        states = jax.vmap(env.reset)(keys)
        return jax.lax.scan(lambda s, a: (jax.vmap(env.step)(s, a), env.position(s.obs)), states,
                            jnp.full((5, keys.shape[0], 2), 0.5))

    final, path = rollout(jax.random.split(jax.random.PRNGKey(0), 3))
    start = np.asarray(path[0])
    np.testing.assert_allclose(start, np.asarray(jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(0), 3)).obs))
    assert path.shape == (5, 3, 2) and int(final.t[0]) == 5
    assert (np.abs(start - np.array(env.layout.start_cell)) <= 0.5).all()  # in the start cell
    # the simulator's state rides in the environment state, as float64 bits
    np.testing.assert_allclose(np.asarray(final.sim).view(np.float64), np.asarray(final.obs), atol=1e-6)
    # the same seeds give the same trajectories: the randomness comes from JAX's keys
    np.testing.assert_array_equal(rollout(jax.random.split(jax.random.PRNGKey(0), 3))[1], path)


@pytest.mark.slow
def test_host_stepped_maze_trains_with_the_pure_maze_coverage(tmp_path, capsys):
    """DIAYN trains end to end on the NumPy maze stepped on the host, and covers what it
    covers on the pure-JAX maze with the same seeds, within two standard errors."""
    settings = {"hidden_dim": 32, "batch_size": 32, "replay_size": 2000, "check_every": 500, "seed_steps": 200,
                "skills": 4, "max_skills": 4, "eval_episodes": 2, "eval_every": 1500, "checkpoint_every": 1500}
    coverage = {}
    for family in ("maze", "numpy-maze"):
        run = tmp_path / family
        args = ["train", "--env", f"{family}/bottleneck", "--method", "diayn", "--seeds", "4", "--steps", "3000",
                "--out", str(run), "--no-progress"] + [x for k, v in settings.items() for x in ("--set", f"{k}={v}")]
        assert main(args) == 0, capsys.readouterr().err
        coverage[family] = np.array(json.loads((run / "eval.json").read_text())["coverage"])
    pure, host = coverage["maze"], coverage["numpy-maze"]
    se = np.sqrt(pure.var(ddof=1) / len(pure) + host.var(ddof=1) / len(host))
    assert abs(pure.mean() - host.mean()) <= 2 * se + 1.0, (pure, host)
    assert host.min() > 5  # the skills left the start area: a trained policy, not a stuck one
