"""UPSIDE's discriminator (Kamienny et al., 2022), on the diffusing part of each node."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from discodance.agents import networks as nets
from discodance.agents.sac import adam_step
from discodance.core.types import Batch
from discodance.objectives.base import Reward
from discodance.objectives.diayn import Diayn
from discodance.objectives.rewards import diayn_reward
from discodance.skills.skillset import SkillSet

DIFFUSING = "diffusing"  # the replay column that marks a transition of a node's diffusing part


class Upside(Diayn):
    """q(z|s) among the nodes being trained (the children of one parent: ``skills.active`` is
    that group, as the tree hands it over), trained on the states of the diffusing part only.
    The policy is rewarded there: r_skill = diffusing (log q(z|s') - log(1 / n_siblings)); the
    directed part earns its return through the critic."""

    def update(self, state: dict, batch: Batch, skills: SkillSet, key):
        rows = jnp.arange(batch.skill.shape[0])
        # transitions of the diffusing part, of nodes still in the group (not removed ones)
        diffusing = jnp.asarray(batch.extra[DIFFUSING], jnp.float32) * skills.active[batch.skill]

        def loss(params):
            logits = nets.discriminator_logits(params, self.features(batch.next_obs), skills.active)
            log_q = jax.nn.log_softmax(logits)[rows, batch.skill]
            return -jnp.where(diffusing > 0, log_q, 0.0).sum() / jnp.maximum(diffusing.sum(), 1.0), log_q

        (d_loss, log_q), grads = jax.value_and_grad(loss, has_aux=True)(state["params"])
        params, opt_state = adam_step(self.opt, state["params"], grads, state["opt"])
        reward = jnp.where(diffusing > 0, diayn_reward(log_q, skills.n_active), 0.0)
        accuracy = jnp.where(diffusing > 0, jnp.exp(log_q), 0.0).sum() / jnp.maximum(diffusing.sum(), 1.0)
        return {"params": params, "opt": opt_state}, Reward(skill=reward), {"disc_loss": d_loss,
                                                                            "disc_accuracy": accuracy}
