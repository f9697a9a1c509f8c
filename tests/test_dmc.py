"""DeepMind Control (envs/dmc.py) against shared/reference/dmc_tasks.md: sizes, the cheetah's
ground, the eight task rewards (the suite's three against the suite itself, URLB's five by
hand), reset and stepping; and one short training through the host-stepped path."""

import numpy as np
import pytest

pytest.importorskip("dm_control")

from discodance import envs  # noqa: E402
from discodance.envs.dmc import DmcSim, task_reward  # noqa: E402


@pytest.fixture(scope="module")
def cheetah():
    return DmcSim("cheetah_run", "dmc/cheetah_run")


@pytest.fixture(scope="module")
def quadruped():
    return DmcSim("quadruped_walk", "dmc/quadruped_walk")


def _set_qpos_qvel(sim, qpos=None, qvel=None):
    """A state with the given qpos / qvel (others from a reset), forwarded into the physics."""
    state = sim.reset(np.array([0], np.uint32))[0]
    nq, nv = sim.model.nq, sim.model.nv  # (the physics state: time, qpos, qvel, ...)
    if qpos is not None:
        state[1:1 + nq] = qpos
    if qvel is not None:
        state[1 + nq:1 + nq + nv] = qvel
    sim._set(state)
    return state


def test_sizes_substeps_and_the_longer_ground(cheetah, quadruped):
    assert (cheetah.obs_dim, cheetah.action_dim, cheetah.substeps, cheetah.episode_length) == (17, 6, 1, 1000)
    assert (quadruped.obs_dim, quadruped.action_dim, quadruped.substeps) == (78, 12, 4)
    assert cheetah.physics.timestep() == pytest.approx(0.01) and quadruped.physics.timestep() == pytest.approx(0.005)
    assert cheetah.physics.named.model.geom_size["ground"][0] == 200.0  # URLB's ground (suite: 100)
    assert envs.make("dmc/quadruped_jump").obs_dim == 78 and "dmc/cheetah_flip" in envs.known_envs()
    assert envs.maze_level("dmc/cheetah_run") == "dmc"


def test_the_suite_tasks_reward_as_the_suite_does(cheetah, quadruped):
    from dm_control.suite import quadruped as suite_quadruped
    rng = np.random.default_rng(0)
    run_task = suite_quadruped.Move(suite_quadruped._RUN_SPEED, random=0)
    for sim, tasks in ((cheetah, {"cheetah_run": cheetah._task}),
                       (quadruped, {"quadruped_walk": quadruped._task, "quadruped_run": run_task})):
        states = sim.reset(np.arange(3, dtype=np.uint32))
        for _ in range(30):
            states = sim.step(states, rng.uniform(-1, 1, (3, sim.action_dim)).astype(np.float32), np.zeros(3, np.uint32))
            for name, task in tasks.items():
                ours = sim.reward(states, name)
                for i, state in enumerate(states):
                    sim._set(state)
                    assert ours[i] == pytest.approx(task.get_reward(sim.physics), abs=1e-6)


def test_cheetah_rewards_by_hand(cheetah):
    rest = cheetah.reset(np.array([1], np.uint32))
    assert cheetah.reward(rest, "cheetah_run")[0] < 0.01  # a cheetah at rest runs at 0
    # every body moving at +5 m/s along x: the torso subtree's velocity is 5, run = 0.5
    _set_qpos_qvel(cheetah, qvel=np.r_[5.0, np.zeros(8)])
    assert task_reward("cheetah_run", cheetah.physics) == pytest.approx(0.5, abs=1e-6)
    assert task_reward("cheetah_run_backward", cheetah.physics) == 0.0
    _set_qpos_qvel(cheetah, qvel=np.r_[-12.0, np.zeros(8)])
    assert task_reward("cheetah_run_backward", cheetah.physics) == 1.0
    # spinning about y: the flip reward is clip(L / 5, 0, 1) of the torso's angular momentum L
    for w in (2.0, -2.0, 40.0):
        _set_qpos_qvel(cheetah, qvel=np.r_[0.0, 0.0, w, np.zeros(6)])
        L = cheetah.physics.named.data.subtree_angmom["torso"][1]
        assert np.sign(L) == np.sign(w)
        assert task_reward("cheetah_flip", cheetah.physics) == pytest.approx(np.clip(L / 5, 0, 1))
        assert task_reward("cheetah_flip_backward", cheetah.physics) == pytest.approx(np.clip(-L / 5, 0, 1))
    assert task_reward("cheetah_flip", cheetah.physics) == 1.0  # 40 rad/s: far past the margin


