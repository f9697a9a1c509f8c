"""The baselines' reward maths against values worked by hand."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from discodance.agents import networks as nets
from discodance.objectives.rewards import (apt_entropy_reward, aps_exploit_reward, centred_one_hot, disagreement,
                                       knn_distances, least_squares_task, lsd_reward, running_moments, smm_reward)


# ---- DISDAIN: H(mean q_i) - mean H(q_i) ---------------------------------------------------
def test_disagreement_on_a_hand_built_ensemble():
    # two members, sure of different skills: mean (0.5, 0.5) has entropy log 2, each member 0
    sure = jnp.array([[[1.0, 0.0]], [[0.0, 1.0]]])
    assert float(disagreement(sure)[0]) == pytest.approx(np.log(2), abs=1e-6)
    # members that agree: no information to gain
    agree = jnp.array([[[0.3, 0.7]], [[0.3, 0.7]]])
    assert float(disagreement(agree)[0]) == pytest.approx(0.0, abs=1e-6)
    # (0.9, 0.1) and (0.5, 0.5): H(0.7, 0.3) - (H(0.9, 0.1) + log 2) / 2
    h = lambda *p: -sum(x * np.log(x) for x in p)
    mixed = jnp.array([[[0.9, 0.1, 0.0]], [[0.5, 0.5, 0.0]]])  # an inactive slot has probability 0
    assert float(disagreement(mixed)[0]) == pytest.approx(h(0.7, 0.3) - (h(0.9, 0.1) + np.log(2)) / 2, abs=1e-6)


# ---- SMM: c_s (-log rho(s|z)) + c_z log n + c_zs log q(z|s) -------------------------------
def test_smm_terms_and_signs():
    surprise, log_q = jnp.array([2.0]), jnp.log(jnp.array([0.25]))
    # SMM's Eq. 3: 0.1 * 2 + 1 * log 4 + 1 * log 0.25 = 0.2 + 0 = 0.2
    assert float(sum(smm_reward(surprise, 4, log_q, 0.1, 1.0, 1.0))[0]) == pytest.approx(0.2, abs=1e-6)
    # URLB adds the cross-entropy -log q: 0.2 + log 4 + log 4
    assert float(sum(smm_reward(surprise, 4, log_q, 0.1, 1.0, 1.0, urlb_sign=True))[0]) == \
        pytest.approx(0.2 + 2 * np.log(4), abs=1e-6)
    # a more predictable skill earns more under SMM's sign, less under URLB's
    sure = jnp.log(jnp.array([0.9]))
    assert sum(smm_reward(surprise, 4, sure, 0.1, 1, 1)) > sum(smm_reward(surprise, 4, log_q, 0.1, 1, 1))
    assert sum(smm_reward(surprise, 4, sure, 0.1, 1, 1, True)) < sum(smm_reward(surprise, 4, log_q, 0.1, 1, 1, True))


def test_vae_loss_terms():
    params = nets.vae_init(jax.random.PRNGKey(0), 3, 8, 2)
    x = jnp.array([[0.5, -1.0, 1.0]])
    loss, surprise = nets.vae_losses(params, x, jax.random.PRNGKey(1), beta=0.0)
    assert float(loss) == pytest.approx(float(surprise[0]) / 3, rel=1e-5)  # beta 0: the mean squared error


# ---- LSD: (phi(s') - phi(s))^T z with phi 1-Lipschitz -------------------------------------
def test_centred_one_hot():
    active = jnp.array([True, True, True, True, False])
    np.testing.assert_allclose(centred_one_hot(1, active), [-1 / 3, 1, -1 / 3, -1 / 3, 0], atol=1e-6)
    assert float(centred_one_hot(1, active)[:4].sum()) == pytest.approx(0.0, abs=1e-6)


def test_lsd_reward_by_hand():
    phi_s, phi_next = jnp.array([[0.0, 1.0, 2.0]]), jnp.array([[1.0, 1.0, 0.0]])
    z = jnp.array([[1.0, -0.5, -0.5]])
    # (1, 0, -2) . (1, -0.5, -0.5) = 1 + 1 = 2
    assert float(lsd_reward(phi_s, phi_next, z)[0]) == pytest.approx(2.0)


def test_spectral_normalised_phi_is_1_lipschitz():
    params = nets.spectral_init(jax.random.PRNGKey(0), [2, 64, 64, 10])
    # scale the weights up: without the normalisation the map would stretch distances
    params["layers"] = [dict(l, w=l["w"] * 7.0) for l in params["layers"]]
    # let the power iteration converge (its vectors are state, refined at every call)
    x = jax.random.normal(jax.random.PRNGKey(1), (256, 2)) * 3
    for _ in range(50):
        _, params["u"] = nets.spectral_apply(params, x)
    y = jax.random.normal(jax.random.PRNGKey(2), (256, 2)) * 3
    fx, _ = nets.spectral_apply(params, x)
    fy, _ = nets.spectral_apply(params, y)
    ratio = jnp.linalg.norm(fx - fy, axis=-1) / jnp.linalg.norm(x - y, axis=-1)
    assert float(ratio.max()) <= 1.0 + 1e-3
    # each layer's normalised weight has spectral norm 1
    for layer, u in zip(params["layers"], params["u"]):
        v = layer["w"] @ u
        sigma = float(v @ layer["w"] @ u / jnp.linalg.norm(v))
        assert sigma == pytest.approx(float(jnp.linalg.svd(layer["w"], compute_uv=False)[0]), rel=1e-3)


# ---- APS: particle entropy, successor-feature reward, least squares ---------------------
def test_knn_entropy_on_a_few_points():
    f = jnp.array([[0.0], [1.0], [3.0]])
    nearest = knn_distances(f, 2)  # the point itself, then its nearest other point
    np.testing.assert_allclose(nearest, [[0, 1], [0, 1], [0, 2]], atol=1e-6)
    # running mean 1, no clip: log(1 + mean(0, d))
    np.testing.assert_allclose(apt_entropy_reward(nearest, 1.0, 0.0), np.log(1 + np.array([0.5, 0.5, 1.0])),
                               atol=1e-6)
    # the running mean scales distances; the clip is subtracted before the floor at 0
    np.testing.assert_allclose(apt_entropy_reward(nearest, 2.0, 0.1),
                               np.log(1 + np.array([0.4 / 2, 0.4 / 2, 0.9 / 2])), atol=1e-6)


def test_running_moments_match_numpy():
    rng = np.random.default_rng(0)
    moments = (jnp.float32(0), jnp.float32(1), jnp.float32(1e-4))
    seen = []
    for _ in range(5):
        x = rng.normal(3.0, 2.0, size=(16, 4)).astype(np.float32)
        seen.append(x)
        moments = running_moments(moments, jnp.asarray(x))
    allx = np.concatenate(seen).ravel()
    assert float(moments[0]) == pytest.approx(allx.mean(), rel=1e-4)
    assert float(moments[1]) == pytest.approx(allx.var(), rel=1e-3)


def test_aps_exploit_reward():
    w = jnp.array([[0.6, 0.8]])
    assert float(aps_exploit_reward(jnp.array([[3.0, 4.0]]), w)[0]) == pytest.approx(1.0)  # aligned
    assert float(aps_exploit_reward(jnp.array([[-8.0, 6.0]]), w)[0]) == pytest.approx(0.0, abs=1e-6)


def test_least_squares_task_solves_the_intended_problem():
    """rewards = features w*: the intended min ||features w - rewards|| recovers w*/|w*|;
    URLB's swapped call lstsq(rewards, features) does not (URLB issue #30)."""
    # correlated features: with isotropic ones the swapped call happens to point the same way
    mixing = jnp.array([[1.0, 0.9, 0, 0, 0], [0, 1, 0.5, 0, 0], [0, 0, 1, 0, 0], [0, 0, 0.8, 1, 0], [0, 0, 0, 0, 3]])
    features = jax.random.normal(jax.random.PRNGKey(0), (4096, 5)) @ mixing
    w_true = jnp.array([0.5, -1.0, 2.0, 0.0, 1.0])
    rewards = features @ w_true
    np.testing.assert_allclose(least_squares_task(features, rewards), w_true / jnp.linalg.norm(w_true), atol=1e-4)
    swapped = jnp.linalg.lstsq(rewards[:, None], features)[0][0]
    swapped = swapped / jnp.linalg.norm(swapped)
    assert float(jnp.abs(swapped - w_true / jnp.linalg.norm(w_true)).max()) > 0.05
