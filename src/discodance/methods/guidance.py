"""DISCO-DANCE's guidance (Kim et al., NeurIPS 2023, Section 3 and Appendix B), in one place.

When fewer than rho skills are unconverged (q(z|s_T) <= epsilon), the skill set grows:

1. **Guide search** (Section 3.1): M rollouts of every skill to T, then R = walk_fraction x T
   uniform random steps from each terminal state; the arrival states' density (kNN, KDE or cell
   counts, ``skills/guide_selection.py``) picks the guide, the skill nearest the least-visited
   states (Eq. 3). The steps count against the budget. With the *efficient random walk*
   (Appendix B) converged skills' training episodes append the R random steps instead, and their
   arrival states queue up for the next choice; a search runs only when the queue is short.
2. **Guiding** (Section 3.2): a frozen copy of the policy is kept as pi_guide; the apprentices
   (unconverged skills) get the guide reward of Eq. 5 (``objectives/guide.py``), here built as
   ``bonus`` for the update.
3. **Growth with guide initialisation**: rho new skills are added, their actor and critic rows
   copied from the guide's (``new_skill_init``).

Without ``guide`` it is the growing skill set alone (the paper's curriculum baseline, App. E.4).
A method uses it by the skill set's loop (``training/engine.py: SkillSetLoop``), which calls the
hooks below; DISCO-DANCE, LSD + r_guide and METRA + r_guide do (``guided_skill_set`` presets), any
method with a skill accuracy can (``--set guide=true``). The settings are the run config's guidance
section (``config.py``).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from discodance.agents import sac
from discodance.core.types import select
from discodance.objectives import guide as gd
from discodance.skills import skillset as sk
from discodance.skills.guide_selection import select_guide


def growth_rule(cfg) -> sk.GrowthRule:
    """The config's growth rule (``skills/skillset.py: GrowthRule``)."""
    return sk.GrowthRule(cfg.growth_threshold, cfg.epsilon, cfg.growth_compare, cfg.convergence_test,
                         cfg.growth_count, cfg.stall_steps)


def wanted(cfg) -> bool:
    """Whether a run's skill set grows or is guided."""
    return bool(cfg.guide or cfg.grow)


