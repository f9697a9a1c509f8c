"""Soft actor-critic for skills, with the skill objective and the guide reward.

One call of ``update`` is one gradient step of all learners, in the order of the paper's
Algorithm 1 (the skill reward is read off the objective before its step):

1. skill objective (e.g. DIAYN's discriminator): one step on the batch, giving r_skill
2. guide reward for apprentices: r_guide = -alpha w(z) KL(pi(.|s,z) || pi_guide(.|s,z*))
3. critic: y = r + gamma (min Q_target(s', a') - beta log pi(a'|s')), twin MSE
4. actor: beta log pi(a~|s) - min Q(s, a~) with the freshly updated critic
5. target critic: Polyak averaging with tau

r_guide enters as a reward (Eq. 5, Algorithm 1); beta is SAC's fixed entropy coefficient
(Appendix A keeps both the entropy and the guide term).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.agents.objectives import adam_step
from discodance.agents.rewards import gaussian_kl, guide_reward
from discodance.skills.skillset import SkillSet, apprentice_weights
from discodance.train.replay import Batch

_LOG_2PI = jnp.log(2.0 * jnp.pi)


class AgentState(NamedTuple):
    actor: dict
    critic: dict
    target_critic: dict
    objective: dict            # the skill objective's networks and optimiser state
    guide_actor: dict          # frozen copy of the actor taken when the guide was chosen
    actor_opt: optax.OptState
    critic_opt: optax.OptState


def make_optimizer(lr: float) -> optax.GradientTransformation:
    return optax.adam(lr)


def init_agent(key, obs_dim: int, action_dim: int, objective, skill_rows: int, hidden: int,
               lr: float, successor_features: int = 0) -> AgentState:
    """``skill_rows``: the skill set's capacity (discrete skills) or the skill dimension."""
    k_actor, k_critic, k_objective = jax.random.split(key, 3)
    actor = nets.actor_init(k_actor, obs_dim, action_dim, skill_rows, hidden)
    critic = nets.critic_init(k_critic, obs_dim, action_dim, skill_rows, hidden, successor_features)
    opt = make_optimizer(lr)
    return AgentState(actor=actor, critic=critic, target_critic=critic, objective=objective.init(k_objective),
                      guide_actor=actor, actor_opt=opt.init(actor), critic_opt=opt.init(critic))


def sample_action(mu, log_std, key, action_range: float):
    """a = r tanh(u), u ~ N(mu, std); returns (a, log pi(a)) with the exact change of variables."""
    eps = jax.random.normal(key, mu.shape)
    u = mu + jnp.exp(log_std) * eps
    log_gauss = (-0.5 * jnp.square(eps) - log_std - 0.5 * _LOG_2PI).sum(-1)
    # log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), stable for large |u|
    log_det = (2.0 * (jnp.log(2.0) - u - jax.nn.softplus(-2.0 * u)) + jnp.log(action_range)).sum(-1)
    return action_range * jnp.tanh(u), log_gauss - log_det


def act(actor: dict, obs, skill, key, action_range: float, deterministic: bool = False):
    mu, log_std = nets.actor_apply(actor, obs, skill)
    if deterministic:
        return action_range * jnp.tanh(mu)
    return sample_action(mu, log_std, key, action_range)[0]


def release_kl_clamp(kl):
    """The release's KL shaping: clamp to [1, 100], then every value up to 10 becomes 1."""
    kl = jnp.clip(kl, 1.0, 100.0)
    return jnp.where(kl <= 10.0, 1.0, kl)


def update(agent: AgentState, skills: SkillSet, batch: Batch, key, cfg, action_range: float,
           objective) -> tuple[AgentState, dict]:
    """One update of the skill objective, critic and actor on ``batch``. ``cfg`` is static."""
    opt = make_optimizer(cfg.lr)
    k_next, k_new = jax.random.split(key)
    s, a, s2, z = batch.obs, batch.action, batch.next_obs, batch.skill

    # 1. the skill objective: r_skill, and one step of its own networks
    objective_state, r_skill, objective_metrics = objective.update(agent.objective, batch, skills,
                                                                   jax.random.fold_in(key, 1))

    # 2. the actor at s, kept (with its backward pass) for step 4; the guide reward
    (mu, log_std), actor_vjp = jax.vjp(lambda p: nets.actor_apply(p, s, z), agent.actor)
    if cfg.guide:
        g_mu, g_log_std = nets.actor_apply(agent.guide_actor, s, jnp.broadcast_to(skills.guide, z.shape))
        kl = gaussian_kl(mu, log_std, g_mu, g_log_std)
        if cfg.kl_clamp:
            kl = release_kl_clamp(kl)
        weight = apprentice_weights(skills, cfg.epsilon, cfg.apprentice_weighting)[z]
        r_guide = guide_reward(weight, kl, cfg.guide_coef)
    else:
        kl = weight = r_guide = jnp.zeros_like(r_skill)
    reward = jax.lax.stop_gradient(r_skill + r_guide)

    # 3. critic
    mu2, log_std2 = nets.actor_apply(agent.actor, s2, z)
    a2, log_pi2 = sample_action(mu2, log_std2, k_next, action_range)
    q_next = nets.critic_apply(agent.target_critic, s2, a2, z).min(-1)
    target = reward + cfg.discount * (q_next - cfg.entropy_coef * log_pi2)

    def critic_loss(p):
        q = nets.critic_apply(p, s, a, z)
        return jnp.square(q - target[:, None]).mean(0).sum(), q

    (c_loss, q), c_grads = jax.value_and_grad(critic_loss, has_aux=True)(agent.critic)
    critic, critic_opt = adam_step(opt, agent.critic, c_grads, agent.critic_opt)

    # 4. actor, through the distribution computed in step 2
    def actor_loss(mu, log_std):
        a_new, log_pi = sample_action(mu, log_std, k_new, action_range)
        q_new = nets.critic_apply(critic, s, a_new, z).min(-1)
        return (cfg.entropy_coef * log_pi - q_new).mean(), log_pi

    (a_loss, log_pi), dist_grads = jax.value_and_grad(actor_loss, argnums=(0, 1), has_aux=True)(mu, log_std)
    (actor_grads,) = actor_vjp(dist_grads)
    actor, actor_opt = adam_step(opt, agent.actor, actor_grads, agent.actor_opt)

    # 5. target critic
    target_critic = optax.incremental_update(critic, agent.target_critic, cfg.tau)

    metrics = {"critic_loss": c_loss, "actor_loss": a_loss, "r_skill": r_skill.mean(), "r_guide": r_guide.mean(),
               "kl": jnp.where(skills.has_guide, kl.mean(), 0.0), "guided_share": (weight > 0).mean(),
               "q": q.mean(), "entropy": -log_pi.mean(), **objective_metrics}
    agent = agent._replace(actor=actor, critic=critic, target_critic=target_critic, objective=objective_state,
                           actor_opt=actor_opt, critic_opt=critic_opt)
    return agent, metrics


def copy_skill_rows(params: dict, source, targets_mask) -> dict:
    """Copy the first-layer skill row of ``source`` into every slot in ``targets_mask``.

    With all other weights shared, pi(.|s, z_new) = pi(.|s, z*) (or Q) right after the copy.
    """
    trunk = params["trunk"]
    rows = jnp.where(targets_mask[:, None], trunk["skill"][source][None, :], trunk["skill"])
    return {**params, "trunk": {**trunk, "skill": rows}}
