"""Uniform random actions: the floor every coverage table compares with, not a skill method.

Nothing is learned. A run spends its budget at once and is evaluated as every method's run is
(``docs/coverage.md``): each of its skill slots (the fixed baselines' count, so the same number
of rollouts as theirs) ``eval_episodes`` times, for the environment's episode length from fresh
resets, every action uniform in [-r, r]^|A|. Both protocols give the same rollouts: a uniform
policy has no mean action to take (its mean, 0, would be another baseline, one that stands still).
"""

from __future__ import annotations

import jax.numpy as jnp

from discodance.methods.base import Method
from discodance.objectives.diayn import Diayn


class RandomActionsLoop:
    """The skill set's loop (``training/engine.py: SkillSetLoop``) with nothing to learn: an episode
    spends what is left of the budget, an evaluation acts uniformly at random."""

    def __init__(self, pieces):
        self.p = pieces
        self.segment_length = pieces.T

    def init(self, key):
        return self.p.init_state(key)

    def episode(self, state, random_actions: bool, learn: bool):
        spent = jnp.maximum(state.budget - state.env_steps, 0)
        return state._replace(env_steps=state.env_steps + spent), ({}, jnp.zeros((), jnp.int32))

    def needs_growth(self, state):
        return jnp.asarray(False)

    def grow(self, state, need, key):
        return state, {"guide": jnp.asarray(-1, jnp.int32), "search_steps": jnp.zeros((), jnp.int32)}

    def evaluate(self, state, key, deterministic: bool):
        p = self.p
        skill_of = p.eval_skills()
        positions, _, _ = p.rollouts(state.agent.actor, skill_of, key, False, used=state.skills.active[skill_of],
                                     policy=lambda t, obs, z, k: p.random_action(k))
        return positions.reshape(p.capacity, p.cfg.eval_episodes, p.T + 1, -1)


class RandomActions(Method):
    name = "random"
    summary = ("none (uniform random actions)", "none", "none", "the fixed baselines' count, for the rollouts")
    objective_type = Diayn  # (its networks are made and never trained: the skill set needs an objective)

    def objective(self, cfg, feature_dim, capacity, features):
        return Diayn(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)

    def guidance(self, pieces):
        return None  # (its own loop grows what it grows)

    def make_loop(self, pieces):
        return RandomActionsLoop(pieces)

    def figure_hints(self, cfg, pieces=None):
        return "(uniform random actions)", {}


METHOD = RandomActions()
