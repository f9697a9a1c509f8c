"""UPSIDE (Kamienny et al., ICLR 2022), as the DISCO-DANCE paper describes and runs it
(Section 4.1, Appendix D.2, D.3, F): a tree of skills, each a *directed* part of T policy
steps from its parent's end state followed by a *diffusing* part of H uniform random steps.

* Executing a node runs its ancestors' directed parts in order, then its own (Appendix F).
* The discriminator tells a node from its siblings on diffusing-part states; the policy is
  rewarded there (``objectives/upside.py``).
* The tree grows one parent at a time. The parent gets N_start children. Every
  ``upside.phase`` steps: while every child is discriminable (accuracy >= eta) a child is
  added, up to N_max; once one is not, the least discriminable child is removed (phase after
  phase, adding no more). A parent's children are final when all meet eta and no child can
  be added; they are frozen (a copy of the policy is kept for each), the replay starts afresh
  for the next group, and the leaf with the highest accuracy becomes the next parent.

The tree's rules are pure functions (``choose_parent``, ``tree_step``, ``path_to_node``),
unit-tested in ``tests/test_upside.py``; ``UpsideLoop`` runs them in the training program.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp

from discodance.agents.sac import act
from discodance.core.types import select, step_or_hold
from discodance.methods.base import Method, require
from discodance.objectives.upside import DIFFUSING, Upside
from discodance.skills import skillset as sk

ADD, REMOVE, FINALISE, WAIT = 0, 1, 2, 3  # the decisions of tree_step


@dataclass
class Settings:
    T: int = 5
    """Steps of a node's directed part (paper: 5 on the 2D mazes)."""
    H: int = 5
    """Uniform random steps of a node's diffusing part (paper: 5 on the 2D mazes)."""
    eta: float = 0.5
    """The discriminability every child must reach."""
    n_start: int = 2
    """Children a parent starts with, N_start."""
    n_max: int = 8
    """Children a parent can have, N_max."""
    phase: int = 50_000
    """Env steps of training between two decisions on the children (not in the papers)."""
    max_depth: int = 20
    """The deepest a node may lie (bounds the length of an evaluation trajectory)."""
    eval_horizon: str = "episode"
    """How a node is evaluated: 'episode', its execution (ancestors' directed parts, its own,
    its diffusing part) cut to the environment's episode length from a fresh reset, as every
    other method's skill is (docs/coverage.md); 'execution', the whole execution, however long."""


EVAL_HORIZONS = ("episode", "execution")


class Tree(NamedTuple):
    frozen: jax.Array        # (K,) bool: final nodes, never trained again
    depth: jax.Array         # (K,) int32: 1 for children of the start
    parent: jax.Array        # (K,) int32: each node's parent; -1: the start
    actors: dict             # frozen copy of the policy per node (K, ...)
    init_rows: dict          # each slot's initial skill rows (actor, critic), to start new nodes fresh
    group_parent: jax.Array  # () int32: the node whose children are being trained; -1: the start
    last_change: jax.Array   # () int32: env step at which the training group last changed
    pruning: jax.Array       # () bool: a child was removed; the group only shrinks from now on
    finished: jax.Array      # () bool: no room to grow further


# ---------------------------------------------------------------------------------- the tree's rules

def training_group(skills: sk.SkillSet, tree: Tree):
    """The nodes being trained: the children of ``tree.group_parent``, siblings of each other."""
    return skills.active & ~tree.frozen


def group_view(skills: sk.SkillSet, tree: Tree) -> sk.SkillSet:
    """The skill set as the discriminator sees it: the training group alone."""
    group = training_group(skills, tree)
    return skills._replace(active=group, n_active=group.sum().astype(jnp.int32))


def has_children(skills: sk.SkillSet, tree: Tree):
    """(K,) bool: the nodes with an active child."""
    return jax.vmap(lambda j: (skills.active & (tree.parent == j)).any())(jnp.arange(skills.active.shape[0]))


def leaves(skills: sk.SkillSet, tree: Tree):
    """Final nodes without active children."""
    return skills.active & tree.frozen & ~has_children(skills, tree)


def choose_parent(skills: sk.SkillSet, tree: Tree, max_depth: int):
    """The leaf with the highest discriminator accuracy (as the DISCO-DANCE paper describes
    UPSIDE's choice), among leaves shallower than ``max_depth``; -2 if there is none."""
    candidates = leaves(skills, tree) & (tree.depth < max_depth)
    acc = jnp.where(candidates, sk.skill_accuracy(skills), -jnp.inf)
    return jnp.where(candidates.any(), jnp.argmax(acc), -2).astype(jnp.int32)


