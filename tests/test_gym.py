"""Any Gymnasium environment through the adapter (envs/gym.py): the flattened observation, the
rescaled actions, termination and truncation, held rows, refused branching, the errors; the
engine's terminal transitions and SAC's target; every method trains through it."""

import json

import gymnasium
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from gymnasium import spaces

from conftest import RUN, set_args
from discodance import envs
from discodance.agents import sac
from discodance.cli import main
from discodance.core.errors import ConfigError
from discodance.core.types import TERMINAL, Batch
from discodance.envs.gym import GymSim, as_gymnasium, maker, parse_kwargs, parse_position, parse_range
from discodance.methods import METHODS


class Line(gymnasium.Env):
    """x moves by the action (in [-2, 2]); terminates once x >= 3. Observation
    {"vel": [a], "pos": [x, 0]}; ``steps`` counts every step of every instance."""

    steps = 0

    def __init__(self):
        self.observation_space = spaces.Dict({"vel": spaces.Box(-2, 2, (1,)), "pos": spaces.Box(-np.inf, np.inf, (2,))})
        self.action_space = spaces.Box(-2.0, 2.0, (1,), np.float32)
        self.x = 0.0

    def _obs(self, a=0.0):
        return {"vel": np.array([a], np.float32), "pos": np.array([self.x, 0.0], np.float32)}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = float(self.np_random.integers(0, 2)) * 0.0  # (uses the seed; always 0)
        return self._obs(), {}

    def step(self, action):
        Line.steps += 1
        a = float(np.asarray(action)[0])
        self.x += a
        return self._obs(a), self.x, self.x >= 3.0, False, {}


class TupleObs(Line):
    def __init__(self):
        super().__init__()
        self.observation_space = spaces.Tuple((spaces.Box(-1, 1, (1,)), spaces.Box(-1, 1, (1,))))


class Unbounded(Line):
    def __init__(self):
        super().__init__()
        self.action_space = spaces.Box(-np.inf, np.inf, (1,), np.float32)


for _name, _cls in (("Line", Line), ("TupleObs", TupleObs), ("Unbounded", Unbounded)):
    if f"discodance-test/{_name}-v0" not in gymnasium.registry:
        gymnasium.register(f"discodance-test/{_name}-v0", entry_point=_cls, max_episode_steps=10)
LINE = "discodance-test/Line-v0"


def line_sim(**kwargs):
    make_one, name = maker(LINE, episode_length=kwargs.pop("episode_length", None))
    return GymSim(make_one, name, **kwargs)


def test_a_dict_observation_flattens_in_key_order_and_actions_rescale_to_the_bounds():
    sim = line_sim(position=(1, 2))
    assert (sim.obs_dim, sim.action_dim, sim.episode_length) == (3, 1, 10)  # [pos x, pos y, vel]
    states = sim.reset(np.array([1, 2], np.uint32))
    np.testing.assert_array_equal(sim.observe(states), np.zeros((2, 3)))
    states = sim.step(states, np.array([[1.0], [-0.5]], np.float32), np.zeros(2, np.uint32))
    # policy 1.0 -> 2.0 (the bound), -0.5 -> -1.0; Dict keys sorted: "pos" before "vel"
    np.testing.assert_array_equal(sim.observe(states), [[2.0, 0.0, 2.0], [-1.0, 0.0, -1.0]])
    np.testing.assert_array_equal(sim.reward(states), [2.0, -1.0])
    assert not sim.flags(states).any()


def test_a_termination_is_flagged_keeps_the_final_observation_and_then_holds():
    sim = line_sim()
    states = sim.reset(np.array([0, 1], np.uint32))
    push = np.array([[1.0], [0.1]], np.float32)
    states = sim.step(states, push, np.zeros(2, np.uint32))  # x = 2, 0.2
    before = Line.steps
    states = sim.step(states, push, np.zeros(2, np.uint32))  # x = 4: terminated (not the reset's 0)
    assert Line.steps - before == 2
    np.testing.assert_allclose(sim.observe(states)[0], [4.0, 0.0, 2.0])
    np.testing.assert_array_equal(sim.flags(states), [[True, True], [False, False]])
    held = sim.step(states, push, np.zeros(2, np.uint32))
    assert Line.steps - before == 3  # only the running row was stepped
    np.testing.assert_array_equal(sim.observe(held)[0], sim.observe(states)[0])
    np.testing.assert_allclose(sim.observe(held)[1, 0], 0.6, rtol=1e-6)


