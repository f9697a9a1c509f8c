"""The compiled side of training: everything that runs per environment step.

``make_engine(cfg, env)`` returns pure functions (``Engine``), each jit-compiled and vmapped
over the seeds. A *chunk* is ``lax.scan`` over episodes; an episode is ``lax.scan`` over its
steps, each step acting, stepping the environment, writing the replay and (every
``update_every`` steps) running one update (``training/update.py``). Between chunks the host
checks the growth rule and, where it holds, calls ``grow``: a guide search in a separate
environment instance, the frozen guide copy and new skills initialised from the guide. The
skill set has a fixed capacity, so nothing recompiles as it grows.

What an episode, a growth and an evaluation are is the *loop* (``SkillSetLoop`` here, for
every method with a skill set; a method may bring its own, as UPSIDE brings its tree,
``methods/upside.py``). A loop builds on ``Pieces``: the run's static parts and the steps
every loop shares (acting, a segment of steps with updates, rollouts, random walks).
Environments stepped on the host run inside the same program (``envs/host.py``).
"""

from __future__ import annotations

import functools
import math
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp

from discodance import methods
from discodance.agents import sac
from discodance.core.errors import ConfigError
from discodance.core.types import ACTIONS, REWARD, TERMINAL, select, step_or_hold
from discodance.methods.guidance import growth_rule
from discodance.objectives import guide as gd
from discodance.objectives.task import TaskReward
from discodance.skills import skillset as sk
from discodance.training import replay as rb
from discodance.training.update import update


class TrainState(NamedTuple):
    agent: sac.AgentState
    objective: dict               # the skill objective's networks and optimiser state
    guide: gd.GuideState | None   # the frozen guide policy and the walk queue (guided methods)
    skills: sk.SkillSet
    replay: rb.Replay
    method_state: object          # a method's own loop state (UPSIDE's tree); None otherwise
    key: jax.Array
    env_steps: jax.Array   # () int32, all steps spent: training, guide search, random walks
    updates: jax.Array     # () int32
    episodes: jax.Array    # () int32 training episodes
    budget: jax.Array      # () int32: the env-step budget; data, so raising it recompiles nothing


