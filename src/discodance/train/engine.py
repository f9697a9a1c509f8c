"""The compiled side of training: everything that runs per environment step.

A *chunk* is ``lax.scan`` over episodes; an episode is ``lax.scan`` over its T steps, each
step acting, stepping the environment, writing the replay and (every ``update_every``
steps) running one update. Seeds are a ``vmap`` axis of every function here. Between
chunks the host checks the growth rule and, where it holds, calls ``grow``: a guide search
in a separate environment instance, the frozen guide copy and new skills initialised from
the guide. The skill set has a fixed capacity, so nothing recompiles as it grows.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from discodance.agents.sac import AgentState, act, copy_skill_rows, init_agent, update
from discodance.errors import ConfigError
from discodance.methods import build_objective
from discodance.skills import skillset as sk
from discodance.skills.guide_selection import select_guide
from discodance.train import replay as rb
from discodance.train.config import Config


class WalkQueue(NamedTuple):
    """Random-walk arrival states of the efficient variant (Appendix B), newest last."""

    points: jax.Array   # (Q, d)
    skill: jax.Array    # (Q,) int32
    valid: jax.Array    # (Q,) bool
    next: jax.Array     # () int32


class TrainState(NamedTuple):
    agent: AgentState
    skills: sk.SkillSet
    replay: rb.Replay
    queue: WalkQueue
    key: jax.Array
    env_steps: jax.Array   # () int32, all steps spent: training, guide search, random walks
    updates: jax.Array     # () int32
    episodes: jax.Array    # () int32 training episodes
    tree: object = None    # UPSIDE's skill tree (train/upside.py); None otherwise


def _select(flag, new, old):
    return jax.tree.map(lambda n, o: jnp.where(flag, n, o), new, old)


class Engine:
    """Builds the jitted, seed-vmapped functions of one run from its config and environment."""

    tagged = False  # whether replay rows carry a per-transition flag (UPSIDE)

    def __init__(self, cfg: Config, env):
        self.cfg, self.env = cfg, env
        self.T = env.episode_length
        self.R = int(round(cfg.walk_fraction * self.T))
        self.capacity = cfg.max_skills
        self.obs_dim, self.action_dim = env.obs_dim, env.action_dim
        self.r = env.action_range
        if cfg.update_every > self.T:
            raise ConfigError(f"update_every={cfg.update_every} exceeds the episode length {self.T}: no update "
                              f"would ever run; lower update_every")
        self.episodes_per_chunk = max(1, math.ceil(cfg.check_every / self.T))
        self.warmup_episodes = math.ceil(cfg.seed_steps / self.T)
        self.disc_dim = int(env.position(jnp.zeros(env.obs_dim)).shape[-1])
        self.objective = build_objective(cfg, self.disc_dim, self.capacity, env.position)
        self.discrete = self.objective.discrete
        # discrete skills index the skill set's slots; continuous skills are vectors in R^d
        self.skill_dim = 1 if self.discrete else self.objective.skill_dim
        self.skill_rows = self.capacity if self.discrete else self.skill_dim

        # Every function takes and returns pytrees with a leading seed axis.
        self.init = self._over_seeds(self._init)
        self.warmup = self._over_seeds(lambda s: self._episodes(s, self.warmup_episodes, random_actions=True,
                                                                learn=False)[0], donate=True)
        self.chunk = self._over_seeds(lambda s: self._episodes(s, self.episodes_per_chunk, random_actions=False,
                                                               learn=True), donate=True)
        self.needs_growth = self._over_seeds(self._needs_growth)
        self.grow = self._over_seeds(self._grow, donate=True)
        self.evaluate = self._over_seeds(self._evaluate)

    def _over_seeds(self, fn, donate: bool = False):
        """jit(vmap(fn)) over the seed axis. With one seed, the axis is dropped inside the
        compiled function instead: XLA's CPU matmuls are much faster unbatched."""
        if self.cfg.seeds > 1:
            mapped = jax.vmap(fn)
        else:
            def mapped(*args):
                out = fn(*jax.tree.map(lambda x: x[0], args))
                return jax.tree.map(lambda x: x[None], out)
        return jax.jit(mapped, donate_argnums=0 if donate else ())

    # ------------------------------------------------------------------ state
    def _init(self, key) -> TrainState:
        cfg = self.cfg
        k_agent, key = jax.random.split(key)
        agent = init_agent(k_agent, self.obs_dim, self.action_dim, self.objective, self.skill_rows,
                           cfg.hidden_dim, cfg.lr, successor_features=0 if self.discrete else self.skill_dim)
        queue = WalkQueue(points=jnp.zeros((cfg.walk_queue, self.disc_dim), jnp.float32),
                          skill=jnp.zeros((cfg.walk_queue,), jnp.int32),
                          valid=jnp.zeros((cfg.walk_queue,), bool), next=jnp.zeros((), jnp.int32))
        zero = jnp.zeros((), jnp.int32)
        return TrainState(agent=agent, skills=sk.init_skillset(self.capacity, cfg.skills, cfg.fifo_length),
                          replay=rb.init_replay(cfg.replay_size, self.obs_dim, self.action_dim, self.skill_dim,
                                                self.tagged),
                          queue=queue, key=key, env_steps=zero, updates=zero, episodes=zero)

    # ------------------------------------------------------------------ training episodes
    def _update(self, agent, skills, replay, key):
        k_batch, k_update = jax.random.split(key)
        batch = rb.sample(replay, k_batch, self.cfg.batch_size, self.obs_dim, self.action_dim, self.discrete,
                          self.tagged)
        return update(agent, skills, batch, k_update, self.cfg, self.r, self.objective)

    def _segment(self, env_state, agent, replay, skills, z, n_steps, keys, live, random_actions: bool, learn: bool,
                 directed: int | None = None):
        """``n_steps`` environment steps with skill z, writing the replay, one update every
        ``update_every`` steps. With ``directed`` set, steps from there on take uniform random
        actions and are tagged 1 in the replay (UPSIDE's diffusing part).

        Returns the environment state, agent, replay, summed update metrics and update count.
        """
        cfg, env = self.cfg, self.env
        k_steps, k_rest = keys
        metric_zeros = jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), jax.eval_shape(
            self._update, agent, skills, replay, k_rest)[1])

        def env_step(env_state, agent, replay, t, k):
            obs = env_state.obs
            k_act, k_random = jax.random.split(k) if directed is not None else (k, k)
            random = jax.random.uniform(k_random, (self.action_dim,), minval=-self.r, maxval=self.r)
            if random_actions:
                a = random
            else:
                a = act(agent.actor, obs, z, k_act, self.r)
                if directed is not None:
                    a = jnp.where(t >= directed, random, a)
            env_state = env.step(env_state, a)
            tag = None if directed is None else (t >= directed)
            return env_state, rb.insert(replay, obs, a, env_state.obs, z, keep=live, tag=tag)

        def block(carry, xs):
            """``update_every`` environment steps, then one update."""
            env_state, agent, replay, sums = carry
            b, k = xs
            keys = jax.random.split(k, cfg.update_every + 1)
            for i in range(cfg.update_every):
                env_state, replay = env_step(env_state, agent, replay, b * cfg.update_every + i, keys[i])
            if learn:
                agent, m = self._update(agent, skills, replay, keys[-1])
                sums = jax.tree.map(jnp.add, sums, m)
            return (env_state, agent, replay, sums), None

        n_blocks, n_rest = divmod(n_steps, cfg.update_every)
        carry = (env_state, agent, replay, metric_zeros)
        carry, _ = jax.lax.scan(block, carry, (jnp.arange(n_blocks), jax.random.split(k_steps, n_blocks)))
        env_state, agent, replay, sums = carry
        for i, k in enumerate(jax.random.split(k_rest, n_rest)):  # when update_every does not divide n_steps
            env_state, replay = env_step(env_state, agent, replay, n_blocks * cfg.update_every + i, k)
        return env_state, agent, replay, sums, (n_blocks if learn else 0)

    def _episode(self, state: TrainState, random_actions: bool, learn: bool):
        cfg = self.cfg
        live = state.env_steps < cfg.steps
        key, k_reset, k_skill, k_steps, k_rest, k_walk = jax.random.split(state.key, 6)
        z = self._sample_skill(k_skill, state.skills)
        env_state, agent, replay, sums, n_updates = self._segment(
            self.env.reset(k_reset), state.agent, state.replay, state.skills, z, self.T, (k_steps, k_rest), live,
            random_actions, learn)

        skills, steps, queue = state.skills, self.T, state.queue
        if hasattr(self.objective, "accuracy"):  # the skill set tracks each skill's q(z|s_T)
            q_final = self.objective.accuracy(agent.objective, env_state.obs, z, state.skills)
            skills = sk.record_episode(state.skills, z, q_final)
        if cfg.efficient_walk:
            qualifies = q_final >= cfg.epsilon
            points = self._random_walk(env_state, k_walk)
            queue = _push(queue, points, z, qualifies)
            steps = steps + self.R * qualifies.astype(jnp.int32)

        # A seed past its budget keeps its state (its replay writes were already skipped).
        learned = (agent, skills, queue, state.env_steps + steps, state.updates + n_updates, state.episodes + 1)
        before = (state.agent, state.skills, state.queue, state.env_steps, state.updates, state.episodes)
        agent, skills, queue, env_steps, updates, episodes = _select(live, learned, before)
        sums = jax.tree.map(lambda v: v * live, sums)
        return (state._replace(agent=agent, skills=skills, replay=replay, queue=queue, key=key, env_steps=env_steps,
                               updates=updates, episodes=episodes), (sums, n_updates * live))

    def _sample_skill(self, key, skills):
        """The episode's skill: a slot of the skill set, or a continuous skill vector."""
        if self.discrete:
            return sk.sample_skill(key, skills, self.cfg.priority, self.cfg.priority_floor)
        return self.objective.sample_skill(key)

    def _episodes(self, state: TrainState, n: int, random_actions: bool, learn: bool):
        def body(carry, _):
            st, sums, count = carry
            st, (m, c) = self._episode(st, random_actions, learn)
            return (st, jax.tree.map(jnp.add, sums, m), count + c), None

        _, (m0, _) = jax.eval_shape(lambda s: self._episode(s, random_actions, learn), state)
        zeros = jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), m0)
        (state, sums, count), _ = jax.lax.scan(body, (state, zeros, jnp.zeros((), jnp.int32)), None, length=n)
        metrics = jax.tree.map(lambda v: v / jnp.maximum(count, 1), sums)
        return state, {**metrics, **self._skill_metrics(state)}

    def _skill_metrics(self, state: TrainState) -> dict:
        skills = state.skills
        acc = sk.skill_accuracy(skills)
        return {"env_steps": state.env_steps, "updates": state.updates, "n_skills": skills.n_active,
                "unconverged": sk.unconverged(skills, self.cfg.epsilon).sum(),
                "skill_accuracy": jnp.where(skills.active, acc, 0).sum() / skills.n_active,
                "guide": jnp.where(skills.has_guide, skills.guide, -1), "growths": skills.growths}

    # ------------------------------------------------------------------ growth and guide
    def _needs_growth(self, state: TrainState):
        if not self.cfg.grow:
            return jnp.asarray(False)
        live = state.env_steps < self.cfg.steps
        return live & (sk.should_grow(state.skills, self.cfg.epsilon, self.cfg.growth_threshold)
                       | self._stalled(state))

    def _stalled(self, state: TrainState):
        cfg = self.cfg
        return sk.growth_stalled(state.skills, cfg.epsilon, cfg.growth_threshold, state.env_steps, cfg.stall_steps)

    def _grow(self, state: TrainState, need, key):
        """Choose a guide, freeze a copy of the policy, add rho skills initialised from it."""
        cfg = self.cfg
        agent = state.agent
        if cfg.guide:
            guide, cost = self._choose_guide(state, key)
            skills, new = sk.add_skills(state.skills, cfg.growth_threshold, guide, state.env_steps, self._stalled(state))
        else:  # a growing skill set without guidance (the paper's curriculum baseline, App. E.4)
            guide, cost = jnp.asarray(-1, jnp.int32), jnp.asarray(0, jnp.int32)
            skills, new = sk.add_skills(state.skills, cfg.growth_threshold, state.skills.guide, state.env_steps)
            skills = skills._replace(has_guide=state.skills.has_guide)
        actor, critic, target = agent.actor, agent.critic, agent.target_critic
        if cfg.guide and cfg.new_skill_init == "guide":
            actor, critic, target = (copy_skill_rows(p, guide, new) for p in (actor, critic, target))
        grown = state._replace(
            agent=agent._replace(actor=actor, critic=critic, target_critic=target, guide_actor=agent.actor),
            skills=skills, env_steps=state.env_steps + cost)
        fields = ("agent", "skills", "env_steps")
        picked = _select(need, tuple(getattr(grown, f) for f in fields), tuple(getattr(state, f) for f in fields))
        return state._replace(**dict(zip(fields, picked))), {"guide": guide, "search_steps": cost * need}

    def _choose_guide(self, state: TrainState, key):
        """Eq. 3 over random-walk arrival states; returns (guide skill, env steps spent)."""
        cfg = self.cfg
        density = dict(density=cfg.density, knn_k=cfg.knn_k, kde_bandwidth=cfg.kde_bandwidth or None,
                       cell_size=cfg.cell_size)

        def search():
            points, skill_of, valid = self._guide_search_points(state, key)
            cost = state.skills.n_active * cfg.walk_repeats * (self.T + self.R)
            return select_guide(points, skill_of, valid, **density)[0], cost

        if not cfg.efficient_walk:
            return search()
        q = state.queue
        from_queue = select_guide(q.points, q.skill, q.valid, **density)[0]
        enough = q.valid.sum() > cfg.knn_k
        guide, cost = search()  # fallback when the queue is (nearly) empty
        return jnp.where(enough, from_queue, guide), jnp.where(enough, 0, cost)

    def _guide_search_points(self, state: TrainState, key):
        """M rollouts of every skill slot to T, then R uniform random steps (Section 3.1),
        in a fresh environment instance. With R = 0, the terminal states."""
        cfg = self.cfg
        skill_of = jnp.repeat(jnp.arange(self.capacity), cfg.walk_repeats)
        k_roll, k_walk = jax.random.split(key)
        _, final = self._rollouts(state.agent.actor, skill_of, k_roll, deterministic=False)
        if self.R > 0:
            points = jax.vmap(self._random_walk)(final, jax.random.split(k_walk, skill_of.shape[0]))
        else:
            points = self.env.position(final.obs)[:, None, :]
        n_per = points.shape[1]
        skill_of = jnp.repeat(skill_of, n_per)
        points = points.reshape(-1, points.shape[-1])
        return points, skill_of, state.skills.active[skill_of]

    def _random_walk(self, env_state, key):
        """R uniform random steps from ``env_state``; the R arrival positions (R, d)."""
        def step(es, k):
            a = jax.random.uniform(k, (self.action_dim,), minval=-self.r, maxval=self.r)
            es = self.env.step(es, a)
            return es, self.env.position(es.obs)

        _, points = jax.lax.scan(step, env_state, jax.random.split(key, max(self.R, 1)))
        return points[: self.R] if self.R > 0 else points

    # ------------------------------------------------------------------ rollouts and evaluation
    def _rollouts(self, actor, skill_of, key, deterministic: bool):
        """One episode per entry of ``skill_of`` from fresh resets: positions (N, T+1, d)
        and the final environment states."""
        env = self.env
        k_reset, k_steps = jax.random.split(key)
        states = jax.vmap(env.reset)(jax.random.split(k_reset, skill_of.shape[0]))

        def step(es, k):
            keys = jax.random.split(k, skill_of.shape[0])
            a = jax.vmap(lambda o, z, kk: act(actor, o, z, kk, self.r, deterministic))(es.obs, skill_of, keys)
            es = jax.vmap(env.step)(es, a)
            return es, env.position(es.obs)

        final, path = jax.lax.scan(step, states, jax.random.split(k_steps, self.T))
        positions = jnp.concatenate([env.position(states.obs)[None], path], 0)
        return jnp.swapaxes(positions, 0, 1), final

    def _evaluate(self, state: TrainState, key):
        """``eval_episodes`` rollouts of every skill slot: positions (K, E, T+1, d). With
        continuous skills, K skills sampled afresh (the same K for every evaluation)."""
        if self.discrete:
            skill_of = jnp.repeat(jnp.arange(self.capacity), self.cfg.eval_episodes)
        else:
            skills = jax.vmap(self.objective.sample_skill)(jax.random.split(jax.random.PRNGKey(0), self.capacity))
            skill_of = jnp.repeat(skills, self.cfg.eval_episodes, axis=0)
        positions, _ = self._rollouts(state.agent.actor, skill_of, key, self.cfg.eval_deterministic)
        return positions.reshape(self.capacity, self.cfg.eval_episodes, self.T + 1, -1)


def _push(queue: WalkQueue, points, skill, keep) -> WalkQueue:
    """Append points (R, d) of ``skill`` to the FIFO queue if ``keep``."""
    n, cap = points.shape[0], queue.points.shape[0]
    idx = (queue.next + jnp.arange(n)) % cap
    return WalkQueue(points=queue.points.at[idx].set(jnp.where(keep, points, queue.points[idx])),
                     skill=queue.skill.at[idx].set(jnp.where(keep, skill, queue.skill[idx])),
                     valid=queue.valid.at[idx].set(queue.valid[idx] | keep),
                     next=jnp.where(keep, (queue.next + n) % cap, queue.next))


def make_engine(cfg: Config, env) -> Engine:
    """The engine for ``cfg.method``: UPSIDE grows a tree, every other method a skill set."""
    if cfg.method == "upside":
        from discodance.train.upside import UpsideEngine
        return UpsideEngine(cfg, env)
    return Engine(cfg, env)