def test_the_episode_length_truncates_without_terminating():
    sim = line_sim(episode_length=3)
    states = sim.reset(np.array([0], np.uint32))
    for _ in range(3):
        states = sim.step(states, np.array([[0.1]], np.float32), np.zeros(1, np.uint32))
    np.testing.assert_array_equal(sim.flags(states), [[False, True]])  # ended, bootstraps
    np.testing.assert_allclose(sim.observe(states)[0, 0], 0.6, rtol=1e-6)  # the last state, not a reset's


def test_stepping_from_a_past_state_is_refused():
    sim = line_sim()
    old = sim.reset(np.array([0], np.uint32))
    sim.step(old, np.zeros((1, 1), np.float32), np.zeros(1, np.uint32))
    with pytest.raises(RuntimeError, match="past state"):
        sim.step(old, np.zeros((1, 1), np.float32), np.zeros(1, np.uint32))


def test_the_host_env_holds_the_rows_it_is_told_to_hold_under_vmap():
    env = envs.from_gymnasium(LINE, position=(0, 1))
    states = jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(0), 3))
    before = Line.steps
    moved = jax.jit(jax.vmap(env.step))(states, jnp.ones((3, 1)), jnp.array([True, False, True]))
    assert Line.steps - before == 2
    np.testing.assert_array_equal(np.asarray(moved.obs)[:, 0], [2.0, 0.0, 2.0])
    np.testing.assert_array_equal(np.asarray(moved.t), [1, 0, 1])


def test_what_the_adapter_exposes_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env
    for sim in (line_sim(), GymSim(*maker("Pendulum-v1"))):
        check_env(as_gymnasium(sim), skip_render_check=True)


def test_coverage_ranges_stated_from_bounds_or_observed():
    assert line_sim(position=(0, 1), coverage_range=((-5, 5), (-1, 1))).extent == ((-5.0, 5.0), (-1.0, 1.0))
    assert line_sim(position=(0, 1)).range_source == "observed"  # pos is unbounded
    pendulum = GymSim(*maker("Pendulum-v1"), position=(0, 1))
    assert (pendulum.extent, pendulum.range_source) == (((-1.0, 1.0), (-1.0, 1.0)), "bounds")
    assert GymSim(*maker("Pendulum-v1")).coverage_buckets(10) is None  # the whole observation: no coverage


def test_setting_texts_parse():
    assert parse_position("0, 1") == (0, 1) and parse_position("") is None
    assert parse_range("-1,1,-2,2") == ((-1, 1), (-2, 2))
    assert parse_kwargs('{"a": 1}') == {"a": 1}
    for bad in (lambda: parse_position("x"), lambda: parse_range("1,0,0,1"), lambda: parse_kwargs("[1]"),
                lambda: parse_kwargs("{a")):
        with pytest.raises(ConfigError):
            bad()


@pytest.mark.parametrize("make, message", [
    (lambda: envs.make("gym/CartPole-v1"), "Discrete action space"),
    (lambda: envs.make("gym/Pendulm-v1"), "Did you mean Pendulum-v1"),
    (lambda: envs.make("gym/discodance-test/TupleObs-v0"), "a Box or a Dict of Boxes"),
    (lambda: envs.make("gym/discodance-test/Unbounded-v0"), "RescaleAction"),
    (lambda: envs.make("gym/CarRacing-v3"), "pip install"),  # box2d is not installed
    (lambda: envs.make("gym/Pendulum-v1", position="0,7"), "3 entries"),
    (lambda: envs.make("gym/Pendulum-v1", coverage_range="-1,1,-1,1"), "2-D position"),
    (lambda: envs.make("gym/Pendulum-v1", env_kwargs='{"no_such_argument": 1}'), "refused env_kwargs"),
    (lambda: envs.make("maze/y", position="0,1"), "position is a setting of gym/<id> environments"),
    (lambda: envs.make("gym/no_such_module:Line-v0"), "cannot import 'no_such_module'"),
])
def test_bad_environments_are_refused_with_the_way_out(make, message):
    with pytest.raises(ConfigError, match=message):
        make()


def test_a_module_named_before_the_id_is_imported_first():
    env = envs.make(f"gym/test_gym:{LINE}")
    assert (env.name, env.obs_dim) == (f"gym/test_gym:{LINE}", 3)


def test_the_documented_example_environment_is_a_valid_gymnasium_environment(monkeypatch):
    from pathlib import Path
    from gymnasium.utils.env_checker import check_env
    monkeypatch.syspath_prepend(str(Path(__file__).parents[1] / "examples" / "gymnasium"))
    env = envs.make("gym/own_env:PointWall-v0", position="0,1", coverage_range="-1,1,-1,1")
    assert (env.obs_dim, env.action_dim, env.episode_length, env.extent) == (2, 2, 50, ((-1.0, 1.0), (-1.0, 1.0)))
    check_env(gymnasium.make("PointWall-v0").unwrapped, skip_render_check=True)


