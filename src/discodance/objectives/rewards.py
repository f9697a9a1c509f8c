"""The reward equations, each in one function.

DISCO-DANCE (the paper):

* ``diayn_reward``   r_skill = log q(z|s') - log p(z)                    (Eq. 2, Algorithm 1)
* ``gaussian_kl``    KL( pi(.|s, z) || pi_guide(.|s, z*) ) in closed form (Eq. 5)
* ``guide_weight``   1(q(z) <= eps) (1 - q(z))      (Eq. 5; skills/skillset.py, the skill set's rule)
* ``guide_reward``   r_guide = -alpha * weight * KL                      (Eq. 5, Appendix A)

The baselines (paper Section 2.2 and 4.1; docs/algorithms/):

* ``disagreement``        DISDAIN's ensemble information gain
* ``smm_reward``          SMM's state-marginal-matching reward
* ``lsd_reward``          LSD's and METRA's (phi(s') - phi(s))^T z, with ``centred_one_hot`` skills
* ``metra_penalty``       METRA's constraint 1 - ||phi(s) - phi(s')||^2, clamped at the slack
* ``metra_dual_loss``     METRA's loss of the Lagrange multiplier, log lambda * mean penalty
* ``apt_entropy_reward``  APS's particle entropy; ``aps_exploit_reward``; ``least_squares_task``

Why closed form for the KL: both policies are tanh-squashed diagonal Gaussians sharing the
same bijection a = r tanh(u), and KL is invariant under a shared bijection, so the KL of
the pre-tanh Gaussians *is* the KL of the action distributions, exactly and without noise.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from discodance.skills.skillset import guide_weight  # noqa: F401  (Eq. 5's weight, listed above)


def diayn_reward(log_q_z, n_skills):
    """DIAYN's skill reward: log q(z|s') - log p(z) with the uniform prior p(z) = 1/n."""
    return log_q_z + jnp.log(jnp.asarray(n_skills, jnp.float32))


def gaussian_kl(mu_p, log_std_p, mu_q, log_std_q):
    """KL(N(mu_p, std_p) || N(mu_q, std_q)) of diagonal Gaussians, summed over the last axis."""
    var_ratio = jnp.exp(2.0 * (log_std_p - log_std_q))
    mean_term = jnp.square(mu_p - mu_q) * jnp.exp(-2.0 * log_std_q)
    return 0.5 * (var_ratio + mean_term - 1.0).sum(-1) + (log_std_q - log_std_p).sum(-1)


def guide_reward(weight, kl, coef):
    """The guide reward, already scaled by the guide coefficient alpha: -alpha * weight * KL."""
    return -coef * weight * kl


def release_kl_clamp(kl):
    """The release's KL shaping: clamp to [1, 100], then every value up to 10 becomes 1."""
    kl = jnp.clip(kl, 1.0, 100.0)
    return jnp.where(kl <= 10.0, 1.0, kl)


def disagreement(probs):
    """DISDAIN's bonus: H(mean_i q_i(.|s)) - mean_i H(q_i(.|s)) for ensemble posteriors
    ``probs`` (N, ..., K). The information the ensemble would gain from seeing z; >= 0."""
    def entropy(p):
        return -jnp.where(p > 0, p * jnp.log(jnp.where(p > 0, p, 1.0)), 0.0).sum(-1)

    return entropy(probs.mean(0)) - entropy(probs).mean(0)


def smm_reward(state_surprise, n_skills, log_q_z, state_coef, latent_coef, predictor_coef, urlb_sign=False):
    """SMM's reward (Lee et al., 2019, Eq. 3) with the uniform target p*(s) dropped, as the two
    terms of paper Eq. 4, (r_skill, r_explore):

        r_explore = c_s (-log rho(s|z))          r_skill = c_z (-log p(z)) + c_zs log q(z|s)

    ``state_surprise`` is the VAE's per-sample loss, standing in for -log rho(s|z); -log p(z)
    = log n. URLB adds the predictor's cross-entropy instead, i.e. -log q(z|s) (URLB issue
    #29): ``urlb_sign=True`` reproduces that.
    """
    predictor = -log_q_z if urlb_sign else log_q_z
    skill = latent_coef * jnp.log(jnp.asarray(n_skills, jnp.float32)) + predictor_coef * predictor
    return skill, state_coef * state_surprise


