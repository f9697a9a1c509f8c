"""One update of every learner of a method, in the order of the paper's Algorithm 1.

1. the skill objective takes its step on the batch and returns its reward terms, read off
   its networks before the step: r_skill and its own r_explore (DISDAIN, SMM, APS)
2. DISCO-DANCE's guide term, another r_explore, from the policy at s (guided methods)
3. r = r_skill + r_explore (paper Eq. 4: ``Reward.total``), the reward of the SAC update
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from discodance.agents import sac


def update(agent: sac.AgentState, objective_state, guide, skills, batch, key, *, objective, bonus,
           settings: sac.SacSettings):
    """Returns (agent, objective state, metrics). ``bonus`` is the guide term or None."""
    def reward_fn(policy):
        new_objective, reward, metrics = objective.update(objective_state, batch, skills, jax.random.fold_in(key, 1))
        if bonus is not None:
            r_guide, guide_metrics = bonus.reward(guide, skills, batch.obs, batch.skill, policy)
            reward = reward.with_explore(r_guide)
            metrics = {**metrics, **guide_metrics}
        metrics = {"r_skill": reward.skill.mean(), "r_explore": jnp.mean(reward.explore), **metrics}
        return reward.total, (new_objective, metrics)

    agent, (new_objective, metrics), sac_metrics = sac.update(agent, batch, reward_fn, key, settings)
    return agent, new_objective, {**sac_metrics, **metrics}