def test_a_missing_gymnasium_names_the_pip_command(monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # (what an import of a missing module meets)
    with pytest.raises(ConfigError, match=r"pip install 'discodance\[gym\]'"):
        envs.make("gym/Pendulum-v1")


def test_a_terminal_state_is_not_bootstrapped():
    """With every s' terminal the critic's target is r alone: the target critic does not matter."""
    agent = sac.init_agent(jax.random.PRNGKey(0), jax.random.PRNGKey(1), 3, 1, 4, 16, 3e-4)
    batch = Batch(obs=jnp.ones((8, 3)), action=jnp.zeros((8, 1)), next_obs=jnp.ones((8, 3)),
                  skill=jnp.zeros((8,), jnp.int32), extra={TERMINAL: jnp.ones(8)})
    settings = sac.SacSettings(lr=3e-4, discount=0.99, tau=0.005, entropy_coef=0.2, action_range=1.0)
    reward = lambda policy: (jnp.ones(8), None)  # noqa: E731
    other = agent._replace(target_critic=jax.tree.map(lambda x: x + 1.0, agent.target_critic))
    critic = jax.jit(lambda a, b: sac.update(a, b, reward, jax.random.PRNGKey(2), settings)[0].critic)
    jax.tree.map(np.testing.assert_array_equal, critic(agent, batch), critic(other, batch))
    live = batch._replace(extra={TERMINAL: jnp.zeros(8)})
    moved = [critic(a, live) for a in (agent, other)]
    assert any(not np.array_equal(a, b) for a, b in zip(*map(jax.tree.leaves, moved)))


def test_training_stores_the_terminal_transition_and_nothing_after_it(tiny):
    from discodance.presets import resolve
    from discodance.training.engine import make_engine
    from discodance.training import replay as rb

    cfg = resolve(f"gym/{LINE}", "diayn", {**tiny, "seeds": 2, "skills": 4, "max_skills": 4, "seed_steps": 100,
                                           "replay_size": 500})
    env = envs.from_gymnasium(LINE)
    engine = make_engine(cfg, env)
    state = engine.warmup(engine.init(jax.random.split(jax.random.PRNGKey(0), 2), jnp.full((2,), 10_000)))
    rows = np.asarray(state.replay.data[0])[: int(state.replay.size[0])]
    obs, next_obs, terminal = rows[:, 0], rows[:, 4], rows[:, -1]  # [s(3), a(1), s'(3), z, terminal]: x at 0, 4
    assert terminal.any() and len(rows) < 100  # episodes of random pushes of up to 2 end before their 10 steps
    assert (next_obs[terminal == 1] >= 3.0).all() and (next_obs[terminal == 0] < 3.0).all()
    assert (obs < 3.0).all()  # no transition starts from a terminal state
    assert rb.row_size(3, 1, 1, (TERMINAL,)) == rows.shape[1]


def gym_run(tmp_path, method, capsys, env="gym/Pendulum-v1", extra=()):
    from test_methods import SKILLS
    run = tmp_path / "run"
    args = ["train", "--env", env, "--method", method, "--steps", "600", "--out", str(run), "--no-progress",
            *extra] + set_args({**RUN, "episode_length": 30, **SKILLS.get(method, {"skills": 4, "max_skills": 4})})
    assert main(args) == 0, capsys.readouterr().err
    return json.loads((run / "eval.json").read_text()), run


# The methods whose paths through the adapter differ (a terminating environment, growth and the
# guide search, UPSIDE's own loop, continuous skills with guidance); the others train on the
# adapter in the matrix tier (python -m pytest -m matrix), as they train on every maze there.
ADAPTER_PATHS = ("diayn", "disco-dance", "upside", "lsd-disco")


@pytest.mark.slow
@pytest.mark.parametrize("method", [m if m in ADAPTER_PATHS else pytest.param(m, marks=pytest.mark.matrix)
                                    for m in METHODS])
def test_every_method_trains_through_the_adapter(tmp_path, method, capsys):
    if method == "diayn":  # on a MuJoCo environment that terminates, the whole observation: no coverage
        summary, run = gym_run(tmp_path, method, capsys, env="gym/InvertedPendulum-v5")
        assert summary["coverage"] == [None] and summary["env_steps"][0] >= 600
        return
    summary, run = gym_run(tmp_path, method, capsys, extra=("--set", "position=0,1"))
    assert 0 < summary["coverage"][0] <= 100 and summary["coverage_range"]["source"] == "bounds"
    assert (run / "skills.png").exists() and (run / "checkpoint.npz").exists()
