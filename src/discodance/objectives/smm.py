"""SMM (Lee et al., 2019) as realised in URLB: a VAE density model and a skill predictor."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.agents.sac import adam_step
from discodance.objectives.base import Reward
from discodance.objectives.rewards import smm_reward
from discodance.skills.skillset import SkillSet


class Smm:
    """A VAE on [s, onehot(z)] whose per-sample loss stands in for -log rho(s|z), and a skill
    predictor q(z|s). r_explore = c_s (VAE loss), r_skill = c_z log n + c_zs log q(z|s) (SMM's
    Eq. 3; ``urlb_sign`` flips the last term to URLB's +cross-entropy, URLB issue #29).
    Evaluated at s, as URLB does. ``settings``: methods/smm.py's Settings."""

    discrete = True
    tracks_accuracy = True
    reference_size = 0

    def __init__(self, feature_dim, capacity, hidden, features, settings):
        self.feature_dim, self.capacity, self.hidden, self.features = feature_dim, capacity, hidden, features
        self.s = settings
        self.vae_opt, self.pred_opt = optax.adam(settings.vae_lr), optax.adam(settings.predictor_lr)

    def init(self, key) -> dict:
        k_vae, k_pred = jax.random.split(key)
        vae = nets.vae_init(k_vae, self.feature_dim + self.capacity, self.s.vae_hidden, self.s.vae_code)
        pred = nets.discriminator_init(k_pred, self.feature_dim, self.capacity, self.hidden)
        return {"vae": vae, "vae_opt": self.vae_opt.init(vae), "pred": pred, "pred_opt": self.pred_opt.init(pred)}

    def log_posterior(self, params, obs, active):
        return jax.nn.log_softmax(nets.discriminator_logits(params, self.features(obs), active))

    def update(self, state, batch, skills, key):
        s = self.s
        rows = jnp.arange(batch.skill.shape[0])
        x = jnp.concatenate([self.features(batch.obs), jax.nn.one_hot(batch.skill, self.capacity)], -1)
        (vae_loss, surprise), g_vae = jax.value_and_grad(
            lambda p: nets.vae_losses(p, x, key, s.vae_beta), has_aux=True)(state["vae"])
        vae, vae_opt = adam_step(self.vae_opt, state["vae"], g_vae, state["vae_opt"])

        def pred_loss(p):
            log_q = self.log_posterior(p, batch.obs, skills.active)[rows, batch.skill]
            return -log_q.mean(), log_q

        (p_loss, log_q), g_pred = jax.value_and_grad(pred_loss, has_aux=True)(state["pred"])
        pred, pred_opt = adam_step(self.pred_opt, state["pred"], g_pred, state["pred_opt"])
        skill, explore = smm_reward(surprise, skills.n_active, log_q, s.state_coef, s.latent_coef,
                                    s.predictor_coef, urlb_sign=s.urlb_sign)
        new = {"vae": vae, "vae_opt": vae_opt, "pred": pred, "pred_opt": pred_opt}
        return new, Reward(skill, explore), {"vae_loss": vae_loss, "disc_loss": p_loss,
                                             "disc_accuracy": jnp.exp(log_q).mean(), "state_surprise": surprise.mean()}

    def accuracy(self, state, obs, skill, skills: SkillSet):
        return jnp.exp(self.log_posterior(state["pred"], obs, skills.active)[..., skill])
