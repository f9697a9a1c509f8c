"""The Ant mazes (envs/ant.py) against shared/reference/antmazes.md: geometry, body, physics,
observation, reset, coverage; and one short training through the host-stepped path."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

from discodance import envs  # noqa: E402
from discodance.envs.ant import INIT_HINGES, MAZES, AntMaze, near_wall, orientation_code  # noqa: E402
from discodance.eval.coverage import coverage_counts  # noqa: E402

S2 = np.sqrt(0.5)


@pytest.fixture(scope="module")
def pi():
    return AntMaze("pi", "ant/pi")


def test_model_sizes_physics_and_gears():
    for maze, gear in (("u", 30), ("pi", 10), ("empty", 10)):
        sim = AntMaze(maze, f"ant/{maze}")
        m = sim.model
        assert (m.nq, m.nv, m.nu) == (15, 14, 8)
        assert m.opt.timestep == pytest.approx(0.03)
        assert np.all(m.actuator_gear[:, 0] == gear) and np.all(m.actuator_ctrlrange == [-1, 1])
        assert sim.episode_length == 400 and sim.obs_dim == 31 and sim.action_dim == 8
    assert AntMaze("u", "ant/u", gear=10).model.actuator_gear[0, 0] == 10  # the setting


def test_integrator_is_rk4(pi):
    import mujoco
    assert pi.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4


def test_wall_boxes_are_the_reference_boxes(pi):
    import mujoco
    m = pi.model
    boxes = sorted((tuple(np.round(m.geom_pos[g, :2], 4)), tuple(np.round(m.geom_size[g], 4)))
                   for g in range(m.ngeom) if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith("wall"))
    expected = sorted(((cx, cy), (hx, hy, 1.0)) for (cx, cy), (hx, hy), _ in MAZES["pi"].walls)
    assert boxes == expected
    assert len(MAZES["u"].walls) == 5 and len(MAZES["pi"].walls) == 9 and len(MAZES["empty"].walls) == 4
    # the U's inner block spans x in [-1.25, 1.25], y in [-1.25, 3.5] (it touches the top wall)
    (cx, cy), (hx, hy), outer = MAZES["u"].walls[4]
    assert (cx - hx, cx + hx, cy - hy, cy + hy, outer) == (-1.25, 1.25, -1.25, 3.5, False)


def test_orientation_code_by_hand():
    np.testing.assert_allclose(orientation_code([1, 0, 0, 0]), [1, 0, 1, 0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(orientation_code([S2, 0, 0, S2]), [1, 0, 1, 0, 0, 1], atol=1e-12)   # yaw 90
    np.testing.assert_allclose(orientation_code([S2, S2, 0, 0]), [0, 1, 1, 0, 1, 0], atol=1e-12)   # roll 90
    np.testing.assert_allclose(orientation_code([0, 0, 0, 1]), [1, 0, 1, 0, -1, 0], atol=1e-12)    # yaw 180


def test_reset_is_the_start_region_four_yaws_initial_pose(pi):
    obs = pi.observe(pi.reset(np.arange(200, dtype=np.uint32)))
    x, y, z = obs[:, 0], obs[:, 1], obs[:, 2]
    assert ((-1.5 <= x) & (x <= -1.25)).all()
    # y in the start region [3.125, 3.875], but within 0.75 m of the top wall (y >= 4) rejected
    assert ((3.125 <= y) & (y < 3.25)).all()
    np.testing.assert_allclose(z, 0.565, atol=1e-6)
    np.testing.assert_allclose(obs[:, 3:7], np.tile([1, 0, 1, 0], (200, 1)), atol=1e-6)  # no roll or pitch
    yaws = {tuple(np.round(v, 5)) for v in obs[:, 7:9]}
    assert yaws == {(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)}
    np.testing.assert_allclose(obs[:, 9:17], np.tile(INIT_HINGES, (200, 1)), atol=1e-6)
    np.testing.assert_allclose(obs[:, 17:], 0.0)
    u = AntMaze("u", "ant/u").observe(AntMaze("u", "ant/u").reset(np.arange(50, dtype=np.uint32)))
    assert ((-2.5 <= u[:, 0]) & (u[:, 0] <= -2.25)).all() and np.allclose(u[:, 1], 2.5)
    assert not near_wall(MAZES["u"], -2.4, 2.5) and near_wall(MAZES["pi"], -1.4, 3.3)


def test_steps_are_a_function_of_state_and_action(pi):
    start = pi.reset(np.array([3, 4], np.uint32))
    action = np.random.default_rng(0).uniform(-1, 1, (2, 8)).astype(np.float32)
    a = pi.step(start, action, np.zeros(2, np.uint32))
    b = pi.step(start.copy(), action, np.array([7, 9], np.uint32))
    np.testing.assert_array_equal(a, b)
    assert pi.observe(a)[0, 17:].any()  # it moved
    # a still ant stays on the floor, within the maze
    s = start
    for _ in range(40):
        s = pi.step(s, np.zeros((2, 8), np.float32), np.zeros(2, np.uint32))
    obs = pi.observe(s)
    assert (obs[:, 2] > 0.2).all() and (np.abs(obs[:, :2] - pi.observe(start)[:, :2]) < 0.5).all()


def test_walls_are_solid(pi):
    # the torso thrown at 6 m/s towards the centre wall (x in [-0.1, 0.1]) from x = -1
    state = pi.reset(np.array([0], np.uint32))
    qpos, qvel = pi._qpos, pi._qvel
    state[0, qpos.start:qpos.start + 2] = (-1.0, 0.0)
    state[0, qvel.start] = 6.0
    xs = []
    for _ in range(20):
        state = pi.step(state, np.zeros((1, 8), np.float32), np.zeros(1, np.uint32))
        xs.append(pi.observe(state)[0, 0])
    assert max(xs) < -0.1 - 0.25 + 0.02  # the torso sphere (radius 0.25) stops at the wall
    assert max(xs) > -0.6                 # it did get there


def test_coverage_counts_every_bucket_out_of_100():
    env = envs.make("ant/pi")
    assert env.episode_length == 400 and env.obs_dim == 31
    # 0.8 m buckets over [-4, 4]^2: a path along y = 3.5 from x = -3.9 to -0.5 crosses 5 of them
    path = np.stack([np.linspace(-3.9, -0.5, 20), np.full(20, 3.5)], -1)[None]
    assert coverage_counts(env, path) == (5, 100)
    with pytest.raises(Exception, match="motor controls"):
        envs.make("ant/u", action_range=0.5)
    assert "ant/pi" in envs.known_envs() and envs.maze_level("ant/empty") == "ant"


@pytest.mark.slow
def test_a_method_trains_evaluates_and_resumes_bit_for_bit_on_an_ant_maze(tmp_path, capsys):
    import json
    import shutil

    from conftest import checkpoint_arrays, set_args
    from discodance.cli import main
    settings = {"hidden_dim": 32, "batch_size": 32, "replay_size": 2000, "check_every": 500, "seed_steps": 200,
                "skills": 4, "max_skills": 8, "guide.growth_threshold": 2, "guide.walk_repeats": 1, "eval_episodes": 1,
                "eval_every": 1000, "checkpoint_every": 500, "episode_length": 50}

    args = ["train", "--env", "ant/u", "--method", "disco-dance", "--seeds", "2", "--steps", "1500", "--out",
            str(tmp_path / "run"), "--no-progress", *set_args(settings)]
    assert main(args) == 0, capsys.readouterr().err
    summary = json.loads((tmp_path / "run" / "eval.json").read_text())
    assert summary["reachable_buckets"] == 100 and set(summary["protocols"]) == {"sampled", "policy-mean"}
    assert all(1 <= b <= 100 for b in summary["buckets"])  # the start bucket at least
    assert (tmp_path / "run" / "skills.png").exists()
    # as if killed after its last checkpoint before the end, then resumed: the same parameters,
    # replay and MuJoCo states as the run that went on
    killed = tmp_path / "killed"
    shutil.copytree(tmp_path / "run", killed)
    (killed / "checkpoint.prev.npz").replace(killed / "checkpoint.npz")
    meta = json.loads(bytes(np.load(killed / "checkpoint.npz")["__meta__"]).decode())
    assert max(meta["env_steps"]) < 1500
    assert main(["train", "--resume", str(killed), "--no-progress"]) == 0
    whole, resumed = checkpoint_arrays(tmp_path / "run" / "checkpoint.npz"), checkpoint_arrays(killed / "checkpoint.npz")
    assert whole.keys() == resumed.keys()
    assert not [k for k in whole if not np.array_equal(whole[k], resumed[k])]


def test_the_simulator_state_survives_the_trip_through_the_training_state(pi):
    # the env state carries MuJoCo's float64 state as uint32 bits (envs/host.py); a checkpoint
    # stores those bits, so a resumed run steps from exactly the state it stopped in
    from discodance.envs.host import _pack, _unpack
    states = pi.step(pi.reset(np.array([5, 6], np.uint32)), np.full((2, 8), 0.3, np.float32), np.zeros(2, np.uint32))
    back = _unpack(_pack(states))
    np.testing.assert_array_equal(back, states)
    action = np.full((2, 8), -0.7, np.float32)
    np.testing.assert_array_equal(pi.step(back, action, np.zeros(2, np.uint32)),
                                  pi.step(states, action, np.zeros(2, np.uint32)))
