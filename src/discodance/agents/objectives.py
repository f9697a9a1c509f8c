"""Skill objectives: the learned modules that turn a replay batch into r_skill.

Every method is, in the paper's framing (Eq. 4, Section 6), r = r_skill + r_explore on one
SAC core. An objective owns its networks and optimiser state, takes one gradient step on
the batch, and returns the per-sample skill reward:

    state, reward, metrics = objective.update(state, batch, skills, key)

Discrete-skill objectives also answer ``accuracy(state, obs, skill, active)``, the q(z|s)
that the skill set uses for apprentices, growth and prioritised sampling.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.agents.rewards import diayn_reward
from discodance.skills.skillset import SkillSet
from discodance.train.replay import Batch


def adam_step(opt, params, grads, opt_state):
    updates, opt_state = opt.update(grads, opt_state, params)
    return optax.apply_updates(params, updates), opt_state


class Diayn:
    """DIAYN (Eysenbach et al., 2019): a discriminator q(z|s) on the skill features of s'
    (x, y in the mazes), trained by cross-entropy; r_skill = log q(z|s') - log p(z).

    The reward is read off the discriminator *before* its step on the batch, in the order
    of the paper's Algorithm 1.
    """

    discrete = True

    def __init__(self, feature_dim: int, capacity: int, hidden: int, lr: float, features):
        self.feature_dim, self.capacity, self.hidden = feature_dim, capacity, hidden
        self.opt = optax.adam(lr)
        self.features = features

    def init(self, key) -> dict:
        params = nets.discriminator_init(key, self.feature_dim, self.capacity, self.hidden)
        return {"params": params, "opt": self.opt.init(params)}

    def log_posterior(self, params, obs, active):
        """log q(.|s) over the skill slots, (..., capacity)."""
        return jax.nn.log_softmax(nets.discriminator_logits(params, self.features(obs), active))

    def update(self, state: dict, batch: Batch, skills: SkillSet, key):
        rows = jnp.arange(batch.skill.shape[0])

        def loss(params):
            log_q = self.log_posterior(params, batch.next_obs, skills.active)[rows, batch.skill]
            return -log_q.mean(), log_q

        (d_loss, log_q), grads = jax.value_and_grad(loss, has_aux=True)(state["params"])
        params, opt_state = adam_step(self.opt, state["params"], grads, state["opt"])
        reward = diayn_reward(log_q, skills.n_active)
        return {"params": params, "opt": opt_state}, reward, {"disc_loss": d_loss,
                                                              "disc_accuracy": jnp.exp(log_q).mean()}

    def accuracy(self, state: dict, obs, skill, active):
        return jnp.exp(self.log_posterior(state["params"], obs, active)[..., skill])
