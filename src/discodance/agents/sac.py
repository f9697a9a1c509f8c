"""Soft actor-critic for skill-conditioned policies: the core every method shares.

One call of ``update`` is one gradient step of the critic and the actor on a batch whose
reward the caller supplies (``training/update.py`` composes it, paper Eq. 4):

1. the actor at s, kept with its backward pass for step 3; ``reward_fn`` gets this policy
   (DISCO-DANCE's guide term compares it with the guide's) and returns each transition's reward
2. critic: y = r + gamma (min Q_target(s', a') - beta log pi(a'|s')), twin MSE (y = r where s'
   is terminal, for environments that terminate)
3. actor: beta log pi(a~|s) - min Q(s, a~) with the freshly updated critic
4. target critic: Polyak averaging with tau

beta is SAC's entropy coefficient (Appendix A keeps both the entropy and the guide term): fixed
(the paper), or tuned to a target entropy H* (SAC's automatic temperature, Haarnoja et al. 2018b;
LSD's and METRA's releases): 5. log beta takes an Adam step on -log beta (log pi(a~|s) + H*).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import optax

from discodance.agents import networks as nets
from discodance.core.types import TERMINAL, Batch

_LOG_2PI = jnp.log(2.0 * jnp.pi)


class SacSettings(NamedTuple):
    """What the SAC update needs of a run's configuration."""

    lr: float
    discount: float
    tau: float
    entropy_coef: float
    action_range: float
    target_entropy: float | None = None  # H* in nats; None: beta is fixed at entropy_coef


class AgentState(NamedTuple):
    actor: dict
    critic: dict
    target_critic: dict
    actor_opt: optax.OptState
    critic_opt: optax.OptState
    temperature: dict | None = None  # {"log_beta", "opt"} when beta is tuned; None when fixed


def entropy_coef(agent: AgentState, settings: SacSettings):
    """beta: the fixed coefficient, or exp(log beta) when it is tuned."""
    return settings.entropy_coef if agent.temperature is None else jnp.exp(agent.temperature["log_beta"])


def temperature_loss(log_beta, log_pi, target_entropy: float):
    """SAC's temperature loss, -log beta (log pi + H*) averaged over the batch: its gradient
    in log beta is H(pi) - H*, so beta falls while the policy's entropy exceeds the target."""
    return -(log_beta * jax.lax.stop_gradient(log_pi + target_entropy)).mean()


def make_optimizer(lr: float) -> optax.GradientTransformation:
    return optax.adam(lr)


def adam_step(opt, params, grads, opt_state):
    updates, opt_state = opt.update(grads, opt_state, params)
    return optax.apply_updates(params, updates), opt_state


def init_agent(k_actor, k_critic, obs_dim: int, action_dim: int, skill_rows: int, hidden: int, lr: float,
               successor_features: int = 0, tuned_entropy_coef: float | None = None) -> AgentState:
    """``skill_rows``: the skill set's capacity (discrete skills) or the skill dimension.
    ``tuned_entropy_coef``: beta's initial value when it is tuned (None: beta is fixed)."""
    actor = nets.actor_init(k_actor, obs_dim, action_dim, skill_rows, hidden)
    critic = nets.critic_init(k_critic, obs_dim, action_dim, skill_rows, hidden, successor_features)
    opt = make_optimizer(lr)
    temperature = None
    if tuned_entropy_coef is not None:
        log_beta = jnp.log(jnp.asarray(tuned_entropy_coef, jnp.float32))
        temperature = {"log_beta": log_beta, "opt": opt.init(log_beta)}
    return AgentState(actor=actor, critic=critic, target_critic=critic, actor_opt=opt.init(actor),
                      critic_opt=opt.init(critic), temperature=temperature)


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


def update(agent: AgentState, batch: Batch, reward_fn, key, settings: SacSettings):
    """One update of critic and actor on ``batch``. ``reward_fn(policy) -> (reward (B,), aux)``
    with ``policy`` the actor's (mu, log_std) at the batch's s. Returns (agent, aux, metrics)."""
    opt = make_optimizer(settings.lr)
    k_next, k_new = jax.random.split(key)
    s, a, s2, z = batch.obs, batch.action, batch.next_obs, batch.skill
    r = settings.action_range
    beta = entropy_coef(agent, settings)

    # 1. the actor at s, kept (with its backward pass) for step 3; the reward
    (mu, log_std), actor_vjp = jax.vjp(lambda p: nets.actor_apply(p, s, z), agent.actor)
    reward, aux = reward_fn((mu, log_std))
    reward = jax.lax.stop_gradient(reward)

    # 2. critic
    mu2, log_std2 = nets.actor_apply(agent.actor, s2, z)
    a2, log_pi2 = sample_action(mu2, log_std2, k_next, r)
    q_next = nets.critic_apply(agent.target_critic, s2, a2, z).min(-1)
    continuing = 1.0 - batch.extra.get(TERMINAL, 0.0)  # a terminal state's value is not bootstrapped
    target = reward + settings.discount * continuing * (q_next - beta * log_pi2)

    def critic_loss(p):
        q = nets.critic_apply(p, s, a, z)
        return jnp.square(q - target[:, None]).mean(0).sum(), q

    (c_loss, q), c_grads = jax.value_and_grad(critic_loss, has_aux=True)(agent.critic)
    critic, critic_opt = adam_step(opt, agent.critic, c_grads, agent.critic_opt)

    # 3. actor, through the distribution computed in step 1
    def actor_loss(mu, log_std):
        a_new, log_pi = sample_action(mu, log_std, k_new, r)
        q_new = nets.critic_apply(critic, s, a_new, z).min(-1)
        return (beta * log_pi - q_new).mean(), log_pi

    (a_loss, log_pi), dist_grads = jax.value_and_grad(actor_loss, argnums=(0, 1), has_aux=True)(mu, log_std)
    (actor_grads,) = actor_vjp(dist_grads)
    actor, actor_opt = adam_step(opt, agent.actor, actor_grads, agent.actor_opt)

    # 4. target critic
    target_critic = optax.incremental_update(critic, agent.target_critic, settings.tau)

    metrics = {"critic_loss": c_loss, "actor_loss": a_loss, "q": q.mean(), "entropy": -log_pi.mean()}

    # 5. the temperature, when tuned
    temperature = agent.temperature
    if temperature is not None:
        t_grad = jax.grad(temperature_loss)(temperature["log_beta"], log_pi, settings.target_entropy)
        log_beta, t_opt = adam_step(opt, temperature["log_beta"], t_grad, temperature["opt"])
        temperature = {"log_beta": log_beta, "opt": t_opt}
        metrics["entropy_coef"] = beta
    agent = AgentState(actor=actor, critic=critic, target_critic=target_critic, actor_opt=actor_opt,
                       critic_opt=critic_opt, temperature=temperature)
    return agent, aux, metrics


def copy_skill_rows(params: dict, source, targets_mask) -> dict:
    """Copy the first-layer skill row of ``source`` into every slot in ``targets_mask``.

    With all other weights shared, pi(.|s, z_new) = pi(.|s, z*) (or Q) right after the copy.
    """
    trunk = params["trunk"]
    rows = jnp.where(targets_mask[:, None], trunk["skill"][source][None, :], trunk["skill"])
    return {**params, "trunk": {**trunk, "skill": rows}}
