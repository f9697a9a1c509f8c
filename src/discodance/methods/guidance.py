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

Without ``reward`` (``guide.reward=false``) it is the growing skill set alone (the paper's curriculum baseline, App. E.4).
A method uses it by the skill set's loop (``training/engine.py: SkillSetLoop``), which calls the
hooks below; DISCO-DANCE, LSD + r_guide and METRA + r_guide do (``guided_skill_set`` presets), any
method with a skill accuracy can (``--set guide.reward=true``). Its settings are ``GuideSettings``,
``guide.<field>`` on the command line and the ``guide`` section of config.json.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from discodance.agents import sac
from discodance.core.types import select
from discodance.objectives import guide as gd
from discodance.skills import skillset as sk
from discodance.skills.guide_selection import DENSITIES, select_guide


@dataclass
class GuideSettings:
    """The guidance settings of a run, ``guide.<field>`` (``Config.guide``)."""
    reward: bool = True
    """Use the guide reward (Eq. 5). False gives DIAYN's reward."""
    grow: bool = True
    """Grow the skill set when most skills are discriminable."""
    coef: float = 1e-4
    """alpha, the guide coefficient."""
    epsilon: float = 0.5
    """Accuracy threshold: skills with q(z|s_T) <= epsilon are unconverged (apprentices)."""
    apprentice_weighting: bool = True
    """Weight the guide reward by 1(q <= eps)(1 - q). False: every skill is an apprentice with
    weight 1 (the paper's 'w/o guide coef' ablation, Table 2)."""
    growth_threshold: int = 5
    """rho: grow when fewer than rho skills are unconverged, by rho new skills."""
    growth_compare: str = "<"
    """Grow when the count of unconverged skills is '<' rho (the paper's "fewer than") or '<=' rho
    (the release)."""
    convergence_test: str = "mean"
    """A skill is unconverged when the 'mean' of its last fifo_length accuracies is <= epsilon,
    or when 'any' of them is (the release)."""
    growth_count: str = "live"
    """Which unconverged skills the growth rule counts: 'live', all of them; 'frozen', not those
    converged at an earlier growth, for good (the release's converged marks)."""
    stall_steps: int = 0
    """The release's stall fallback (not in the paper): after more than this many env steps
    without growth, with a guide chosen, grow if at most 2 rho skills are counted unconverged,
    and raise rho by rho for good. 0 (the paper): off; the release: 250,000."""
    new_skill_init: str = "guide"
    """New skills start as copies of the guide ('guide') or from their random init ('scratch')."""
    walk_fraction: float = 0.2
    """Random-walk length R as a fraction of T (the paper: 0.2). 0 is the 'w/o random walk'
    ablation: the guide is chosen among the skills' terminal states."""
    walk_repeats: int = 5
    """M: rollouts per skill in a guide search."""
    density: str = "knn"
    """Density estimate for the guide search: knn, kde or cells."""
    knn_k: int = 4
    """Neighbours of the kNN density (4 others = the release's k = 5 counting the point itself)."""
    kde_bandwidth: float = 0.0
    """KDE bandwidth; 0 uses Scott's rule."""
    cell_size: float = 0.5
    """Cell side for the cell-count density."""
    efficient_walk: bool = False
    """Appendix B's efficient random walk: converged skills' episodes append R random steps
    whose arrival states queue up for the next guide choice, instead of a separate search."""
    walk_queue: int = 2000
    """Arrival states kept for the efficient random walk."""
    kl_clamp: bool = False
    """Release quirk: clamp the KL to [1, 100] and set values below 10 to 1."""


# The values each text setting may take.
CHOICES = {"density": DENSITIES, "new_skill_init": ("guide", "scratch"), "growth_compare": sk.COMPARISONS,
           "convergence_test": sk.CONVERGENCE_TESTS, "growth_count": sk.GROWTH_COUNTS}


def check(g: GuideSettings, need) -> None:
    """The guidance settings' rules; ``need(ok, message)`` refuses a broken one."""
    for name, choices in CHOICES.items():
        need(getattr(g, name) in choices, f"guide.{name}={getattr(g, name)!r} is not one of {', '.join(choices)}")
    for name in ("walk_repeats", "knn_k", "walk_queue", "growth_threshold"):
        need(getattr(g, name) >= 1, f"guide.{name} must be at least 1, got {getattr(g, name)}")
    need(g.cell_size > 0, f"guide.cell_size must be positive, got {g.cell_size}")
    need(0 < g.epsilon < 1, f"guide.epsilon must lie in (0, 1), got {g.epsilon}")
    need(g.coef >= 0, f"guide.coef must be non-negative, got {g.coef}")
    need(g.stall_steps >= 0, f"guide.stall_steps must be non-negative (0 turns the fallback off), got {g.stall_steps}")
    need(not g.stall_steps or (g.reward and g.grow),
         "guide.stall_steps is a fallback of guided growth: it needs guide.reward=true and guide.grow=true (or set "
         "guide.stall_steps=0)")
    for name in ("walk_fraction", "kde_bandwidth"):
        need(getattr(g, name) >= 0, f"guide.{name} must be non-negative, got {getattr(g, name)}")
    need(not g.efficient_walk or g.walk_fraction > 0, "guide.efficient_walk needs a random walk: set guide.walk_fraction > 0")
    need(not g.efficient_walk or g.reward,
         "guide.efficient_walk is a way to choose the guide: it needs guide.reward=true")


def growth_rule(cfg) -> sk.GrowthRule:
    """The config's growth rule (``skills/skillset.py: GrowthRule``)."""
    g = cfg.guide
    return sk.GrowthRule(g.growth_threshold, g.epsilon, g.growth_compare, g.convergence_test, g.growth_count,
                         g.stall_steps)


def wanted(cfg) -> bool:
    """Whether a run's skill set grows or is guided."""
    return bool(cfg.guide.reward or cfg.guide.grow)


class Guidance:
    """Growth, guide search and guiding of one run. ``pieces``: the run's ``training/engine.py:
    Pieces`` (rollouts, the environment, the capacity), whose ``learn`` carries ``bonus``."""

    def __init__(self, pieces):
        self.pieces, self.settings = pieces, pieces.cfg.guide
        g = self.settings
        self.rule = growth_rule(pieces.cfg)
        self.walk_length = int(round(g.walk_fraction * pieces.T))  # R
        self.bonus = gd.GuideBonus(g.coef, g.epsilon, g.apprentice_weighting, g.kl_clamp) if g.reward else None

    def init(self, actor, point_dim: int):
        """The guide's state: the frozen policy and the efficient walk's queue; None unguided."""
        return gd.init_guide(actor, self.settings.walk_queue, point_dim) if self.settings.reward else None

    # ------------------------------------------------------------------ each episode
    def after_episode(self, guide, env_state, z, q_final, key):
        """The efficient walk (App. B): a converged skill's episode goes on for R random steps whose
        arrival states join the queue. Returns the guide state and the env steps it spent."""
        if not self.settings.efficient_walk:
            return guide, 0
        qualifies = q_final >= self.settings.epsilon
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
        if not self.settings.grow:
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
        g = self.settings
        agent, guide_state = state.agent, state.guide
        if g.reward:
            guide, cost = self._choose_guide(state, key, search)
            skills, new = self._add_skills(state, guide, self._stalled(state))
            guide_state = guide_state._replace(actor=agent.actor)
        else:  # a growing skill set without guidance (the paper's curriculum baseline, App. E.4)
            guide, cost = jnp.asarray(-1, jnp.int32), jnp.asarray(0, jnp.int32)
            skills, new = self._add_skills(state, state.skills.guide, False)
            skills = skills._replace(has_guide=state.skills.has_guide)
        actor, critic, target = agent.actor, agent.critic, agent.target_critic
        if g.reward and g.new_skill_init == "guide":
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
        if not (self.settings.reward and self.settings.efficient_walk):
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
        return state.guide.queue.valid.sum() <= self.settings.knn_k

    def _choose_guide(self, state, key, search: bool = True):
        """Eq. 3 over random-walk arrival states; returns (guide skill, env steps spent)."""
        p, g = self.pieces, self.settings
        density = dict(density=g.density, knn_k=g.knn_k, kde_bandwidth=g.kde_bandwidth or None,
                       cell_size=g.cell_size)

        def searched():
            points, skill_of, valid = self.search_points(state, key)
            cost = state.skills.n_active * g.walk_repeats * (p.T + self.walk_length)
            return select_guide(points, skill_of, valid, **density)[0], cost

        if not g.efficient_walk:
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
        skill_of = jnp.repeat(jnp.arange(p.capacity), self.settings.walk_repeats)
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