def tree_step(skills: sk.SkillSet, tree: Tree, eta: float, n_max: int):
    """The decision after a phase of training (UPSIDE's grow-then-prune loop): while every
    child is discriminable, ADD one more (up to n_max); once one is not, REMOVE the least
    discriminable child, phase after phase, and no child is added again; FINALISE when all
    children are discriminable and none can be added. Returns (decision, child to remove)."""
    group = training_group(skills, tree)
    acc = sk.skill_accuracy(skills)
    all_ok = jnp.all(jnp.where(group, acc >= eta, True))
    room = (~skills.active & ~tree.frozen).any()
    can_add = (group.sum() < n_max) & room & ~tree.pruning
    worst = jnp.argmin(jnp.where(group, acc, jnp.inf)).astype(jnp.int32)
    decision = jnp.where(all_ok, jnp.where(can_add, ADD, FINALISE), jnp.where(group.sum() > 1, REMOVE, FINALISE))
    return decision, worst


def add_children(skills: sk.SkillSet, tree: Tree, parent, n: int):
    """Put ``n`` new nodes (fewer if slots run out) under ``parent`` in the first free slots."""
    free = ~skills.active & ~tree.frozen
    rank = jnp.cumsum(free) - 1
    new = free & (rank < n)
    new = new & (parent >= -1)  # -2: no parent to expand
    depth_below = jnp.where(parent >= 0, tree.depth[jnp.maximum(parent, 0)], 0) + 1
    skills = skills._replace(active=skills.active | new, n_active=(skills.active | new).sum().astype(jnp.int32),
                             accuracy_fifo=jnp.where(new[:, None], 0.0, skills.accuracy_fifo),
                             fifo_next=jnp.where(new, 0, skills.fifo_next), growths=skills.growths + 1)
    tree = tree._replace(depth=jnp.where(new, depth_below, tree.depth), parent=jnp.where(new, parent, tree.parent))
    return skills, tree, new


def path_to_node(tree: Tree, node, max_depth: int):
    """The ancestors of ``node`` from the start down to its parent, (max_depth,) padded with
    -1 at the end; and the number of ancestors."""
    def up(carry, _):
        current, ancestors = carry
        parent = jnp.where(current >= 0, tree.parent[jnp.maximum(current, 0)], -1)
        return (parent, ancestors), parent

    _, chain = jax.lax.scan(up, (node, 0), None, length=max_depth)  # parent, grandparent, ... then -1s
    n = (chain >= 0).sum()
    order = n - 1 - jnp.arange(max_depth)  # the start's child first
    path = jnp.where(order >= 0, chain[jnp.clip(order, 0, max_depth - 1)], -1)
    return path.astype(jnp.int32), n


def first_steps(padded, n_ancestors, T: int, max_depth: int, horizon: int):
    """The first ``horizon`` steps of an execution laid out as [start, ``max_depth`` ancestor
    slots of T steps (the first ``n_ancestors`` used), the node's own part]: (horizon + 1, d),
    the unused slots skipped, held at the execution's last position if it is shorter."""
    used = 1 + n_ancestors * T
    t = jnp.arange(horizon + 1)
    source = jnp.where(t < used, t, t + (max_depth - n_ancestors) * T)
    return padded[jnp.minimum(source, padded.shape[0] - 1)]


def _fresh_rows(params: dict, init_rows, new) -> dict:
    """Give the slots in ``new`` their initial skill rows back (a fresh policy for new nodes)."""
    trunk = params["trunk"]
    return {**params, "trunk": {**trunk, "skill": jnp.where(new[:, None], init_rows, trunk["skill"])}}


# ---------------------------------------------------------------------------------- the loop

