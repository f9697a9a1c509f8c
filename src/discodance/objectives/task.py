"""A downstream task's reward as the objective of a finetuning run (docs/finetuning.md).

r = the environment's task reward of each transition, read from the replay's ``reward`` column;
no exploration term. The pretrained method's objective stays only for what shapes the networks
and the skills: discrete slots, or a continuous skill's dimension.
"""

from __future__ import annotations

import jax.numpy as jnp

from discodance.core.types import REWARD
from discodance.objectives.base import Reward


class TaskReward:
    tracks_accuracy = False
    reference_size = 0

    def __init__(self, pretrained):
        self.discrete = pretrained.discrete
        self.skill_dim = getattr(pretrained, "skill_dim", 1)
        # the critic the pretrained networks have (APS's successor features, METRA's plain one)
        self.successor_features = False if pretrained.discrete else pretrained.successor_features
        self.pretrained = pretrained  # its prior over continuous skills draws the regression episodes of a continuous skill's task

    def sample_skill(self, key):
        return self.pretrained.sample_skill(key)

    def init(self, key) -> dict:
        return {}

    def update(self, state: dict, batch, skills, key):
        reward = batch.extra[REWARD]
        return state, Reward(reward), {"task_reward": jnp.mean(reward)}
