"""The discrete skill set: a fixed capacity with an active mask, per-skill accuracy,
prioritised sampling and the growth rule (paper Section 3.1, Appendix A and B).

Shapes never change: the set holds ``capacity`` slots, of which the first ``n_active``
are in use. Growing flips mask bits, so nothing recompiles when skills are added.

A skill's *accuracy* is the mean of q(z|s_T) over its last ``fifo_length`` episodes, with
s_T the episode's final state (the release measures it the same way; Appendix B also
tests skills at s_T). It drives three rules:

* apprentices: skills with accuracy <= eps are guided, weight (1 - accuracy)   (Eq. 5)
* growth: when fewer than rho skills have accuracy <= eps, add rho skills      (App. A)
  (each piece of the rule a setting, ``GrowthRule``; the release's rule is one choice of them)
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
    retired: jax.Array         # (K,) bool: converged at some growth, out of a frozen count for good


def init_skillset(capacity: int, n_initial: int, fifo_length: int) -> SkillSet:
    """``n_initial`` active skills, all unconverged (accuracy 0) as in the release."""
    return SkillSet(active=jnp.arange(capacity) < n_initial,
                    n_active=jnp.asarray(n_initial, jnp.int32),
                    accuracy_fifo=jnp.zeros((capacity, fifo_length), jnp.float32),
                    fifo_next=jnp.zeros((capacity,), jnp.int32),
                    episodes=jnp.zeros((capacity,), jnp.int32),
                    guide=jnp.asarray(0, jnp.int32), has_guide=jnp.asarray(False),
                    growths=jnp.asarray(0, jnp.int32),
                    last_growth=jnp.asarray(0, jnp.int32), threshold_raise=jnp.asarray(0, jnp.int32),
                    retired=jnp.zeros((capacity,), bool))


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


COMPARISONS = ("<", "<=")
CONVERGENCE_TESTS = ("mean", "any")
GROWTH_COUNTS = ("live", "frozen")


class GrowthRule(NamedTuple):
    """When the skill set grows (Appendix A, "if most skills are discriminable enough"), piece
    by piece, so that the paper's reading and the release's are both settings:

    * ``compare``: grow when the count is ``<`` rho (the paper's "fewer than") or ``<=`` rho
      (the release);
    * ``test``: a skill is unconverged when the ``mean`` of its last F accuracies is <= eps
      (ours), or when ``any`` of them is (the release's FIFO of (1 - q) 1(q <= eps): its mean is
      nonzero as soon as one entry is);
    * ``count``: ``live``, every unconverged skill counts; or ``frozen``, a skill converged at
      some growth never counts again (the release's converged marks, refreshed at each growth);
    * ``stall_steps``: the release's fallback, 0 for off (``growth_stalled``).

    Stall growths raise rho for good (``SkillSet.threshold_raise``), as the release does.
    """
    threshold: int            # rho
    epsilon: float = 0.5
    compare: str = "<"
    test: str = "mean"
    count: str = "live"
    stall_steps: int = 0


def unconverged(skills: SkillSet, epsilon: float, test: str = "mean"):
    """(K,) active skills that are not yet discriminable: the mean of their last F accuracies
    is at most eps (``test="mean"``), or any one of them is (``test="any"``)."""
    if test == "mean":
        low = skill_accuracy(skills) <= epsilon
    elif test == "any":
        low = (skills.accuracy_fifo <= epsilon).any(-1)
    else:
        raise ValueError(f"unknown convergence test {test!r}; choose from {CONVERGENCE_TESTS}")
    return skills.active & low


def growth_count(skills: SkillSet, rule: GrowthRule):
    """() the number the growth rule compares with rho: the unconverged skills, less the
    skills retired at earlier growths when the count is ``frozen``."""
    counted = unconverged(skills, rule.epsilon, rule.test)
    if rule.count == "frozen":
        counted = counted & ~skills.retired
    elif rule.count != "live":
        raise ValueError(f"unknown growth count {rule.count!r}; choose from {GROWTH_COUNTS}")
    return counted.sum()


def _at_most(count, threshold, compare: str):
    if compare == "<":
        return count < threshold
    if compare == "<=":
        return count <= threshold
    raise ValueError(f"unknown comparison {compare!r}; choose from {COMPARISONS}")


def _has_room(skills: SkillSet):
    return skills.n_active < skills.active.shape[0]


def should_grow(skills: SkillSet, rule: GrowthRule):
    """The growth rule: the count is below rho (``compare``; rho plus its stall raises), and
    there is room."""
    return _at_most(growth_count(skills, rule), rule.threshold + skills.threshold_raise, rule.compare) & _has_room(skills)


def growth_stalled(skills: SkillSet, rule: GrowthRule, env_steps):
    """The release's fallback (not in the paper; off when ``stall_steps`` is 0): more than
    ``stall_steps`` env steps since the last growth, a guide exists, and a count of at most
    rho + rho (rho counting its raises; the release's ``<= threshold + 5``), when the rule
    itself does not fire. Such a growth raises rho by rho."""
    if not rule.stall_steps:
        return jnp.asarray(False)
    waited = env_steps - skills.last_growth > rule.stall_steps
    few = growth_count(skills, rule) <= 2 * rule.threshold + skills.threshold_raise
    return waited & skills.has_guide & few & _has_room(skills) & ~should_grow(skills, rule)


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


def add_skills(skills: SkillSet, n_new: int, guide, env_steps=0, stalled=False,
               unconverged_now=None) -> tuple[SkillSet, jax.Array]:
    """Activate the next ``n_new`` free slots (fewer at capacity) and make ``guide`` the guide,
    at env step ``env_steps``; a ``stalled`` growth (the fallback) raises rho by ``n_new``.
    Active skills outside ``unconverged_now`` (the rule's test just before this growth) retire
    from a frozen count for good.

    New skills start unconverged (accuracy 0). Returns the new set and a (K,) mask of the
    slots just added.
    """
    capacity = skills.active.shape[0]
    if unconverged_now is None:  # nothing retires
        unconverged_now = skills.active
    idx = jnp.arange(capacity)
    new = (idx >= skills.n_active) & (idx < skills.n_active + n_new)
    return skills._replace(
        active=skills.active | new,
        n_active=jnp.minimum(skills.n_active + n_new, capacity).astype(jnp.int32),
        accuracy_fifo=jnp.where(new[:, None], 0.0, skills.accuracy_fifo),
        fifo_next=jnp.where(new, 0, skills.fifo_next),
        guide=jnp.asarray(guide, jnp.int32), has_guide=jnp.asarray(True),
        growths=skills.growths + 1, last_growth=jnp.asarray(env_steps, jnp.int32),
        threshold_raise=skills.threshold_raise + jnp.where(stalled, n_new, 0).astype(jnp.int32),
        retired=skills.retired | (skills.active & ~unconverged_now)), new