class UpsideLoop:
    """Training, growth and evaluation of an UPSIDE skill tree, on the engine's ``Pieces``."""

    def __init__(self, pieces):
        self.p = pieces
        self.s = pieces.cfg.own
        self.directed, self.max_depth = self.s.T, self.s.max_depth
        self.segment_length = self.s.T + self.s.H  # a node's own part: what the replay and updates see

    def init(self, key):
        p, capacity = self.p, self.p.capacity
        state = p.init_state(key)
        skills = state.skills._replace(active=jnp.zeros(capacity, bool), n_active=jnp.int32(0))
        actor, critic = state.agent.actor, state.agent.critic
        tree = Tree(frozen=jnp.zeros(capacity, bool), depth=jnp.zeros(capacity, jnp.int32),
                    parent=jnp.full((capacity,), -1, jnp.int32),
                    actors=jax.tree.map(lambda q: jnp.broadcast_to(q, (capacity,) + q.shape), actor),
                    init_rows={"actor": actor["trunk"]["skill"], "critic": critic["trunk"]["skill"]},
                    group_parent=jnp.int32(-1), last_change=jnp.int32(0), pruning=jnp.asarray(False),
                    finished=jnp.asarray(False))
        skills, tree, _ = add_children(skills, tree, jnp.int32(-1), self.s.n_start)
        return state._replace(skills=skills, method_state=tree)

    # ------------------------------------------------------------------ episodes
    def _node_actor(self, state, agent, node):
        """The policy that executes ``node``: its frozen copy, or the live actor while trained."""
        tree = state.method_state
        frozen = jax.tree.map(lambda q: q[node], tree.actors)
        return jax.tree.map(lambda f, a: jnp.where(tree.frozen[node], f, a), frozen, agent.actor)

    def _ancestor_part(self, state, ancestor, env_state, key, deterministic: bool = False):
        """One ancestor's directed part with its frozen policy (a no-op for ancestor -1); the
        policy's mean action where ``deterministic``."""
        env, r = self.p.env, self.p.r
        actor = jax.tree.map(lambda q: q[jnp.maximum(ancestor, 0)], state.method_state.actors)

        def step(es, k):
            es = step_or_hold(env, es, act(actor, es.obs, jnp.maximum(ancestor, 0), k, r, deterministic), ancestor >= 0)
            return es, env.position(es.obs)

        return jax.lax.scan(step, env_state, jax.random.split(key, self.directed))

    def _run_ancestors(self, state, env_state, node, key, slots: int | None = None):
        """Execute ``node``'s ancestors' directed parts in order; returns the state at the
        node's start and the number of ancestors (a loop as long as the path). ``slots``: the
        most ancestors ``node`` can have (default ``max_depth``), the loop's length on a host
        simulator."""
        path, n = path_to_node(state.method_state, node, self.max_depth)
        keys = jax.random.split(key, self.max_depth)
        if not self.p.env.pure_jax:  # every depth, absent ancestors held: no host simulator steps and goes back
            slots = slots or self.max_depth
            env_state, _ = jax.lax.scan(lambda es, xs: (self._ancestor_part(state, xs[0], es, xs[1])[0], None),
                                        env_state, (path[:slots], keys[:slots]))
            return env_state, n
        env_state = jax.lax.fori_loop(
            0, n, lambda i, es: self._ancestor_part(state, path[i], es, keys[i])[0], env_state)
        return env_state, n

    def _directed_then_diffusing(self, random_actions: bool):
        """A node's own part as the replay gets it: its policy for the directed steps, uniform
        random actions for the diffusing ones (all random while ``random_actions``)."""
        p = self.p

        def policy(agent, obs, z, t, k):
            k_act, k_random = jax.random.split(k)
            random = p.random_action(k_random)
            if random_actions:
                return random
            return jnp.where(t >= self.directed, random, act(agent.actor, obs, z, k_act, p.r))
        return policy

    def _diffusing(self, t):
        """The replay's mark of a diffusing step, which UPSIDE's discriminator reads."""
        return {DIFFUSING: t >= self.directed}

    def episode(self, state, random_actions: bool, learn: bool):
        p = self.p
        live = state.env_steps < state.budget
        key, k_reset, k_node, k_path, k_steps, k_rest = jax.random.split(state.key, 6)
        view = group_view(state.skills, state.method_state)
        node = jax.random.categorical(k_node, jnp.where(view.active, 0.0, -jnp.inf)).astype(jnp.int32)
        env_state, n_ancestors = self._run_ancestors(state, p.env.reset(k_reset), node, k_path)
        env_state, agent, objective, replay, sums, n_updates = p.segment(
            state, env_state, node, self.segment_length, (k_steps, k_rest), live, random_actions, learn,
            policy=self._directed_then_diffusing(random_actions), marks=self._diffusing, skills=view)
        q_final = p.objective.accuracy(objective, env_state.obs, node, view)
        skills = sk.record_episode(state.skills, node, q_final)
        steps = n_ancestors * self.directed + self.segment_length
        learned = (agent, objective, skills, state.env_steps + steps, state.updates + n_updates, state.episodes + 1)
        before = (state.agent, state.objective, state.skills, state.env_steps, state.updates, state.episodes)
        agent, objective, skills, env_steps, updates, episodes = select(live, learned, before)
        sums = jax.tree.map(lambda v: v * live, sums)
        return state._replace(agent=agent, objective=objective, skills=skills, replay=replay, key=key,
                              env_steps=env_steps, updates=updates, episodes=episodes), (sums, n_updates * live)

    # ------------------------------------------------------------------ growing the tree
    def needs_growth(self, state):
        tree = state.method_state
        live = state.env_steps < state.budget
        return live & ~tree.finished & (state.env_steps - tree.last_change >= self.s.phase)

    def grow(self, state, need, key):
        s, skills, tree, agent = self.s, state.skills, state.method_state, state.agent
        decision, worst = tree_step(skills, tree, s.eta, s.n_max)
        # ADD: one more child under the group's parent
        added_skills, added_tree, new = add_children(skills, tree, tree.group_parent, 1)
        # REMOVE: the least discriminable child
        removed = skills._replace(active=skills.active.at[worst].set(False), n_active=skills.n_active - 1)
        # FINALISE: freeze the group, expand the best leaf
        group = training_group(skills, tree)
        frozen_tree = tree._replace(frozen=tree.frozen | group, actors=jax.tree.map(
            lambda f, a: jnp.where(group.reshape((-1,) + (1,) * a.ndim), a[None], f), tree.actors, agent.actor))
        parent = choose_parent(skills, frozen_tree, self.max_depth)
        grown_skills, grown_tree, grown_new = add_children(skills, frozen_tree._replace(group_parent=parent),
                                                           parent, s.n_start)
        finished = (parent < 0) | ~grown_new.any()
        grown_tree = grown_tree._replace(finished=finished, pruning=jnp.asarray(False))

        def pick(*options):
            return jax.tree.map(lambda a, r, f: jnp.where(decision == ADD, a, jnp.where(decision == REMOVE, r, f)),
                                *options)

        skills = pick(added_skills, removed, grown_skills)
        tree = pick(added_tree, tree._replace(pruning=jnp.asarray(True)), grown_tree)
        new = jnp.where(decision == ADD, new, jnp.where(decision == FINALISE, grown_new, False))
        agent = agent._replace(actor=_fresh_rows(agent.actor, tree.init_rows["actor"], new),
                               critic=_fresh_rows(agent.critic, tree.init_rows["critic"], new),
                               target_critic=_fresh_rows(agent.target_critic, tree.init_rows["critic"], new))
        tree = tree._replace(last_change=state.env_steps)
        # a new group trains on its own transitions only: the replay starts afresh
        finalised = decision == FINALISE
        replay = state.replay._replace(next=jnp.where(finalised, 0, state.replay.next),
                                       size=jnp.where(finalised, 0, state.replay.size))
        expanded = jnp.where(decision == FINALISE, parent, tree.group_parent)
        grown = (agent, skills, tree, replay)
        agent, skills, tree, replay = select(need, grown, (state.agent, state.skills, state.method_state, state.replay))
        return (state._replace(agent=agent, skills=skills, method_state=tree, replay=replay),
                {"guide": expanded, "search_steps": 0 * need})

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, state, key, deterministic: bool):
        """``eval_episodes`` executions of every node (actions sampled, or the policies' means
        where ``deterministic``): ancestors, own directed part, diffusing
        part. With ``eval_horizon="episode"`` each is cut to the episode length: positions
        (K, E, episode_length + 1, d), a node whose execution is shorter held at its end. With
        "execution": (K, E, max_depth * T + T + H + 1, d), a node with fewer ancestors staying
        put at its start for the unused ancestor steps."""
        p, env = self.p, self.p.env
        nodes = jnp.repeat(jnp.arange(p.capacity), p.cfg.eval_episodes)
        keys = jax.random.split(key, nodes.shape[0])

        def execute(node, k):
            k_reset, k_path, k_own = jax.random.split(k, 3)
            start = env.reset(k_reset)
            path, _ = path_to_node(state.method_state, node, self.max_depth)
            env_state, path_positions = jax.lax.scan(
                lambda es, xs: self._ancestor_part(state, xs[0], es, xs[1], deterministic), start,
                (path, jax.random.split(k_path, self.max_depth)))
            path_positions = path_positions.reshape(-1, path_positions.shape[-1])
            actor = self._node_actor(state, state.agent, node)

            def step(es, xs):
                t, kk = xs
                k_act, k_random = jax.random.split(kk)
                a = act(actor, es.obs, node, k_act, p.r, deterministic)
                a = jnp.where(t >= self.directed, p.random_action(k_random), a)
                es = env.step(es, a)
                return es, env.position(es.obs)

            _, own = jax.lax.scan(step, env_state, (jnp.arange(self.segment_length),
                                                    jax.random.split(k_own, self.segment_length)))
            first = env.position(start.obs)[None]
            padded = jnp.concatenate([first, path_positions, own], 0)
            if self.s.eval_horizon == "execution":
                return padded
            return first_steps(padded, (path >= 0).sum(), self.directed, self.max_depth, p.T)

        positions = jax.vmap(execute)(nodes, keys)
        return positions.reshape(p.capacity, p.cfg.eval_episodes, positions.shape[1], -1)