class Pieces:
    """The static parts of one run's training program and the steps every loop shares.
    Built once from the config and the environment; holds no state."""

    def __init__(self, cfg, env, method):
        self.cfg, self.env, self.method = cfg, env, method
        self.T = env.episode_length
        self.capacity = cfg.max_skills
        self.obs_dim, self.action_dim, self.r = env.obs_dim, env.action_dim, env.action_range
        self.disc_dim = int(env.position(jnp.zeros(env.obs_dim)).shape[-1])
        self.objective = method.objective(cfg, self.disc_dim, self.capacity, env.position)
        if cfg.task:  # finetuning: the task's reward (the method's objective shapes the skills only)
            self.objective = TaskReward(self.objective)
        self.discrete = self.objective.discrete
        # discrete skills index the skill set's slots; continuous skills are vectors in R^d
        self.skill_dim = 1 if self.discrete else self.objective.skill_dim
        self.skill_rows = self.capacity if self.discrete else self.skill_dim
        # a critic of successor features psi(s, a, w), Q = psi^T w, where the objective asks for one (APS)
        self.successor_features = not self.discrete and self.objective.successor_features
        # the method's guidance (growth, guide search, the guide reward), or None
        self.guidance = method.guidance(self)
        self.sac = sac.SacSettings(lr=cfg.lr, discount=cfg.discount, tau=cfg.tau, entropy_coef=cfg.entropy_coef,
                                   action_range=self.r,
                                   target_entropy=cfg.target_entropy * self.action_dim if cfg.entropy_tuning else None)
        # an environment that can end episodes early marks terminal transitions in the replay
        self.terminates = bool(env.can_terminate)
        self.extra = ((REWARD,) if cfg.task else tuple(method.replay_columns)) + \
            ((TERMINAL,) if self.terminates else ())
        # one update, jitted so that every program that updates traces it once (XLA inlines it)
        self._update = jax.jit(functools.partial(update, objective=self.objective,
                                                 bonus=self.guidance.bonus if self.guidance else None,
                                                 settings=self.sac))

    # ------------------------------------------------------------------ state
    def init_state(self, key) -> TrainState:
        cfg = self.cfg
        k_agent, key = jax.random.split(key)
        k_actor, k_critic, k_objective = jax.random.split(k_agent, 3)
        agent = sac.init_agent(k_actor, k_critic, self.obs_dim, self.action_dim, self.skill_rows, cfg.hidden_dim,
                               cfg.lr, successor_features=self.skill_dim if self.successor_features else 0,
                               tuned_entropy_coef=cfg.entropy_coef if cfg.entropy_tuning else None)
        guide = self.guidance.init(agent.actor, self.disc_dim) if self.guidance else None
        zero = jnp.zeros((), jnp.int32)
        return TrainState(agent=agent, objective=self.objective.init(k_objective), guide=guide,
                          skills=sk.init_skillset(self.capacity, cfg.skills, cfg.fifo_length),
                          replay=rb.init_replay(cfg.replay_size, self.obs_dim, self.action_dim, self.skill_dim,
                                                self.extra),
                          method_state=None, key=key, env_steps=zero, updates=zero, episodes=zero, budget=zero)

    # ------------------------------------------------------------------ steps
    def learn(self, state: TrainState, agent, objective, replay, key, skills=None):
        """One update on a batch from ``replay``: (agent, objective state, metrics). ``skills``
        is the skill set as the objective sees it (default: the state's)."""
        k_batch, k_update = jax.random.split(key)
        batch = rb.sample(replay, k_batch, self.cfg.batch_size, self.obs_dim, self.action_dim, self.discrete,
                          self.extra)
        if self.objective.reference_size:  # more states for a density estimate (objectives/base.py)
            more = rb.sample(replay, jax.random.fold_in(k_batch, 1), self.objective.reference_size, self.obs_dim,
                             self.action_dim, self.discrete, self.extra)
            batch = batch._replace(extra={**batch.extra, "reference_obs": more.next_obs})
        return self._update(agent, objective, state.guide, state.skills if skills is None else skills, batch, k_update)

    def random_action(self, key):
        return jax.random.uniform(key, (self.action_dim,), minval=-self.r, maxval=self.r)

    def segment(self, state: TrainState, env_state, z, n_steps, keys, live, random_actions: bool, learn: bool,
                policy=None, marks=None, skills=None, n_live=None):
        """``n_steps`` environment steps with skill z from ``env_state``, writing the replay,
        one update every ``update_every`` steps. Each step's action is ``policy(agent, obs, z, t,
        key)`` (default: uniform random where ``random_actions``, else the SAC policy's sample);
        ``marks(t)`` gives the step's values of the method's own replay columns (a method with
        such columns passes it). ``skills``: as ``learn``. ``n_live`` (traced int): only the
        first n_live steps act, the rest hold the environment and write nothing (a segment of
        data-dependent length); the updates keep their pace of one per ``update_every`` steps.

        Returns the environment state, agent, objective state, replay, summed update metrics
        and update count.
        """
        cfg, env = self.cfg, self.env
        k_steps, k_rest = keys
        metric_zeros = jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), jax.eval_shape(
            self.learn, state, state.agent, state.objective, state.replay, k_rest, skills)[2])

        def skill_policy(agent, obs, z, t, k):
            return self.random_action(k) if random_actions else sac.act(agent.actor, obs, z, k, self.r)

        def env_step(env_state, agent, replay, t, k):
            obs = env_state.obs
            a = (policy or skill_policy)(agent, obs, z, t, k)
            keep = live
            if n_live is None:
                before, env_state = env_state, env.step(env_state, a)
            else:
                keep = live & (t < n_live)
                before, env_state = env_state, step_or_hold(env, env_state, a, t < n_live)
            columns = {REWARD: env_state.reward, **(marks(t) if marks else {})}
            if self.terminates:  # the terminal transition is kept, the held steps after it are not
                keep = keep & ~before.ended
                columns[TERMINAL] = env_state.terminal
            extra = {name: columns[name] for name in self.extra}  # in the replay's column order
            return env_state, rb.insert(replay, obs, a, env_state.obs, z, keep=keep, extra=extra or None)

        def block(carry, xs):
            """``update_every`` environment steps, then one update."""
            env_state, agent, objective, replay, sums = carry
            b, k = xs
            keys = jax.random.split(k, cfg.update_every + 1)
            for i in range(cfg.update_every):
                env_state, replay = env_step(env_state, agent, replay, b * cfg.update_every + i, keys[i])
            if learn:
                agent, objective, m = self.learn(state, agent, objective, replay, keys[-1], skills)
                sums = jax.tree.map(jnp.add, sums, m)
            return (env_state, agent, objective, replay, sums), None

        n_blocks, n_rest = divmod(n_steps, cfg.update_every)
        carry = (env_state, state.agent, state.objective, state.replay, metric_zeros)
        carry, _ = jax.lax.scan(block, carry, (jnp.arange(n_blocks), jax.random.split(k_steps, n_blocks)))
        env_state, agent, objective, replay, sums = carry
        for i, k in enumerate(jax.random.split(k_rest, n_rest)):  # when update_every does not divide n_steps
            env_state, replay = env_step(env_state, agent, replay, n_blocks * cfg.update_every + i, k)
        return env_state, agent, objective, replay, sums, (n_blocks if learn else 0)

    def rollouts(self, actor, skill_of, key, deterministic: bool, used=None, policy=None):
        """One episode per entry of ``skill_of`` from fresh resets: positions (N, T+1, d),
        the final environment states and the task reward of every step (N, T) (0 in pretraining).
        ``used`` (N,) bool: the rollouts whose result counts; a host simulator does not step the
        others (they stay at their reset), a pure-JAX environment steps them all. ``policy``
        (t, obs, z, key) -> action replaces ``actor``'s where the acting policy changes within
        an episode (UPSIDE's ancestors)."""
        env = self.env
        k_reset, k_steps = jax.random.split(key)
        states = jax.vmap(env.reset)(jax.random.split(k_reset, skill_of.shape[0]))
        hold = used is not None and not env.pure_jax
        if policy is None:
            policy = lambda t, o, z, k: sac.act(actor, o, z, k, self.r, deterministic)  # noqa: E731

        def step(es, xs):
            t, k = xs
            keys = jax.random.split(k, skill_of.shape[0])
            a = jax.vmap(lambda o, z, kk: policy(t, o, z, kk))(es.obs, skill_of, keys)
            es = jax.vmap(env.step)(es, a, used) if hold else jax.vmap(env.step)(es, a)
            return es, (env.position(es.obs), es.reward)

        final, (path, rewards) = jax.lax.scan(step, states, (jnp.arange(self.T), jax.random.split(k_steps, self.T)))
        positions = jnp.concatenate([env.position(states.obs)[None], path], 0)
        return jnp.swapaxes(positions, 0, 1), final, rewards.T

    def eval_skills(self):
        """The skills every evaluation rolls out, ``eval_episodes`` times each: every slot, or
        with continuous skills K vectors sampled once (the same K at every evaluation)."""
        if self.discrete:
            return jnp.repeat(jnp.arange(self.capacity), self.cfg.eval_episodes)
        skills = jax.vmap(self.objective.sample_skill)(jax.random.split(jax.random.PRNGKey(0), self.capacity))
        return jnp.repeat(skills, self.cfg.eval_episodes, axis=0)