def test_quadruped_rewards_by_hand(quadruped):
    from dm_control.suite.quadruped import _find_non_contacting_height
    physics = quadruped.physics
    with physics.reset_context():
        _find_non_contacting_height(physics, np.array([1.0, 0, 0, 0]))
    assert task_reward("quadruped_stand", physics) == pytest.approx(1.0)  # upright: u = (1 + 1) / 2
    h = physics.named.data.sensordata["center_of_mass"][2]
    assert task_reward("quadruped_jump", physics) == pytest.approx(min(0.5 + h / 2, 1.0))
    assert task_reward("quadruped_walk", physics) == pytest.approx(0.5 + physics.named.data.sensordata["velocimeter"][0], abs=1e-6)
    with physics.reset_context():
        _find_non_contacting_height(physics, np.array([0.0, 1.0, 0, 0]))  # upside down
    assert task_reward("quadruped_stand", physics) == pytest.approx(0.0, abs=1e-9)
    assert task_reward("quadruped_jump", physics) == pytest.approx(0.0, abs=1e-9)


def test_a_still_upright_quadruped_stands_at_about_one_per_step(quadruped):
    from dm_control.suite.quadruped import _find_non_contacting_height
    physics = quadruped.physics
    with physics.reset_context():
        _find_non_contacting_height(physics, np.array([1.0, 0, 0, 0]))
    import mujoco
    state = np.empty(quadruped.physics_dim)
    mujoco.mj_getState(quadruped.model, quadruped.data, state, quadruped._kind)
    states = np.concatenate([state, quadruped.data.sensordata[quadruped._late]])[None]
    rewards = []
    for _ in range(100):
        states = quadruped.step(states, np.zeros((1, 12), np.float32), np.zeros(1, np.uint32))
        rewards.append(quadruped.reward(states, "quadruped_stand")[0])
    assert min(rewards) > 0.95


def test_resets_follow_their_seed_and_steps_are_functions_of_state_and_action(quadruped):
    a, b = quadruped.reset(np.array([3, 3, 4], np.uint32)), quadruped.reset(np.array([3], np.uint32))
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.array_equal(a[0], a[2])  # another seed, another random orientation
    action = np.random.default_rng(1).uniform(-1, 1, (3, 12)).astype(np.float32)
    np.testing.assert_array_equal(quadruped.step(a, action, np.zeros(3, np.uint32)),
                                  quadruped.step(a.copy(), action, np.ones(3, np.uint32)))


