"""Every paper equation against values worked by hand."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from discodance.agents.sac import sample_action
from discodance.objectives.rewards import diayn_reward, gaussian_kl, guide_reward, guide_weight, release_kl_clamp


# ---- Eq. 2: the DIAYN skill reward -------------------------------------------------------
def test_diayn_reward():
    # q(z|s') = 0.5 with 4 skills: log 0.5 - log(1/4) = log 2
    assert float(diayn_reward(jnp.log(0.5), 4)) == pytest.approx(np.log(2), abs=1e-6)
    # a discriminator at chance level earns nothing
    assert float(diayn_reward(jnp.log(1 / 30), 30)) == pytest.approx(0.0, abs=1e-6)
    # certainty earns log n
    assert float(diayn_reward(jnp.log(1.0), 30)) == pytest.approx(np.log(30), abs=1e-6)


# ---- Eq. 5: KL between the apprentice's and the guide's policy --------------------------
@pytest.mark.parametrize("mu_p,std_p,mu_q,std_q,expected", [
    (0.0, 1.0, 0.0, 1.0, 0.0),
    (1.0, 1.0, 0.0, 1.0, 0.5),                            # (mu difference)^2 / 2
    (0.0, 2.0, 0.0, 1.0, 0.5 * (4 - 1) - np.log(2)),      # 0.8069
    (0.0, 1.0, 0.0, 2.0, 0.5 * (0.25 - 1) + np.log(2)),   # 0.3181: KL is not symmetric
    (1.0, 0.5, -1.0, 2.0, np.log(4) + (0.25 + 4) / 8 - 0.5),
])
def test_gaussian_kl_by_hand(mu_p, std_p, mu_q, std_q, expected):
    kl = gaussian_kl(jnp.array([mu_p]), jnp.log(jnp.array([std_p])), jnp.array([mu_q]), jnp.log(jnp.array([std_q])))
    assert float(kl) == pytest.approx(expected, abs=1e-5)


def test_gaussian_kl_sums_over_action_dimensions():
    kl = gaussian_kl(jnp.array([1.0, 0.0]), jnp.zeros(2), jnp.zeros(2), jnp.array([0.0, np.log(2)]))
    assert float(kl) == pytest.approx(0.5 + 0.5 * (0.25 - 1) + np.log(2), abs=1e-5)


def test_kl_of_squashed_policies_equals_the_gaussian_kl():
    """KL is invariant under the shared bijection a = r tanh(u): a Monte Carlo estimate of
    E_p[log p(a) - log q(a)] over squashed samples matches the closed form."""
    mu_p, ls_p = jnp.array([0.3, -0.5]), jnp.log(jnp.array([0.4, 0.7]))
    mu_q, ls_q = jnp.array([-0.2, 0.1]), jnp.log(jnp.array([0.5, 0.9]))
    n = 200_000
    eps = jax.random.normal(jax.random.PRNGKey(0), (n, 2))
    u = mu_p + jnp.exp(ls_p) * eps
    a = jnp.tanh(u)

    def log_prob(mu, ls):  # density of a = tanh(u), u ~ N(mu, std)
        un = jnp.arctanh(jnp.clip(a, -1 + 1e-7, 1 - 1e-7))
        return (-0.5 * ((un - mu) / jnp.exp(ls)) ** 2 - ls - 0.5 * jnp.log(2 * jnp.pi)
                - jnp.log(1 - a**2 + 1e-12)).sum(-1)

    mc = float((log_prob(mu_p, ls_p) - log_prob(mu_q, ls_q)).mean())
    assert mc == pytest.approx(float(gaussian_kl(mu_p, ls_p, mu_q, ls_q)), rel=0.02)


# ---- Eq. 5: the apprentice weight and the guide reward -----------------------------------
@pytest.mark.parametrize("accuracy,weight", [(0.2, 0.8), (0.0, 1.0), (0.5, 0.5), (0.51, 0.0), (0.9, 0.0)])
def test_guide_weight(accuracy, weight):
    assert float(guide_weight(jnp.float32(accuracy), 0.5)) == pytest.approx(weight)


def test_guide_reward():
    # alpha = 1e-4, weight 0.8, KL 10: -8e-4
    assert float(guide_reward(0.8, 10.0, 1e-4)) == pytest.approx(-8e-4)
    assert float(guide_reward(0.0, 1e6, 1e-4)) == 0.0


def test_release_kl_clamp():
    np.testing.assert_allclose(release_kl_clamp(jnp.array([0.01, 5.0, 10.0, 37.0, 500.0])), [1, 1, 1, 37, 100])


# ---- SAC's squashed Gaussian ---------------------------------------------------------------
@pytest.mark.parametrize("action_range", [1.0, 0.95])
def test_squashed_log_prob_is_a_density(action_range):
    """exp(log pi(a)) integrates to 1 over [-r, r] (one action dimension, by quadrature)."""
    mu, log_std = jnp.array([0.4]), jnp.log(jnp.array([0.8]))
    # the change-of-variables density at a = r tanh(mu + std eps) on a fine grid of eps
    eps = jnp.linspace(-8, 8, 20001)[:, None]
    u = mu + jnp.exp(log_std) * eps
    a = action_range * jnp.tanh(u)
    log_gauss = (-0.5 * eps**2 - log_std - 0.5 * jnp.log(2 * jnp.pi)).sum(-1)
    log_det = (2 * (jnp.log(2.0) - u - jax.nn.softplus(-2 * u)) + jnp.log(action_range)).sum(-1)
    density = jnp.exp(log_gauss - log_det)
    integral = jnp.trapezoid(density, a[:, 0])
    assert float(integral) == pytest.approx(1.0, abs=1e-3)
    # and sample_action uses exactly that formula
    a_s, logp = sample_action(mu, log_std, jax.random.PRNGKey(0), action_range)
    u_s = jnp.arctanh(a_s / action_range)
    expected = (-0.5 * ((u_s - mu) / jnp.exp(log_std)) ** 2 - log_std - 0.5 * jnp.log(2 * jnp.pi)).sum() \
        - (jnp.log(action_range) + jnp.log(1 - jnp.tanh(u_s) ** 2)).sum()
    assert float(logp) == pytest.approx(float(expected), abs=1e-3)
    assert float(jnp.abs(a_s).max()) <= action_range


def test_temperature_loss_by_hand():
    """-log beta (log pi + H*): with log pi = (-3, -5) and H* = -4, the mean of log pi + H* is
    -8, so the loss at log beta = log 0.5 is 8 log 0.5 and its gradient in log beta is 8
    (= H(pi) - H* = 4 - (-4)): the entropy is above the target, so beta falls."""
    from discodance.agents.sac import temperature_loss
    log_pi = jnp.array([-3.0, -5.0])
    loss, grad = jax.value_and_grad(temperature_loss)(jnp.log(0.5), log_pi, -4.0)
    assert np.isclose(loss, 8 * np.log(0.5))
    assert np.isclose(grad, 8.0)
    assert jax.grad(temperature_loss)(0.0, jnp.array([5.0, 5.0]), -4.0) < 0  # entropy -5 < target: beta rises


def test_tuned_temperature_follows_the_policy_entropy():
    """One update with the temperature tuned: beta moves by Adam's first step (lr, against the
    sign of H(pi) - H*); with it fixed, the agent carries no temperature and beta stays."""
    from discodance.agents import sac
    from discodance.core.types import Batch
    k = jax.random.split(jax.random.PRNGKey(0), 4)
    batch = Batch(obs=jax.random.normal(k[0], (16, 3)), action=jnp.zeros((16, 2)),
                  next_obs=jax.random.normal(k[1], (16, 3)), skill=jnp.zeros((16,), jnp.int32), extra={})
    reward_fn = lambda policy: (jnp.zeros(16), None)  # noqa: E731
    update = jax.jit(sac.update, static_argnames=("reward_fn", "settings"))
    for target, sign in ((-10.0, -1), (10.0, 1)):  # entropy above the target: beta falls; below: it rises
        agent = sac.init_agent(k[2], k[3], 3, 2, 4, 8, 1e-2, tuned_entropy_coef=0.5)
        settings = sac.SacSettings(lr=1e-2, discount=0.99, tau=0.005, entropy_coef=0.5, action_range=1.0,
                                   target_entropy=target)
        new, _, metrics = update(agent, batch, reward_fn, k[0], settings)
        assert np.isclose(metrics["entropy_coef"], 0.5)
        assert np.isclose(new.temperature["log_beta"] - np.log(0.5), sign * 1e-2, rtol=1e-3)
    fixed = sac.init_agent(k[2], k[3], 3, 2, 4, 8, 1e-2)
    assert fixed.temperature is None
    settings = sac.SacSettings(lr=1e-2, discount=0.99, tau=0.005, entropy_coef=0.5, action_range=1.0)
    new, _, metrics = update(fixed, batch, reward_fn, k[0], settings)
    assert new.temperature is None and "entropy_coef" not in metrics
