"""The discrete skill set: a fixed capacity with an active mask, per-skill accuracy,
prioritised sampling and the growth rule (paper Section 3.1, Appendix A and B).

Shapes never change: the set holds ``capacity`` slots, of which the first ``n_active``
are in use. Growing flips mask bits, so nothing recompiles when skills are added.

A skill's *accuracy* is the mean of q(z|s_T) over its last ``fifo_length`` episodes, with
s_T the episode's final state (the release measures it the same way; Appendix B also
tests skills at s_T). It drives three rules:

* apprentices: skills with accuracy <= eps are guided, weight (1 - accuracy)   (Eq. 5)
* growth: when fewer than rho skills have accuracy <= eps, add rho skills      (App. A)
  (optionally also the release's stall fallback, see ``growth_stalled``)
* prioritised sampling: p(z) proportional to the discriminator error 1 - acc   (App. A)
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

PRIORITIES = ("proportional", "softmax", "uniform")


class SkillSet(NamedTuple):
    active: jax.Array          # (K,) bool: slots in use
    n_active: jax.Array        # () int32
    accuracy_fifo: jax.Array   # (K, F) q(z|s_T) of the skill's last F episodes
    fifo_next: jax.Array       # (K,) int32: where the next value goes
    episodes: jax.Array        # (K,) int32: episodes run per skill
    guide: jax.Array           # () int32: the guide skill z*
    has_guide: jax.Array       # () bool: False until the first guide is chosen
    growths: jax.Array         # () int32: how many times skills were added
    last_growth: jax.Array     # () int32: env step of the last growth (the stall fallback)
    threshold_raise: jax.Array # () int32: added to rho by each stall growth (the stall fallback)


def init_skillset(capacity: int, n_initial: int, fifo_length: int) -> SkillSet:
    """``n_initial`` active skills, all unconverged (accuracy 0) as in the release."""
    return SkillSet(active=jnp.arange(capacity) < n_initial,
                    n_active=jnp.asarray(n_initial, jnp.int32),
                    accuracy_fifo=jnp.zeros((capacity, fifo_length), jnp.float32),
                    fifo_next=jnp.zeros((capacity,), jnp.int32),
                    episodes=jnp.zeros((capacity,), jnp.int32),
                    guide=jnp.asarray(0, jnp.int32), has_guide=jnp.asarray(False),
                    growths=jnp.asarray(0, jnp.int32),
                    last_growth=jnp.asarray(0, jnp.int32), threshold_raise=jnp.asarray(0, jnp.int32))


def guide_weight(accuracy, epsilon):
    """How strongly a skill is guided (Eq. 5): 1(q <= eps) (1 - q). Converged skills (q > eps)
    get 0, and the less discriminable a skill, the more it is pulled towards the guide."""
    return jnp.where(accuracy <= epsilon, 1.0 - accuracy, 0.0)


def skill_accuracy(skills: SkillSet):
    """(K,) mean of each skill's recent q(z|s_T)."""
    return skills.accuracy_fifo.mean(-1)


def record_episode(skills: SkillSet, skill, q_final) -> SkillSet:
    """Push q(z|s_T) of a finished episode of ``skill`` into that skill's FIFO."""
    slot = skills.fifo_next[skill]
    return skills._replace(
        accuracy_fifo=skills.accuracy_fifo.at[skill, slot].set(q_final),
        fifo_next=skills.fifo_next.at[skill].set((slot + 1) % skills.accuracy_fifo.shape[1]),
        episodes=skills.episodes.at[skill].add(1))