@pytest.mark.parametrize("task", ["quadruped_walk", "cheetah_run"])
def test_observations_and_rewards_are_dm_controls_as_urlb_builds_the_environment(task):
    """The same seed and the same actions for 120 steps, here and in dm_control's own environment
    (``suite.load`` with actions rescaled from [-1, 1] to the actuators' ranges, URLB's wrapper):
    every observation and reward agrees, the quadruped's accelerometer and toe force/torque too
    (dm_control's step leaves those as its last substep computed them)."""
    from dm_control import suite
    domain, _, name = task.partition("_")
    sim = DmcSim(task, f"dmc/{task}", rewarded=True)
    theirs = suite.load(domain, name, task_kwargs={"random": 7})
    first = theirs.reset()
    states = sim.reset(np.array([7], np.uint32))
    flat = lambda obs: np.concatenate([np.asarray(v, np.float64).ravel() for v in obs.values()])  # noqa: E731
    np.testing.assert_allclose(sim.observe(states)[0], flat(first.observation), rtol=1e-5, atol=1e-5)
    spec = theirs.action_spec()
    rng = np.random.default_rng(0)
    for _ in range(120):
        a = rng.uniform(-1, 1, (1, sim.action_dim)).astype(np.float32)
        step = theirs.step(spec.minimum + (a[0].astype(np.float64) + 1) / 2 * (spec.maximum - spec.minimum))
        states = sim.step(states, a, np.zeros(1, np.uint32))
        np.testing.assert_allclose(sim.observe(states)[0], flat(step.observation), rtol=1e-5, atol=1e-5)
        assert sim.reward(states)[0] == pytest.approx(step.reward, abs=1e-5)


@pytest.mark.slow
def test_a_method_trains_on_dmc(tmp_path, capsys):
    import json

    from discodance.cli import main
    settings = {"hidden_dim": 32, "batch_size": 32, "replay_size": 2000, "check_every": 500, "seed_steps": 200,
                "skills": 4, "max_skills": 4, "eval_episodes": 1, "eval_every": 1500, "checkpoint_every": 1500,
                "episode_length": 50}
    args = ["train", "--env", "dmc/cheetah_run", "--method", "diayn", "--seeds", "2", "--steps", "1500", "--out",
            str(tmp_path / "run"), "--no-progress"] + [x for k, v in settings.items() for x in ("--set", f"{k}={v}")]
    assert main(args) == 0, capsys.readouterr().err
    summary = json.loads((tmp_path / "run" / "eval.json").read_text())
    assert summary["mean"] is None and summary["env_steps"] == [1500, 1500]  # no coverage on DMC
    assert "no coverage metric" in capsys.readouterr().out
    assert (tmp_path / "run" / "skills.png").exists()  # the trajectories in the discriminator's space


def test_skill_frames_render_each_skill_off_screen(cheetah):
    import jax

    from discodance.agents import networks as nets
    from discodance.eval.frames import skill_frames
    actor = nets.actor_init(jax.random.PRNGKey(0), cheetah.obs_dim, cheetah.action_dim, capacity=4, hidden=16)
    try:
        frames = skill_frames(cheetah, actor, [0, 3], steps=20, n_frames=3, height=24, width=32)
    except Exception as err:  # no EGL on this machine
        pytest.skip(f"no off-screen renderer: {err}")
    assert frames.shape == (2, 3, 24, 32, 3) and frames.dtype == np.uint8
    assert frames.std() > 1  # an image, not a blank
    assert not np.array_equal(frames[0, 0], frames[0, 2])  # the cheetah moved between the frames


def test_a_finetuning_environment_carries_its_tasks_reward_and_pretraining_none():
    import jax
    import jax.numpy as jnp
    task = envs.make("dmc/quadruped_stand", task="quadruped_stand")
    state = task.step(task.reset(jax.random.PRNGKey(3)), jnp.zeros(12))
    sim_state = np.ascontiguousarray(np.asarray(state.sim)).view(np.float64)[None]
    expected = task.sim.reward(sim_state)[0]
    assert 0 < float(state.reward) <= 1 and float(state.reward) == pytest.approx(expected, rel=1e-6)
    pretraining = envs.make("dmc/quadruped_stand")
    assert float(pretraining.step(pretraining.reset(jax.random.PRNGKey(3)), jnp.zeros(12)).reward) == 0.0
    with pytest.raises(Exception, match="is not a task of dmc/quadruped_stand: it has its own task"):
        envs.make("dmc/quadruped_stand", task="quadruped_walk")
    assert envs.tasks_of("dmc/quadruped_walk") == ("quadruped_stand", "quadruped_walk", "quadruped_run",
                                                   "quadruped_jump")
