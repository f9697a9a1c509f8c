"""DIAYN (Eysenbach et al., 2019): the skill objective of DIAYN and DISCO-DANCE."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.agents.sac import adam_step
from discodance.core.types import Batch
from discodance.objectives.base import Reward
from discodance.objectives.rewards import diayn_reward
from discodance.skills.skillset import SkillSet


class Diayn:
    """A discriminator q(z|s) on the skill features of s' (x, y in the mazes), trained by
    cross-entropy; r_skill = log q(z|s') - log p(z), no r_explore.

    The reward is read off the discriminator *before* its step on the batch, in the order
    of the paper's Algorithm 1.
    """

    discrete = True
    tracks_accuracy = True
    reference_size = 0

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
        reward = Reward(skill=diayn_reward(log_q, skills.n_active))
        return {"params": params, "opt": opt_state}, reward, {"disc_loss": d_loss,
                                                              "disc_accuracy": jnp.exp(log_q).mean()}

    def accuracy(self, state: dict, obs, skill, skills: SkillSet):
        return jnp.exp(self.log_posterior(state["params"], obs, skills.active)[..., skill])


class WithDiscriminator:
    """An objective plus a DIAYN discriminator trained beside it, only to tell the skill set
    each skill's accuracy q(z|s): LSD with DISCO-DANCE's guidance (paper Table 3). Its
    reward stays the inner objective's."""

    discrete = True
    tracks_accuracy = True
    reference_size = 0

    def __init__(self, inner, discriminator: Diayn):
        self.inner, self.discriminator = inner, discriminator

    def init(self, key) -> dict:
        k_inner, k_disc = jax.random.split(key)
        return {"inner": self.inner.init(k_inner), "disc": self.discriminator.init(k_disc)}

    def update(self, state, batch, skills, key):
        inner, reward, metrics = self.inner.update(state["inner"], batch, skills, key)
        disc, _, disc_metrics = self.discriminator.update(state["disc"], batch, skills, key)
        return {"inner": inner, "disc": disc}, reward, {**metrics, **disc_metrics}

    def accuracy(self, state, obs, skill, skills: SkillSet):
        return self.discriminator.accuracy(state["disc"], obs, skill, skills)
