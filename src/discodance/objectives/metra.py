"""METRA (Park, Rybkin & Levine, ICLR 2024): phi held to a temporal distance, skills along it.

phi(s) in R^d maximises E[(phi(s') - phi(s))^T z] subject to ||phi(s) - phi(s')||^2 <= 1 for
every adjacent pair, by dual gradient descent: phi ascends r + lambda min(eps, 1 - ||phi(s) -
phi(s')||^2) with lambda held, and log lambda descends log lambda * mean(penalty)
(``rewards.metra_penalty``, ``rewards.metra_dual_loss``). r_skill = (phi(s') - phi(s))^T z, read
off phi after its step (the release's order). Skills: unit vectors in R^d (``Metra``), or the
centred one-hot of a skill slot (``MetraDiscrete``, the release's discrete skills; the one
guidance can use, methods/metra_disco.py). docs/algorithms/metra.md.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.agents.sac import adam_step
from discodance.objectives.base import Reward
from discodance.objectives.rewards import centred_one_hot, lsd_reward, metra_dual_loss, metra_penalty


class Metra:
    """Continuous skills z uniform on the unit sphere of R^d."""

    discrete = False
    tracks_accuracy = False
    reference_size = 0
    successor_features = False  # the critic takes z as an input (not APS's Q = psi^T w)

    def __init__(self, feature_dim, skill_dim, hidden, lr, features, settings):
        self.feature_dim, self.skill_dim, self.hidden, self.features = feature_dim, skill_dim, hidden, features
        self.settings = settings
        self.opt = optax.adam(lr)

    def init(self, key) -> dict:
        params = nets.mlp_init(key, [self.feature_dim, self.hidden, self.hidden, self.skill_dim])
        log_lambda = jnp.log(jnp.asarray(self.settings.dual_lambda, jnp.float32))
        return {"params": params, "opt": self.opt.init(params), "log_lambda": log_lambda,
                "lambda_opt": self.opt.init(log_lambda)}

    def sample_skill(self, key):
        z = jax.random.normal(key, (self.skill_dim,))
        return z / jnp.linalg.norm(z)

    def skill_vector(self, batch, skills):
        return batch.skill

    def phi(self, state, x):
        """phi of ``x``, already the objective's input (``features(obs)``)."""
        return nets.mlp_apply(state["params"], x)

    def update(self, state, batch, skills, key):
        z = self.skill_vector(batch, skills)
        pair = jnp.concatenate([self.features(batch.obs), self.features(batch.next_obs)], 0)
        slack, per_dim = self.settings.dual_slack, self.settings.per_dimension_constraint
        lam = jnp.exp(state["log_lambda"])

        def loss(params):
            phi_s, phi_next = jnp.split(nets.mlp_apply(params, pair), 2)
            penalty = metra_penalty(phi_s, phi_next, slack, per_dim)
            return -(lsd_reward(phi_s, phi_next, z) + lam * penalty).mean(), penalty

        (phi_loss, penalty), grads = jax.value_and_grad(loss, has_aux=True)(state["params"])
        params, opt_state = adam_step(self.opt, state["params"], grads, state["opt"])
        lambda_grad = jax.grad(metra_dual_loss)(state["log_lambda"], penalty)
        log_lambda, lambda_opt = adam_step(self.opt, state["log_lambda"], lambda_grad, state["lambda_opt"])
        phi_s, phi_next = jnp.split(nets.mlp_apply(params, pair), 2)  # the reward of the updated phi
        reward = lsd_reward(phi_s, phi_next, z)
        new = {"params": params, "opt": opt_state, "log_lambda": log_lambda, "lambda_opt": lambda_opt}
        distance = jnp.square(phi_next - phi_s).sum(-1)
        return new, Reward(skill=reward), {"metra_loss": phi_loss, "metra_lambda": lam,
                                           "metra_penalty": penalty.mean(), "phi_step_sq": distance.mean()}

    def task_features(self, state, positions):
        """The features whose linear combination is this skill reward along trajectories (N, T+1, d):
        phi(s') - phi(s) (N, T, d), the regressors of a task's skill downstream (r ~ z^T (phi(s') - phi(s)))."""
        phi = self.phi(state, positions)
        return phi[:, 1:] - phi[:, :-1]


class MetraDiscrete(Metra):
    """Discrete skills: a skill slot's centred one-hot over the active slots (the release's
    discrete METRA, as LSD's), phi in R^capacity."""

    discrete = True

    def __init__(self, feature_dim, capacity, hidden, lr, features, settings):
        super().__init__(feature_dim, capacity, hidden, lr, features, settings)

    def skill_vector(self, batch, skills):
        return centred_one_hot(batch.skill, skills.active)