def sampling_logits(skills: SkillSet, priority: str, floor: float):
    """Log-weights of the skill distribution at each reset.

    * proportional (paper, App. A): p(z) ~ (1 - accuracy) + floor. The floor keeps skills
      that have converged in the replay, so the discriminator does not forget them.
    * softmax (release): p(z) ~ exp(1(acc <= 0.5)(1 - acc)), weights within [1, e].
    * uniform (DIAYN and the fixed-skill baselines).
    """
    acc = skill_accuracy(skills)
    if priority == "proportional":
        logits = jnp.log(1.0 - acc + floor)
    elif priority == "softmax":
        logits = guide_weight(acc, 0.5)
    elif priority == "uniform":
        logits = jnp.zeros_like(acc)
    else:
        raise ValueError(f"unknown priority {priority!r}; choose from {PRIORITIES}")
    return jnp.where(skills.active, logits, -jnp.inf)


def sample_skill(key, skills: SkillSet, priority: str, floor: float):
    return jax.random.categorical(key, sampling_logits(skills, priority, floor)).astype(jnp.int32)


def unconverged(skills: SkillSet, epsilon: float):
    """(K,) active skills whose accuracy is at most eps."""
    return skills.active & (skill_accuracy(skills) <= epsilon)


def _has_room(skills: SkillSet):
    return skills.n_active < skills.active.shape[0]


def should_grow(skills: SkillSet, epsilon: float, threshold: int):
    """The growth rule: fewer than ``threshold`` (rho) skills are unconverged, and there is room.
    Stall growths (below) raise the threshold for good, as the release does."""
    return (unconverged(skills, epsilon).sum() < threshold + skills.threshold_raise) & _has_room(skills)


def growth_stalled(skills: SkillSet, epsilon: float, threshold: int, env_steps, stall_steps: int):
    """The release's fallback (not in the paper; off when ``stall_steps`` is 0): more than
    ``stall_steps`` env steps since the last growth, a guide exists, and fewer than
    2 rho unconverged skills (rho counting its raises). Such a growth raises rho by rho."""
    if not stall_steps:
        return jnp.asarray(False)
    waited = env_steps - skills.last_growth > stall_steps
    few = unconverged(skills, epsilon).sum() < 2 * threshold + skills.threshold_raise
    return waited & skills.has_guide & few & _has_room(skills) & ~should_grow(skills, epsilon, threshold)


def apprentice_weights(skills: SkillSet, epsilon: float, use_coefficient: bool = True):
    """(K,) weight of the guide reward per skill: 1(acc <= eps)(1 - acc) for active skills
    other than the guide, 0 before a guide exists. ``use_coefficient=False`` is the paper's
    'w/o guide coef' ablation: every skill but the guide gets weight 1."""
    if use_coefficient:
        w = guide_weight(skill_accuracy(skills), epsilon)
    else:
        w = jnp.ones(skills.active.shape, jnp.float32)
    not_guide = jnp.arange(skills.active.shape[0]) != skills.guide
    return jnp.where(skills.active & not_guide & skills.has_guide, w, 0.0)


def add_skills(skills: SkillSet, n_new: int, guide, env_steps=0, stalled=False) -> tuple[SkillSet, jax.Array]:
    """Activate the next ``n_new`` free slots (fewer at capacity) and make ``guide`` the guide,
    at env step ``env_steps``; a ``stalled`` growth (the fallback) raises rho by ``n_new``.

    New skills start unconverged (accuracy 0). Returns the new set and a (K,) mask of the
    slots just added.
    """
    capacity = skills.active.shape[0]
    idx = jnp.arange(capacity)
    new = (idx >= skills.n_active) & (idx < skills.n_active + n_new)
    return skills._replace(
        active=skills.active | new,
        n_active=jnp.minimum(skills.n_active + n_new, capacity).astype(jnp.int32),
        accuracy_fifo=jnp.where(new[:, None], 0.0, skills.accuracy_fifo),
        fifo_next=jnp.where(new, 0, skills.fifo_next),
        guide=jnp.asarray(guide, jnp.int32), has_guide=jnp.asarray(True),
        growths=skills.growths + 1, last_growth=jnp.asarray(env_steps, jnp.int32),
        threshold_raise=skills.threshold_raise + jnp.where(stalled, n_new, 0).astype(jnp.int32)), new
