"""DISCO-DANCE's exploration term: the guide reward (paper Eq. 5, Algorithm 1, Appendix A).

    r_explore = -alpha w(z) KL( pi(.|s, z) || pi_guide(.|s, z*) ),   w(z) = 1(q(z) <= eps)(1 - q(z))

pi_guide is the frozen copy of the policy taken when the guide z* was chosen. The term needs
the current policy at s, which the SAC update computes anyway and hands over (``policy``).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from discodance.agents import networks as nets
from discodance.objectives.rewards import gaussian_kl, guide_reward, release_kl_clamp
from discodance.skills.skillset import SkillSet, apprentice_weights


class WalkQueue(NamedTuple):
    """Random-walk arrival states of the efficient variant (Appendix B), newest last."""

    points: jax.Array   # (Q, d)
    skill: jax.Array    # (Q,) int32
    valid: jax.Array    # (Q,) bool
    next: jax.Array     # () int32


class GuideState(NamedTuple):
    actor: dict         # frozen copy of the actor taken when the guide was chosen
    queue: WalkQueue


def init_guide(actor: dict, queue_size: int, point_dim: int) -> GuideState:
    queue = WalkQueue(points=jnp.zeros((queue_size, point_dim), jnp.float32),
                      skill=jnp.zeros((queue_size,), jnp.int32),
                      valid=jnp.zeros((queue_size,), bool), next=jnp.zeros((), jnp.int32))
    return GuideState(actor=actor, queue=queue)


def push(queue: WalkQueue, points, skill, keep) -> WalkQueue:
    """Append points (R, d) of ``skill`` to the FIFO queue if ``keep``."""
    n, cap = points.shape[0], queue.points.shape[0]
    idx = (queue.next + jnp.arange(n)) % cap
    return WalkQueue(points=queue.points.at[idx].set(jnp.where(keep, points, queue.points[idx])),
                     skill=queue.skill.at[idx].set(jnp.where(keep, skill, queue.skill[idx])),
                     valid=queue.valid.at[idx].set(queue.valid[idx] | keep),
                     next=jnp.where(keep, (queue.next + n) % cap, queue.next))


class GuideBonus:
    """The guide reward as an exploration term. ``guide.apprentice_weighting=False`` is the paper's
    'w/o guide coef' ablation (weight 1 for every skill); ``kl_clamp`` the release's shaping."""

    def __init__(self, coef: float, epsilon: float, apprentice_weighting: bool = True, kl_clamp: bool = False):
        self.coef, self.epsilon = coef, epsilon
        self.apprentice_weighting, self.kl_clamp = apprentice_weighting, kl_clamp

    def reward(self, guide: GuideState, skills: SkillSet, obs, skill, policy) -> tuple[jax.Array, dict]:
        """r_explore (B,) for transitions (obs, skill) whose current policy at obs is
        ``policy`` = (mu, log_std), the pre-tanh Gaussian."""
        mu, log_std = policy
        g_mu, g_log_std = nets.actor_apply(guide.actor, obs, jnp.broadcast_to(skills.guide, skill.shape))
        kl = gaussian_kl(mu, log_std, g_mu, g_log_std)
        if self.kl_clamp:
            kl = release_kl_clamp(kl)
        weight = apprentice_weights(skills, self.epsilon, self.apprentice_weighting)[skill]
        r_guide = guide_reward(weight, kl, self.coef)
        return r_guide, {"r_guide": r_guide.mean(), "kl": jnp.where(skills.has_guide, kl.mean(), 0.0),
                         "guided_share": (weight > 0).mean()}