class Guidance:
    """Growth, guide search and guiding of one run. ``pieces``: the run's ``training/engine.py:
    Pieces`` (rollouts, the environment, the capacity), whose ``learn`` carries ``bonus``."""

    def __init__(self, pieces):
        self.pieces, self.cfg = pieces, pieces.cfg
        cfg = self.cfg
        self.rule = growth_rule(cfg)
        self.walk_length = int(round(cfg.walk_fraction * pieces.T))  # R
        self.bonus = (gd.GuideBonus(cfg.guide_coef, cfg.epsilon, cfg.apprentice_weighting, cfg.kl_clamp)
                      if cfg.guide else None)

    def init(self, actor, point_dim: int):
        """The guide's state: the frozen policy and the efficient walk's queue; None unguided."""
        return gd.init_guide(actor, self.cfg.walk_queue, point_dim) if self.cfg.guide else None

    # ------------------------------------------------------------------ each episode
    def after_episode(self, guide, env_state, z, q_final, key):
        """The efficient walk (App. B): a converged skill's episode goes on for R random steps whose
        arrival states join the queue. Returns the guide state and the env steps it spent."""
        if not self.cfg.efficient_walk:
            return guide, 0
        qualifies = q_final >= self.cfg.epsilon
        points = self.random_walk(env_state, key)
        guide = guide._replace(queue=gd.push(guide.queue, points, z, qualifies))
        return guide, self.walk_length * qualifies.astype(jnp.int32)

    def random_walk(self, env_state, key):
        """R uniform random steps from ``env_state``; the R arrival positions (R, d)."""
        p = self.pieces

        def step(es, k):
            es = p.env.step(es, p.random_action(k))
            return es, p.env.position(es.obs)

        _, points = jax.lax.scan(step, env_state, jax.random.split(key, max(self.walk_length, 1)))
        return points[: self.walk_length] if self.walk_length > 0 else points

    # ------------------------------------------------------------------ growth
    def needs_growth(self, state):
        if not self.cfg.grow:
            return jnp.asarray(False)
        live = state.env_steps < state.budget
        return live & (sk.should_grow(state.skills, self.rule) | self._stalled(state))

    def _stalled(self, state):
        return sk.growth_stalled(state.skills, self.rule, state.env_steps)

    def _add_skills(self, state, guide, stalled):
        return sk.add_skills(state.skills, self.rule.threshold, guide, state.env_steps, stalled,
                             sk.unconverged(state.skills, self.rule.epsilon, self.rule.test))

    def grow(self, state, need, key, search: bool = True):
        """Choose a guide, freeze a copy of the policy, add rho skills initialised from it.
        ``search=False`` (the efficient walk, every growing seed's queue full): the guide comes
        from the queue and the search is not compiled in (``queue_short``)."""
        cfg = self.cfg
        agent, guide_state = state.agent, state.guide
        if cfg.guide:
            guide, cost = self._choose_guide(state, key, search)
            skills, new = self._add_skills(state, guide, self._stalled(state))
            guide_state = guide_state._replace(actor=agent.actor)
        else:  # a growing skill set without guidance (the paper's curriculum baseline, App. E.4)
            guide, cost = jnp.asarray(-1, jnp.int32), jnp.asarray(0, jnp.int32)
            skills, new = self._add_skills(state, state.skills.guide, False)
            skills = skills._replace(has_guide=state.skills.has_guide)
        actor, critic, target = agent.actor, agent.critic, agent.target_critic
        if cfg.guide and cfg.new_skill_init == "guide":
            actor, critic, target = (sac.copy_skill_rows(q, guide, new) for q in (actor, critic, target))
        grown = (agent._replace(actor=actor, critic=critic, target_critic=target), guide_state, skills,
                 state.env_steps + cost)
        agent, guide_state, skills, env_steps = select(need, grown, (state.agent, state.guide, state.skills,
                                                                      state.env_steps))
        return (state._replace(agent=agent, guide=guide_state, skills=skills, env_steps=env_steps),
                {"guide": guide, "search_steps": cost * need})

    def compiled_grow(self, over_seeds, grow):
        """The compiled growth. With the efficient walk, the host picks the program: under vmap a
        per-seed branch runs both sides, so a search that a full queue makes unneeded (T + R
        steps of every skill slot, M times) would still run at every growth."""
        searching = over_seeds(grow, donate=True)
        if not (self.cfg.guide and self.cfg.efficient_walk):
            return searching
        from_queue = over_seeds(functools.partial(grow, search=False), donate=True)
        short = over_seeds(self.queue_short)

        def chosen(state, need, keys):
            must_search = np.asarray(short(state))[np.asarray(need)].any()
            return (searching if must_search else from_queue)(state, need, keys)
        return chosen

    # ------------------------------------------------------------------ the guide search
    def queue_short(self, state):
        """Whether the efficient walk's queue holds too few arrival states for the kNN density,
        so that a growth must search (App. B)."""
        return state.guide.queue.valid.sum() <= self.cfg.knn_k

    def _choose_guide(self, state, key, search: bool = True):
        """Eq. 3 over random-walk arrival states; returns (guide skill, env steps spent)."""
        p, cfg = self.pieces, self.cfg
        density = dict(density=cfg.density, knn_k=cfg.knn_k, kde_bandwidth=cfg.kde_bandwidth or None,
                       cell_size=cfg.cell_size)

        def searched():
            points, skill_of, valid = self.search_points(state, key)
            cost = state.skills.n_active * cfg.walk_repeats * (p.T + self.walk_length)
            return select_guide(points, skill_of, valid, **density)[0], cost

        if not cfg.efficient_walk:
            return searched()
        q = state.guide.queue
        from_queue = select_guide(q.points, q.skill, q.valid, **density)[0]
        if not search:
            return from_queue, jnp.zeros((), jnp.int32)
        guide, cost = searched()  # fallback when the queue is (nearly) empty
        short = self.queue_short(state)
        return jnp.where(short, guide, from_queue), jnp.where(short, cost, 0)

    def search_points(self, state, key):
        """M rollouts of every skill slot to T, then R uniform random steps (Section 3.1),
        in a fresh environment instance. With R = 0, the terminal states."""
        p = self.pieces
        skill_of = jnp.repeat(jnp.arange(p.capacity), self.cfg.walk_repeats)
        k_roll, k_walk = jax.random.split(key)
        _, final, _ = p.rollouts(state.agent.actor, skill_of, k_roll, deterministic=False,
                                 used=state.skills.active[skill_of])
        if self.walk_length > 0:
            points = jax.vmap(self.random_walk)(final, jax.random.split(k_walk, skill_of.shape[0]))
        else:
            points = p.env.position(final.obs)[:, None, :]
        n_per = points.shape[1]
        skill_of = jnp.repeat(skill_of, n_per)
        points = points.reshape(-1, points.shape[-1])
        return points, skill_of, state.skills.active[skill_of]
