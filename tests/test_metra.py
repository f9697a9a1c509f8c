"""METRA (objectives/metra.py, rewards.py), by hand: the reward, the constraint's penalty and
its clamp, the dual update's sign, the discrete skills' centring; and the constraint holding on a
trained toy run."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from discodance.core.types import Batch
from discodance.methods.metra import Settings
from discodance.objectives.metra import Metra, MetraDiscrete
from discodance.objectives.rewards import lsd_reward, metra_dual_loss, metra_penalty
from discodance.skills.skillset import init_skillset


def test_the_reward_is_the_step_of_phi_along_the_skill():
    phi_s, phi_next = jnp.array([[0.0, 0.0], [1.0, 2.0]]), jnp.array([[0.6, 0.8], [1.0, 1.0]])
    z = jnp.array([[1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(lsd_reward(phi_s, phi_next, z), [0.6, -1.0])  # 0.6 along x; -1 along y


@pytest.mark.parametrize("step, per_dimension, expected", [
    ((0.6, 0.8), False, 0.0),          # ||step||^2 = 1: on the bound
    ((0.3, 0.4), False, 1e-3),         # 0.25: 1 - 0.25 = 0.75, clamped at the slack
    ((1.2, 1.6), False, 1 - 4.0),      # 4: broken by 3
    ((1.0, 1.0), False, 1 - 2.0),      # the paper's sum: 2, broken by 1
    ((1.0, 1.0), True, 0.0),           # the release's mean over dimensions: 1, on its bound
])
def test_the_penalty_and_its_clamp(step, per_dimension, expected):
    phi_s = jnp.zeros((1, 2))
    got = metra_penalty(phi_s, jnp.array([step]), slack=1e-3, per_dimension=per_dimension)
    np.testing.assert_allclose(got, [expected], rtol=1e-6, atol=1e-7)


def test_the_dual_update_lowers_lambda_where_the_constraint_holds_and_raises_it_where_broken():
    holds, broken = jnp.array([1e-3, 1e-3]), jnp.array([-3.0, 1e-3])
    assert jax.grad(metra_dual_loss)(jnp.log(30.0), holds) > 0   # gradient descent: log lambda falls
    assert jax.grad(metra_dual_loss)(jnp.log(30.0), broken) < 0  # ... and rises
    np.testing.assert_allclose(metra_dual_loss(2.0, broken), 2.0 * (-3.0 + 1e-3) / 2)


def _batch(steps, skills):
    obs = jnp.zeros((len(steps), 2))
    return Batch(obs=obs, action=jnp.zeros((len(steps), 2)), next_obs=jnp.asarray(steps, jnp.float32),
                 skill=jnp.asarray(skills))


def test_one_update_moves_lambda_by_the_penalty_and_pays_the_updated_phi():
    """phi the identity on (x, y) (one linear layer): a step of length 3 breaks the constraint,
    so lambda rises; steps of 0.1 keep it, so lambda falls (Adam's first step: lr exactly)."""
    settings = Settings(dual_lambda=30.0)
    metra = Metra(2, 2, 8, 1e-2, lambda obs: obs, settings)
    state = metra.init(jax.random.PRNGKey(0))
    state["params"] = [{"w": jnp.eye(2), "b": jnp.zeros(2)}]
    state["opt"] = metra.opt.init(state["params"])
    skillset = init_skillset(4, 4, 5)
    for steps, sign in (([[3.0, 0.0]] * 4, 1), ([[0.1, 0.0]] * 4, -1)):
        new, reward, metrics = metra.update(state, _batch(steps, [[1.0, 0.0]] * 4), skillset, jax.random.PRNGKey(1))
        np.testing.assert_allclose(new["log_lambda"] - state["log_lambda"], sign * 1e-2, rtol=1e-3)
        phi = lambda x: x @ new["params"][0]["w"] + new["params"][0]["b"]  # noqa: E731
        np.testing.assert_allclose(reward.skill, ((phi(jnp.asarray(steps)) - phi(jnp.zeros((4, 2)))) *
                                                  jnp.array([1.0, 0.0])).sum(-1), rtol=1e-5)
        assert float(metrics["metra_lambda"]) == pytest.approx(30.0)


def test_discrete_skills_are_centred_one_hots_over_the_active_slots():
    metra = MetraDiscrete(2, 6, 8, 1e-3, lambda obs: obs, Settings())
    skillset = init_skillset(6, 4, 5)  # 4 of 6 slots active
    z = metra.skill_vector(_batch([[0.0, 0.0]], [1]), skillset)
    np.testing.assert_allclose(z, [[-1 / 3, 1.0, -1 / 3, -1 / 3, 0.0, 0.0]], rtol=1e-6)
    assert float(z.sum()) == pytest.approx(0.0, abs=1e-6)


@pytest.mark.slow
def test_the_constraint_holds_on_a_trained_toy_run(tmp_path):
    """METRA on the empty maze, trained until the constraint binds: over the replay's transitions
    mean ||phi(s') - phi(s)||^2 <= 1 + slack, and the largest steps sit at the bound (not far
    under it: the constraint is active, not slack; nor past it)."""
    from discodance.agents import networks as nets
    from discodance.cli import main
    from discodance.training.trainer import load_state, open_run
    settings = {"lr": 3e-3, "hidden_dim": 32, "batch_size": 32, "check_every": 2000, "eval_every": 8000,
                "checkpoint_every": 8000, "seed_steps": 500, "eval_episodes": 1, "replay_size": 8000}
    args = [a for k, v in settings.items() for a in ("--set", f"{k}={v}")]
    assert main(["train", "--env", "maze/empty", "--method", "metra", "--steps", "8000", "--out", str(tmp_path / "run"),
                 "--no-progress", *args]) == 0
    run = open_run(tmp_path / "run")
    state, _ = load_state(run)
    objective = jax.tree.map(lambda x: x[0], state.objective)
    rows = np.asarray(state.replay.data[0][: int(state.replay.size[0])])
    phi = lambda x: np.asarray(nets.mlp_apply(objective["params"], x))  # noqa: E731
    squared = np.square(phi(rows[:, 4:6]) - phi(rows[:, :2])).sum(-1)
    assert squared.mean() <= 1 + 1e-3
    assert 0.5 < np.percentile(squared, 99) < 1.1
    assert float(np.exp(objective["log_lambda"])) < 30.0  # lambda fell from its start: mostly held


def test_a_tasks_skill_is_regressed_on_the_steps_of_phi():
    """Downstream, a task's skill z is the least-squares fit of its reward on phi(s') - phi(s):
    the features whose linear combination METRA's reward is (training/finetune.py)."""
    metra = Metra(2, 2, 8, 1e-2, lambda obs: obs, Settings())
    state = metra.init(jax.random.PRNGKey(0))
    state["params"] = [{"w": jnp.array([[2.0, 0.0], [0.0, 1.0]]), "b": jnp.ones(2)}]
    positions = jnp.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 3.0]]])  # one trajectory of two steps
    np.testing.assert_allclose(metra.task_features(state, positions), [[[2.0, 0.0], [0.0, 3.0]]])