def lsd_reward(phi_s, phi_next, skill_vector):
    """LSD's reward (Park et al., 2022): (phi(s') - phi(s))^T z, with phi 1-Lipschitz; METRA's
    too (Park et al., 2024), its phi held to a temporal distance instead (``metra_penalty``)."""
    return ((phi_next - phi_s) * skill_vector).sum(-1)


def metra_penalty(phi_s, phi_next, slack: float, per_dimension: bool = False):
    """METRA's constraint ||phi(s) - phi(s')||^2 <= 1 for adjacent states as a penalty,
    min(slack, 1 - ||phi(s) - phi(s')||^2): negative where the constraint is broken, and at most
    ``slack`` where it holds, so that phi gains nothing by shrinking past it. ``per_dimension``:
    the squared distance averaged over phi's dimensions, as the release computes it (a bound of d
    on the sum)."""
    squared = jnp.square(phi_next - phi_s)
    distance = squared.mean(-1) if per_dimension else squared.sum(-1)
    return jnp.minimum(slack, 1.0 - distance)


def metra_dual_loss(log_lambda, penalty):
    """The Lagrange multiplier's loss, log lambda * mean(penalty) (the penalty held fixed): its
    gradient descent lowers lambda while the constraint holds (penalty > 0) and raises it while
    the constraint is broken."""
    return log_lambda * jax.lax.stop_gradient(penalty).mean()


def centred_one_hot(skill, active):
    """LSD's discrete skill vector: (e_z - mean over active slots) * n / (n - 1), 0 off the
    active slots; unit-free: its entry at z is 1 and the others -1/(n - 1)."""
    n = active.sum()
    one_hot = jax.nn.one_hot(skill, active.shape[0])
    return jnp.where(active, (one_hot - 1.0 / n) * n / (n - 1), 0.0)


def knn_distances(features, k: int, among=None):
    """Distances of each row of ``features`` (B, d) to its k nearest rows of ``among`` (N, d;
    default ``features``, which ``among`` should begin with), itself included (distance 0), as
    URLB's particle entropy counts them: (B, k), ascending."""
    among = features if among is None else among
    d = jnp.sqrt(jnp.maximum(jnp.square(features[:, None, :] - among[None, :, :]).sum(-1), 0.0))
    return -jax.lax.top_k(-d, k)[0]


def apt_entropy_reward(nearest, running_mean, clip: float = 1e-4):
    """APS / APT's particle entropy reward within the batch (Liu & Abbeel, 2021; URLB's PBE):

        r_i = log(1 + mean_{j in kNN(i)} max(||f_i - f_j|| / running mean - clip, 0))

    ``nearest`` are the (B, k) distances of ``knn_distances``.
    """
    scaled = jnp.maximum(nearest / jnp.maximum(running_mean, 1e-8) - clip, 0.0)
    return jnp.log(1.0 + scaled.mean(-1))


def running_moments(moments, x):
    """Update (mean, var, count) with the samples ``x`` (Chan et al.'s parallel formula, as
    URLB's RMS); returns the new moments."""
    mean, var, count = moments
    n = x.size
    delta = x.mean() - mean
    total = count + n
    new_mean = mean + delta * n / total
    new_var = (var * count + x.var() * n + jnp.square(delta) * count * n / total) / total
    return new_mean, new_var, total


def aps_exploit_reward(features, task):
    """APS's successor-feature reward w^T phi(s') / ||phi(s')||."""
    return (features / jnp.linalg.norm(features, axis=-1, keepdims=True) * task).sum(-1)


def least_squares_task(features, rewards):
    """APS's skill for a task: w = argmin ||features w - rewards||, normalised to unit length.

    (URLB calls lstsq(rewards, features), solving the swapped problem: URLB issue #30.)
    """
    w = jnp.linalg.lstsq(features, rewards)[0]
    return w / jnp.linalg.norm(w)