class SkillSetLoop:
    """Episodes, growth and evaluation of a method with a skill set (every method but UPSIDE).
    Growth is the method's ``guidance`` (``methods/guidance.py``) where it has one: its hooks
    run after each episode and between chunks."""

    def __init__(self, pieces: Pieces):
        self.p = pieces
        self.guidance = pieces.guidance
        self.segment_length = pieces.T

    def init(self, key) -> TrainState:
        return self.p.init_state(key)

    def episode(self, state: TrainState, random_actions: bool, learn: bool):
        p = self.p
        live = state.env_steps < state.budget
        key, k_reset, k_skill, k_steps, k_rest, k_walk = jax.random.split(state.key, 6)
        z = self._sample_skill(k_skill, state)
        env_state, agent, objective, replay, sums, n_updates = p.segment(
            state, p.env.reset(k_reset), z, p.T, (k_steps, k_rest), live, random_actions, learn)

        skills, steps, guide = state.skills, p.T, state.guide
        if p.objective.tracks_accuracy:  # the skill set tracks each skill's q(z|s_T)
            q_final = p.objective.accuracy(objective, env_state.obs, z, state.skills)
            skills = sk.record_episode(state.skills, z, q_final)
            if self.guidance is not None:
                guide, walked = self.guidance.after_episode(guide, env_state, z, q_final, k_walk)
                steps = steps + walked

        # A seed past its budget keeps its state (its replay writes were already skipped).
        learned = (agent, objective, skills, guide, state.env_steps + steps, state.updates + n_updates,
                   state.episodes + 1)
        before = (state.agent, state.objective, state.skills, state.guide, state.env_steps, state.updates,
                  state.episodes)
        agent, objective, skills, guide, env_steps, updates, episodes = select(live, learned, before)
        sums = jax.tree.map(lambda v: v * live, sums)
        return (state._replace(agent=agent, objective=objective, skills=skills, guide=guide, replay=replay, key=key,
                               env_steps=env_steps, updates=updates, episodes=episodes), (sums, n_updates * live))

    def _sample_skill(self, key, state: TrainState):
        """The episode's skill: a slot of the skill set, or a continuous skill vector."""
        if self.p.discrete:
            return sk.sample_skill(key, state.skills, self.p.cfg.priority, self.p.cfg.priority_floor)
        return self.p.objective.sample_skill(key)

    # ------------------------------------------------------------------ growth
    def needs_growth(self, state: TrainState):
        return self.guidance.needs_growth(state) if self.guidance else jnp.asarray(False)

    def grow(self, state: TrainState, need, key, search: bool = True):
        """The guidance's growth; a skill set without guidance stays as it is."""
        if self.guidance:
            return self.guidance.grow(state, need, key, search)
        return state, {"guide": jnp.asarray(-1, jnp.int32), "search_steps": jnp.zeros((), jnp.int32)}

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, state: TrainState, key, deterministic: bool):
        """``eval_episodes`` rollouts of every skill, with sampled actions or (``deterministic``)
        the policy's mean: positions (K, E, T+1, d)."""
        p = self.p
        skill_of = p.eval_skills()
        used = state.skills.active[skill_of] if p.discrete else None  # (continuous skills: every rollout)
        positions, _, _ = p.rollouts(state.agent.actor, skill_of, key, deterministic, used=used)
        return positions.reshape(p.capacity, p.cfg.eval_episodes, p.T + 1, -1)


