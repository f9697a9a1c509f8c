"""Skill objectives: the learned modules that turn a replay batch into r_skill.

Every method is, in the paper's framing (Eq. 4, Section 6), r = r_skill + r_explore on one
SAC core. An objective owns its networks and optimiser state, takes one gradient step on
the batch, and returns the per-sample skill reward:

    state, reward, metrics = objective.update(state, batch, skills, key)

Discrete-skill objectives also answer ``accuracy(state, obs, skill, skills)``, the q(z|s)
that the skill set uses for apprentices, growth and prioritised sampling.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.agents.rewards import (apt_entropy_reward, aps_exploit_reward, centred_one_hot, diayn_reward,
                                       disagreement, knn_distances, lsd_reward, running_moments, smm_reward)
from discodance.skills.skillset import SkillSet, siblings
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

    def accuracy(self, state: dict, obs, skill, skills: SkillSet):
        return jnp.exp(self.log_posterior(state["params"], obs, skills.active)[..., skill])


class Disdain:
    """DISDAIN (Strouse et al., 2022): an ensemble of N discriminators; r_skill is DIAYN's
    reward from the ensemble-mean posterior plus lambda times the ensemble's disagreement,
    H(mean_i q_i) - mean_i H(q_i) (paper Section 2.2). Members are independent MLPs trained
    on the same batches, diverse through their random initialisation."""

    discrete = True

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
        reward = diayn_reward(jnp.log(q_mean), skills.n_active) + self.coef * bonus
        return {"params": params, "opt": opt_state}, reward, {
            "disc_loss": d_loss / self.members, "disc_accuracy": q_mean.mean(), "disagreement": bonus.mean()}

    def accuracy(self, state, obs, skill, skills: SkillSet):
        return self.posteriors(state["params"], obs, skills.active).mean(0)[..., skill]


class Smm:
    """SMM (Lee et al., 2019), as realised in URLB: a VAE density model on [s, onehot(z)]
    whose per-sample loss stands in for -log rho(s|z), and a skill predictor q(z|s).
    r = c_s (VAE loss) + c_z log n + c_zs log q(z|s) (SMM's Eq. 3; ``urlb_sign`` flips the
    last term to URLB's +cross-entropy, URLB issue #29). Evaluated at s, as URLB does."""

    discrete = True

    def __init__(self, feature_dim, capacity, hidden, features, state_coef, latent_coef, predictor_coef,
                 urlb_sign, vae_lr, predictor_lr, vae_hidden, vae_code, vae_beta):
        self.feature_dim, self.capacity, self.hidden, self.features = feature_dim, capacity, hidden, features
        self.coefs = (state_coef, latent_coef, predictor_coef)
        self.urlb_sign = urlb_sign
        self.vae_opt, self.pred_opt = optax.adam(vae_lr), optax.adam(predictor_lr)
        self.vae_hidden, self.vae_code, self.vae_beta = vae_hidden, vae_code, vae_beta

    def init(self, key) -> dict:
        k_vae, k_pred = jax.random.split(key)
        vae = nets.vae_init(k_vae, self.feature_dim + self.capacity, self.vae_hidden, self.vae_code)
        pred = nets.discriminator_init(k_pred, self.feature_dim, self.capacity, self.hidden)
        return {"vae": vae, "vae_opt": self.vae_opt.init(vae), "pred": pred, "pred_opt": self.pred_opt.init(pred)}

    def log_posterior(self, params, obs, active):
        return jax.nn.log_softmax(nets.discriminator_logits(params, self.features(obs), active))

    def update(self, state, batch, skills, key):
        rows = jnp.arange(batch.skill.shape[0])
        x = jnp.concatenate([self.features(batch.obs), jax.nn.one_hot(batch.skill, self.capacity)], -1)
        (vae_loss, surprise), g_vae = jax.value_and_grad(
            lambda p: nets.vae_losses(p, x, key, self.vae_beta), has_aux=True)(state["vae"])
        vae, vae_opt = adam_step(self.vae_opt, state["vae"], g_vae, state["vae_opt"])

        def pred_loss(p):
            log_q = self.log_posterior(p, batch.obs, skills.active)[rows, batch.skill]
            return -log_q.mean(), log_q

        (p_loss, log_q), g_pred = jax.value_and_grad(pred_loss, has_aux=True)(state["pred"])
        pred, pred_opt = adam_step(self.pred_opt, state["pred"], g_pred, state["pred_opt"])
        reward = smm_reward(surprise, skills.n_active, log_q, *self.coefs, urlb_sign=self.urlb_sign)
        new = {"vae": vae, "vae_opt": vae_opt, "pred": pred, "pred_opt": pred_opt}
        return new, reward, {"vae_loss": vae_loss, "disc_loss": p_loss, "disc_accuracy": jnp.exp(log_q).mean(),
                             "state_surprise": surprise.mean()}

    def accuracy(self, state, obs, skill, skills: SkillSet):
        return jnp.exp(self.log_posterior(state["pred"], obs, skills.active)[..., skill])


class Lsd:
    """LSD (Park et al., 2022) with discrete skills: a 1-Lipschitz phi (spectral
    normalisation on every layer) of the skill features; r = (phi(s') - phi(s))^T z~ with
    z~ the centred one-hot over the active skills; phi ascends the same objective."""

    discrete = True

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
        return {"params": {"layers": layers, "u": u}, "opt": opt_state}, reward, {"lsd_loss": loss_value}


class WithDiscriminator:
    """An objective plus a DIAYN discriminator trained beside it, only to tell the skill set
    each skill's accuracy q(z|s): LSD with DISCO-DANCE's guidance (paper Table 3). Its
    reward stays the inner objective's."""

    discrete = True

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


class Aps:
    """APS (Liu & Abbeel, 2021): continuous skills w on the unit sphere in R^d, features
    phi(s), a successor-feature critic Q = psi(s, a, w)^T w (``successor_features``), and
    r = APT's particle entropy of phi(s') within the batch + w^T phi(s') / ||phi(s')||.
    phi ascends w^T phi(s')/||phi(s')||. The entropy term's distances are divided by their
    running mean, as URLB does."""

    discrete = False

    def __init__(self, feature_dim, skill_dim, hidden, lr, features, knn_k: int, knn_clip: float = 1e-4):
        self.feature_dim, self.skill_dim, self.hidden, self.features = feature_dim, skill_dim, hidden, features
        self.opt = optax.adam(lr)
        self.knn_k, self.knn_clip = knn_k, knn_clip

    def init(self, key) -> dict:
        params = nets.mlp_init(key, [self.feature_dim, self.hidden, self.hidden, self.skill_dim])
        one = jnp.ones((), jnp.float32)
        return {"params": params, "opt": self.opt.init(params), "moments": (0.0 * one, one, 1e-4 * one)}

    def sample_skill(self, key):
        w = jax.random.normal(key, (self.skill_dim,))
        return w / jnp.linalg.norm(w)

    def update(self, state, batch, skills, key):
        w = batch.skill
        phi = nets.mlp_apply(state["params"], self.features(batch.next_obs))
        nearest = knn_distances(phi, self.knn_k)
        moments = running_moments(state["moments"], nearest)
        explore = apt_entropy_reward(nearest, moments[0], self.knn_clip)
        exploit = aps_exploit_reward(phi, w)

        def loss(params):
            f = nets.mlp_apply(params, self.features(batch.next_obs))
            return -aps_exploit_reward(f, w).mean()

        loss_value, grads = jax.value_and_grad(loss)(state["params"])
        params, opt_state = adam_step(self.opt, state["params"], grads, state["opt"])
        return {"params": params, "opt": opt_state, "moments": moments}, explore + exploit, {
            "aps_loss": loss_value, "r_explore": explore.mean(), "r_exploit": exploit.mean()}

    def features_of(self, state, obs):
        """phi(s), for inferring a task's skill by least squares downstream."""
        return nets.mlp_apply(state["params"], self.features(obs))


class Upside(Diayn):
    """UPSIDE's discriminator (Kamienny et al., 2022): q(z|s) among a node's siblings in the
    skill tree, trained on the states of the diffusing part only (tag 1 in the replay). The
    policy is rewarded there: r = tag (log q(z|s') - log(1 / n_siblings)); the directed part
    earns its return through the critic."""

    def update(self, state: dict, batch: Batch, skills: SkillSet, key):
        rows = jnp.arange(batch.skill.shape[0])
        group = siblings(skills, batch.skill)  # (B, K)
        # transitions of the diffusing part, of nodes still in the tree (not removed ones)
        diffusing = jnp.asarray(batch.tag, jnp.float32) * skills.active[batch.skill]

        def loss(params):
            logits = nets.discriminator_logits(params, self.features(batch.next_obs), group)
            log_q = jax.nn.log_softmax(logits)[rows, batch.skill]
            return -jnp.where(diffusing > 0, log_q, 0.0).sum() / jnp.maximum(diffusing.sum(), 1.0), log_q

        (d_loss, log_q), grads = jax.value_and_grad(loss, has_aux=True)(state["params"])
        params, opt_state = adam_step(self.opt, state["params"], grads, state["opt"])
        reward = jnp.where(diffusing > 0, diayn_reward(log_q, group.sum(-1)), 0.0)
        accuracy = jnp.where(diffusing > 0, jnp.exp(log_q), 0.0).sum() / jnp.maximum(diffusing.sum(), 1.0)
        return {"params": params, "opt": opt_state}, reward, {"disc_loss": d_loss, "disc_accuracy": accuracy}

    def accuracy(self, state: dict, obs, skill, skills: SkillSet):
        logits = nets.discriminator_logits(state["params"], self.features(obs), siblings(skills, skill))
        return jax.nn.softmax(logits)[..., skill]
