"""The protocol every skill objective follows, and the reward it returns."""

from __future__ import annotations

from typing import NamedTuple, Protocol

import jax

from discodance.core.types import Batch
from discodance.skills.skillset import SkillSet


class Reward(NamedTuple):
    """The two terms of paper Eq. 4 for each transition of a batch, (B,) each."""

    skill: jax.Array
    explore: jax.Array | float = 0.0

    def with_explore(self, extra) -> "Reward":
        """Another exploration term on top of this one (DISCO-DANCE's guide term)."""
        return Reward(self.skill, self.explore + extra)

    @property
    def total(self):
        """r = r_skill + r_explore (paper Eq. 4)."""
        return self.skill + self.explore


class Objective(Protocol):
    """A skill objective.

    ``discrete``: skills are slots of the skill set (else vectors, ``sample_skill`` draws one).
    ``tracks_accuracy``: it answers ``accuracy``, the q(z|s) that the skill set's apprentices,
    growth and prioritised sampling need; guidance and growth require it.
    ``reference_size``: how many more next states, drawn from the replay beside the batch, the
    update gets as ``batch.extra["reference_obs"]`` (a density estimated on a larger sample
    than the update's batch, as APS's particle entropy may be); 0 for none.
    """

    discrete: bool
    tracks_accuracy: bool
    reference_size: int

    def init(self, key) -> dict: ...

    def update(self, state: dict, batch: Batch, skills: SkillSet, key) -> tuple[dict, Reward, dict]:
        """One gradient step of the objective's networks on ``batch``: (new state, the batch's
        reward terms read off the networks before the step, metrics)."""
        ...

    def accuracy(self, state: dict, obs, skill, skills: SkillSet):
        """q(z = skill | obs) (objectives with ``tracks_accuracy``)."""
        ...