# ---------------------------------------------------------------------------------- finetuning

def task_leaves(skills: sk.SkillSet, tree: Tree, directed: int, episode_length: int):
    """The nodes a finetuning may choose (the paper, Appendix D.2: the best leaf): active nodes
    without active children (final leaves and the group in training when pretraining ended)
    whose ancestors' directed parts leave them at least one step of the episode."""
    return skills.active & ~has_children(skills, tree) & ((tree.depth - 1) * directed < episode_length)


class UpsideTaskLoop(UpsideLoop):
    """Finetuning one leaf of a pretrained tree on a task's reward (docs/finetuning.md). An
    episode is the environment's: the leaf's ancestors' directed parts with their frozen
    policies, then the leaf's policy for the rest of the episode, trained on the task reward
    alone (its transitions only in the replay); no diffusing part, no growth. Every step counts
    in the budget and in the episode's return."""

    def __init__(self, pieces):
        super().__init__(pieces)
        self.segment_length = pieces.T
        self.slots = min(self.max_depth, -(-pieces.T // self.directed))  # the most ancestors an episode holds

    def finetuned_skill(self, state):
        return jnp.argmax(state.skills.active).astype(jnp.int32)

    def episode(self, state, random_actions: bool, learn: bool):
        p = self.p
        live = state.env_steps < state.budget
        key, k_reset, k_path, k_steps, k_rest = jax.random.split(state.key, 5)
        leaf = self.finetuned_skill(state)
        env_state, n_ancestors = self._run_ancestors(state, p.env.reset(k_reset), leaf, k_path, self.slots)
        _, agent, objective, replay, sums, n_updates = p.segment(
            state, env_state, leaf, p.T, (k_steps, k_rest), live, random_actions, learn,
            n_live=p.T - n_ancestors * self.directed)
        learned = (agent, objective, state.env_steps + p.T, state.updates + n_updates, state.episodes + 1)
        before = (state.agent, state.objective, state.env_steps, state.updates, state.episodes)
        agent, objective, env_steps, updates, episodes = select(live, learned, before)
        sums = jax.tree.map(lambda v: v * live, sums)
        return state._replace(agent=agent, objective=objective, replay=replay, key=key, env_steps=env_steps,
                              updates=updates, episodes=episodes), (sums, n_updates * live)

    def needs_growth(self, state):
        return jnp.asarray(False)

    def grow(self, state, need, key):
        return state, {"guide": jnp.int32(-1), "search_steps": jnp.int32(0)}

    def _policy(self, state, own_actor, deterministic: bool):
        """(t, obs, node, key) -> action at step t of ``node``'s episode: its ancestors' frozen
        policies in turn, then ``own_actor(node)``."""
        tree = state.method_state
        # every node's path, once per batch of rollouts rather than at every step
        paths, counts = jax.vmap(lambda j: path_to_node(tree, j, self.max_depth))(jnp.arange(self.p.capacity))

        def policy(t, obs, node, key):
            path, n = paths[node], counts[node]
            ancestor = t < n * self.directed
            acting = jnp.where(ancestor, path[jnp.minimum(t // self.directed, self.max_depth - 1)], node)
            frozen = jax.tree.map(lambda q: q[jnp.maximum(acting, 0)], tree.actors)
            actor = jax.tree.map(lambda f, a: jnp.where(ancestor, f, a), frozen, own_actor(node))
            return act(actor, obs, acting, key, self.p.r, deterministic)

        return policy

    def evaluate(self, state, key, deterministic: bool):
        """``eval_episodes`` episodes of the finetuned leaf: positions (E, T+1, d), returns (E,)."""
        p = self.p
        skill_of = jnp.full((p.cfg.eval_episodes,), self.finetuned_skill(state))
        policy = self._policy(state, lambda node: state.agent.actor, deterministic)
        positions, _, rewards = p.rollouts(None, skill_of, key, deterministic, policy=policy)
        return {"positions": positions, "returns": rewards.sum(-1)}

    def skill_returns(self, state, key):
        """Each node's mean task return over ``select_episodes`` policy-mean episodes, its own
        policy its frozen copy (or the live actor for the group in training); -inf for a node
        that is not a leaf ``task_leaves`` allows (K,)."""
        p = self.p
        candidates = task_leaves(state.skills, state.method_state, self.directed, p.T)
        skill_of = jnp.repeat(jnp.arange(p.capacity), p.cfg.select_episodes)
        policy = self._policy(state, lambda node: self._node_actor(state, state.agent, node), True)
        _, _, rewards = p.rollouts(None, skill_of, key, True, used=candidates[skill_of], policy=policy)
        returns = rewards.sum(-1).reshape(p.capacity, p.cfg.select_episodes).mean(-1)
        return jnp.where(candidates, returns, -jnp.inf)


class UpsideMethod(Method):
    name = "upside"
    summary = ("a tree of directed skills", "a discriminator among siblings, on the diffusing part", "none",
               "tree growth")
    objective_type = Upside
    Settings = Settings
    replay_columns = (DIFFUSING,)
    one_policy_per_skill = False

    def preset(self, level):
        # a tree of up to 100 nodes (the skills setting is unused); T = H = 50 on Ant, 125 on DMC (App. D.3)
        own = {"ant": {"upside": {"T": 50, "H": 50}}, "dmc": {"upside": {"T": 125, "H": 125}}}.get(level, {})
        return {"skills": 2, "max_skills": 100, "guide.reward": False, "guide.grow": False, "priority": "uniform", **own}

    def validate(self, cfg):
        s = cfg.own
        require(not (cfg.guide.reward or cfg.guide.grow),
                "upside grows its own tree: guidance and skill-set growth do not apply (set guide.reward=false guide.grow=false)")
        super().validate(cfg)
        require(0 < s.eta < 1, f"upside.eta must lie in (0, 1), got {s.eta}")
        require(s.n_start <= s.n_max <= cfg.max_skills,
                f"upside needs 1 <= upside.n_start <= upside.n_max <= max_skills, got {s.n_start}, {s.n_max}, "
                f"{cfg.max_skills}")
        require(s.eval_horizon in EVAL_HORIZONS,
                f"upside.eval_horizon={s.eval_horizon!r} is not one of {', '.join(EVAL_HORIZONS)}")
        require(cfg.update_every <= s.T + s.H,
                f"update_every={cfg.update_every} exceeds a node's {s.T + s.H} own steps (upside.T + upside.H): "
                f"no update would ever run; lower update_every")

    def objective(self, cfg, feature_dim, capacity, features):
        return Upside(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)

    def guidance(self, pieces):
        return None  # (its own loop grows what it grows)

    def make_loop(self, pieces):
        return UpsideLoop(pieces)

    def make_task_loop(self, pieces):
        return UpsideTaskLoop(pieces)

    def finetune_start(self, state, pretrained):
        # the pretrained tree (ancestors' frozen policies) and which nodes it holds
        return state._replace(method_state=pretrained.method_state, skills=pretrained.skills)

    def finetune_skill(self, state, chosen):
        tree, seeds, node = state.method_state, jnp.arange(len(chosen)), jnp.asarray(chosen)
        own = jax.tree.map(lambda q: q[seeds, node], tree.actors)
        frozen = tree.frozen[seeds, node]
        actor = jax.tree.map(lambda f, a: jnp.where(frozen.reshape((-1,) + (1,) * (a.ndim - 1)), f, a),
                             own, state.agent.actor)
        return state._replace(agent=state.agent._replace(actor=actor))

    protocol_settings = ("eval_horizon",)

    def eval_horizon(self, cfg):
        return cfg.own.eval_horizon

    def figure_hints(self, cfg, pieces=None):
        if cfg.own.eval_horizon == "episode":  # what coverage counts: each execution's first T steps
            return ("(each node's execution, cut to the episode length)", {})
        # each node's own part, its directed part's end dotted
        return ("(each node's own part; dots end its directed part)",
                {"start": cfg.own.max_depth * cfg.own.T, "node_ends": cfg.own.T})


METHOD = UpsideMethod()
