"""LSD (Park et al., 2022) with discrete skills."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.agents.sac import adam_step
from discodance.objectives.base import Reward
from discodance.objectives.rewards import centred_one_hot, lsd_reward


class Lsd:
    """A 1-Lipschitz phi (spectral normalisation on every layer) of the skill features;
    r_skill = (phi(s') - phi(s))^T z~ with z~ the centred one-hot over the active skills; phi
    ascends the same objective. No accuracy: with guidance, use ``diayn.WithDiscriminator``."""

    discrete = True
    tracks_accuracy = False
    reference_size = 0

    def __init__(self, feature_dim, capacity, hidden, lr, features):
        self.feature_dim, self.capacity, self.hidden, self.features = feature_dim, capacity, hidden, features
        self.opt = optax.adam(lr)

    def init(self, key) -> dict:
        params = nets.spectral_init(key, [self.feature_dim, self.hidden, self.hidden, self.capacity])
        return {"params": params, "opt": self.opt.init(params["layers"])}

    def update(self, state, batch, skills, key):
        z = centred_one_hot(batch.skill, skills.active)
        pair = jnp.concatenate([self.features(batch.obs), self.features(batch.next_obs)], 0)

        def loss(layers):
            phi, u = nets.spectral_apply({"layers": layers, "u": state["params"]["u"]}, pair)
            phi_s, phi_next = jnp.split(phi, 2)
            reward = lsd_reward(phi_s, phi_next, z)
            return -reward.mean(), (reward, u)

        (loss_value, (reward, u)), grads = jax.value_and_grad(loss, has_aux=True)(state["params"]["layers"])
        layers, opt_state = adam_step(self.opt, state["params"]["layers"], grads, state["opt"])
        return {"params": {"layers": layers, "u": u}, "opt": opt_state}, Reward(skill=reward), {"lsd_loss": loss_value}