class TaskLoop(SkillSetLoop):
    """Finetuning on a task's reward (docs/finetuning.md): one skill throughout, the one chosen
    (a slot, the skill set's one active slot; or a continuous skill vector, kept in the state's
    ``method_state``), and an evaluation is that skill's returns."""

    def init(self, key) -> TrainState:
        state = self.p.init_state(key)
        return state if self.p.discrete else state._replace(method_state=jnp.zeros(self.p.skill_dim, jnp.float32))

    def finetuned_skill(self, state: TrainState):
        return jnp.argmax(state.skills.active) if self.p.discrete else state.method_state

    def _sample_skill(self, key, state: TrainState):
        return self.finetuned_skill(state)

    def evaluate(self, state: TrainState, key, deterministic: bool):
        """``eval_episodes`` rollouts of the finetuned skill: positions (E, T+1, d), returns (E,)."""
        skill = self.finetuned_skill(state)
        skill_of = jnp.broadcast_to(skill, (self.p.cfg.eval_episodes,) + skill.shape)
        positions, _, rewards = self.p.rollouts(state.agent.actor, skill_of, key, deterministic)
        return {"positions": positions, "returns": rewards.sum(-1)}

    def skill_returns(self, state: TrainState, key):
        """Discrete skills: each slot's mean task return over ``select_episodes`` policy-mean
        rollouts (K,)."""
        p = self.p
        skill_of = jnp.repeat(jnp.arange(p.capacity), p.cfg.select_episodes)
        _, _, rewards = p.rollouts(state.agent.actor, skill_of, key, deterministic=True)
        return rewards.sum(-1).reshape(p.capacity, p.cfg.select_episodes).mean(-1)

    def prior_rollouts(self, state: TrainState, key):
        """Continuous skills: the positions (N, T+1, d) and rewards (N, T) of episodes of skills
        from the prior, enough for URLB's 4,096 transitions, whose regression infers the task's
        skill (APS, METRA)."""
        p = self.p
        k_skills, k_roll = jax.random.split(key)
        n = -(-REGRESSION_STEPS // p.T)
        skill_of = jax.vmap(p.objective.sample_skill)(jax.random.split(k_skills, n))
        positions, _, rewards = p.rollouts(state.agent.actor, skill_of, k_roll, deterministic=False)
        return positions, rewards


# Transitions behind continuous skills' least-squares task inference (URLB's num_init_steps for APS).
REGRESSION_STEPS = 4096


class Engine(NamedTuple):
    """The compiled functions of one run; each takes and returns pytrees with a leading seed axis."""

    init: Callable          # (keys, budgets) -> TrainState
    warmup: Callable        # (state) -> state: the uniform-random seed steps, no updates
    chunk: Callable         # (state) -> (state, metrics): check_every training steps
    needs_growth: Callable  # (state) -> (seeds,) bool
    grow: Callable          # (state, need, keys) -> (state, {"guide", "search_steps"})
    evaluate: Callable      # (state, keys) -> evaluation positions (seeds, K, E, L, d)
    learn: Callable         # (state of one seed, key) -> one update, unjitted (bench counts its FLOPs)
    skill_returns: Callable | None  # finetuning, discrete skills: (state, keys) -> each slot's task return (seeds, K)
    prior_rollouts: Callable | None  # finetuning, continuous skills: (state, keys) -> positions, rewards
    pieces: Pieces
    loop: object
    warmup_episodes: int
    episodes_per_chunk: int


def evaluation(over_seeds, loop, env) -> Callable:
    """The evaluation under every protocol: one compiled program, or one per protocol run in
    turn for a host-stepped environment (a Gymnasium environment must see one batch of
    rollouts at a time, and XLA may interleave two independent ones)."""
    if env.pure_jax:
        return over_seeds(lambda s, k: {name: loop.evaluate(s, k, mean) for name, mean in ACTIONS.items()})
    each = {name: over_seeds(lambda s, k, mean=mean: loop.evaluate(s, k, mean)) for name, mean in ACTIONS.items()}
    return lambda s, k: {name: fn(s, k) for name, fn in each.items()}


def make_engine(cfg, env) -> Engine:
    """The training program of ``cfg`` on ``env``: the method's loop (its own, or the skill
    set's), its chunks and evaluation, compiled over the seeds."""
    method = methods.get(cfg.method)
    pieces = Pieces(cfg, env, method)
    if cfg.task:
        loop = method.make_task_loop(pieces) or TaskLoop(pieces)
    else:
        loop = method.make_loop(pieces) or SkillSetLoop(pieces)
    length = loop.segment_length
    if cfg.update_every > length:
        raise ConfigError(f"update_every={cfg.update_every} exceeds the episode length {length}: no update would "
                          f"ever run; lower update_every")
    episodes_per_chunk = max(1, math.ceil(cfg.check_every / length))
    warmup_episodes = math.ceil(cfg.seed_steps / length)

    def episodes(state, n: int, random_actions: bool, learn: bool):
        def body(carry, _):
            st, sums, count = carry
            st, (m, c) = loop.episode(st, random_actions, learn)
            return (st, jax.tree.map(jnp.add, sums, m), count + c), None

        _, (m0, _) = jax.eval_shape(lambda s: loop.episode(s, random_actions, learn), state)
        zeros = jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), m0)
        (state, sums, count), _ = jax.lax.scan(body, (state, zeros, jnp.zeros((), jnp.int32)), None, length=n)
        metrics = jax.tree.map(lambda v: v / jnp.maximum(count, 1), sums)
        return state, {**metrics, **skill_metrics(state)}

    def skill_metrics(state: TrainState) -> dict:
        skills = state.skills
        acc = sk.skill_accuracy(skills)
        return {"env_steps": state.env_steps, "updates": state.updates, "n_skills": skills.n_active,
                "unconverged": sk.growth_count(skills, growth_rule(cfg)),
                "skill_accuracy": jnp.where(skills.active, acc, 0).sum() / skills.n_active,
                "guide": jnp.where(skills.has_guide, skills.guide, -1), "growths": skills.growths}

    def over_seeds(fn, donate: bool = False):
        """jit(vmap(fn)) over the seed axis. With one seed, the axis is dropped inside the
        compiled function instead: XLA's CPU matmuls are much faster unbatched."""
        if cfg.seeds > 1:
            mapped = jax.vmap(fn)
        else:
            def mapped(*args):
                out = fn(*jax.tree.map(lambda x: x[0], args))
                return jax.tree.map(lambda x: x[None], out)
        return jax.jit(mapped, donate_argnums=0 if donate else ())

    return Engine(
        init=over_seeds(lambda key, budget: loop.init(key)._replace(budget=budget)),
        warmup=over_seeds(lambda s: episodes(s, warmup_episodes, random_actions=True, learn=False)[0], donate=True),
        chunk=over_seeds(lambda s: episodes(s, episodes_per_chunk, random_actions=False, learn=True), donate=True),
        needs_growth=over_seeds(loop.needs_growth),
        grow=(pieces.guidance.compiled_grow(over_seeds, loop.grow) if pieces.guidance
              else over_seeds(loop.grow, donate=True)),
        evaluate=evaluation(over_seeds, loop, env),
        learn=lambda s, k: pieces.learn(s, s.agent, s.objective, s.replay, k),
        skill_returns=over_seeds(loop.skill_returns) if cfg.task and pieces.discrete else None,
        prior_rollouts=over_seeds(loop.prior_rollouts) if cfg.task and not pieces.discrete else None,
        pieces=pieces, loop=loop, warmup_episodes=warmup_episodes, episodes_per_chunk=episodes_per_chunk)
