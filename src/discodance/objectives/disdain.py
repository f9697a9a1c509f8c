"""DISDAIN (Strouse et al., 2022): DIAYN with an ensemble, and its disagreement as r_explore."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from discodance.agents import networks as nets
from discodance.agents.sac import adam_step
from discodance.objectives.base import Reward
from discodance.objectives.diayn import Diayn
from discodance.objectives.rewards import diayn_reward, disagreement
from discodance.skills.skillset import SkillSet


class Disdain:
    """An ensemble of N discriminators: r_skill is DIAYN's reward from the ensemble-mean
    posterior, r_explore lambda times the ensemble's disagreement H(mean_i q_i) - mean_i H(q_i)
    (paper Section 2.2). Members are independent MLPs trained on the same batches, diverse
    through their random initialisation."""

    discrete = True
    tracks_accuracy = True
    reference_size = 0

    def __init__(self, feature_dim, capacity, hidden, lr, features, members: int, coef: float):
        self.single = Diayn(feature_dim, capacity, hidden, lr, features)
        self.members, self.coef = members, coef

    def init(self, key) -> dict:
        params = jax.vmap(lambda k: nets.discriminator_init(k, self.single.feature_dim, self.single.capacity,
                                                            self.single.hidden))(jax.random.split(key, self.members))
        return {"params": params, "opt": self.single.opt.init(params)}

    def posteriors(self, params, obs, active):
        """q_i(.|s) of every member, (N, ..., capacity)."""
        return jax.vmap(lambda p: jnp.exp(self.single.log_posterior(p, obs, active)))(params)

    def update(self, state, batch, skills, key):
        rows = jnp.arange(batch.skill.shape[0])

        def loss(params):
            log_q = jax.vmap(lambda p: self.single.log_posterior(p, batch.next_obs, skills.active))(params)
            return -log_q[:, rows, batch.skill].mean(-1).sum(), jnp.exp(log_q)

        (d_loss, probs), grads = jax.value_and_grad(loss, has_aux=True)(state["params"])
        params, opt_state = adam_step(self.single.opt, state["params"], grads, state["opt"])
        q_mean = probs.mean(0)[rows, batch.skill]
        bonus = disagreement(probs)
        reward = Reward(skill=diayn_reward(jnp.log(q_mean), skills.n_active), explore=self.coef * bonus)
        return {"params": params, "opt": opt_state}, reward, {
            "disc_loss": d_loss / self.members, "disc_accuracy": q_mean.mean(), "disagreement": bonus.mean()}

    def accuracy(self, state, obs, skill, skills: SkillSet):
        return self.posteriors(state["params"], obs, skills.active).mean(0)[..., skill]
