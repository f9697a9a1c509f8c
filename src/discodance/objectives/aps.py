"""APS (Liu & Abbeel, 2021): continuous skills, successor features and a particle entropy."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.agents.sac import adam_step
from discodance.objectives.base import Reward
from discodance.objectives.rewards import apt_entropy_reward, aps_exploit_reward, knn_distances, running_moments


class Aps:
    """Skills w on the unit sphere in R^d, features phi(s), a successor-feature critic
    Q = psi(s, a, w)^T w; r_explore = APT's particle entropy of phi(s') within the batch,
    r_skill = w^T phi(s') / ||phi(s')||. phi ascends r_skill. The entropy's distances are
    divided by their running mean, as URLB does. With ``reference_size`` > 0 each transition's
    neighbours are sought among the batch and that many more replay states (URLB estimates
    within its update batch of 1,024; ours is 64)."""

    discrete = False
    tracks_accuracy = False
    successor_features = True  # the critic: Q = psi(s, a, w)^T w

    def __init__(self, feature_dim, skill_dim, hidden, lr, features, knn_k: int, knn_clip: float = 1e-4,
                 reference_size: int = 0):
        self.feature_dim, self.skill_dim, self.hidden, self.features = feature_dim, skill_dim, hidden, features
        self.opt = optax.adam(lr)
        self.knn_k, self.knn_clip = knn_k, knn_clip
        self.reference_size = reference_size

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
        among = phi
        if self.reference_size:
            more = nets.mlp_apply(state["params"], self.features(batch.extra["reference_obs"]))
            among = jnp.concatenate([phi, more])
        nearest = knn_distances(phi, self.knn_k, among)
        moments = running_moments(state["moments"], nearest)
        explore = apt_entropy_reward(nearest, moments[0], self.knn_clip)
        exploit = aps_exploit_reward(phi, w)

        def loss(params):
            f = nets.mlp_apply(params, self.features(batch.next_obs))
            return -aps_exploit_reward(f, w).mean()

        loss_value, grads = jax.value_and_grad(loss)(state["params"])
        params, opt_state = adam_step(self.opt, state["params"], grads, state["opt"])
        return ({"params": params, "opt": opt_state, "moments": moments}, Reward(skill=exploit, explore=explore),
                {"aps_loss": loss_value})

    def unit_features(self, state, x):
        """phi / ||phi|| of ``x``, already the objective's input (``features(obs)``, the
        evaluation's positions)."""
        phi = nets.mlp_apply(state["params"], x)
        return phi / jnp.maximum(jnp.linalg.norm(phi, axis=-1, keepdims=True), 1e-8)

    def task_features(self, state, positions):
        """The features whose linear combination is this skill reward along trajectories (N, T+1, d):
        phi(s') / ||phi(s')|| (N, T, d), the regressors of a task's skill downstream (r ~ w^T phi)."""
        return self.unit_features(state, positions[:, 1:])
