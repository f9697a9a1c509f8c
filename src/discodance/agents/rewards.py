"""The reward equations of the paper, each in one function.

* ``diayn_reward``   r_skill = log q(z|s') - log p(z)                    (Eq. 2, Algorithm 1)
* ``gaussian_kl``    KL( pi(.|s, z) || pi_guide(.|s, z*) ) in closed form (Eq. 5)
* ``guide_weight``   1(q(z) <= eps) (1 - q(z))                           (Eq. 5)
* ``guide_reward``   r_guide = -alpha * weight * KL                      (Eq. 5, Appendix A)

Why closed form for the KL: both policies are tanh-squashed diagonal Gaussians sharing the
same bijection a = r tanh(u), and KL is invariant under a shared bijection, so the KL of
the pre-tanh Gaussians *is* the KL of the action distributions, exactly and without noise.
"""

from __future__ import annotations

import jax.numpy as jnp


def diayn_reward(log_q_z, n_skills):
    """DIAYN's skill reward: log q(z|s') - log p(z) with the uniform prior p(z) = 1/n."""
    return log_q_z + jnp.log(jnp.asarray(n_skills, jnp.float32))


def gaussian_kl(mu_p, log_std_p, mu_q, log_std_q):
    """KL(N(mu_p, std_p) || N(mu_q, std_q)) of diagonal Gaussians, summed over the last axis."""
    var_ratio = jnp.exp(2.0 * (log_std_p - log_std_q))
    mean_term = jnp.square(mu_p - mu_q) * jnp.exp(-2.0 * log_std_q)
    return 0.5 * (var_ratio + mean_term - 1.0).sum(-1) + (log_std_q - log_std_p).sum(-1)


def guide_weight(accuracy, epsilon):
    """How strongly a skill is guided: 1(q <= eps) (1 - q). Converged skills (q > eps) get 0,
    and the less discriminable a skill, the more it is pulled towards the guide."""
    return jnp.where(accuracy <= epsilon, 1.0 - accuracy, 0.0)


def guide_reward(weight, kl, coef):
    """The guide reward, already scaled by the guide coefficient alpha: -alpha * weight * KL."""
    return -coef * weight * kl
