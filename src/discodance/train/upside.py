"""UPSIDE (Kamienny et al., ICLR 2022), as the DISCO-DANCE paper describes and runs it
(Section 4.1, Appendix D.2, D.3, F): a tree of skills, each a *directed* part of T policy
steps from its parent's end state followed by a *diffusing* part of H uniform random steps.

* Executing a node runs its ancestors' directed parts in order, then its own (Appendix F).
* The discriminator tells a node from its siblings on diffusing-part states; the policy is
  rewarded there (``agents/objectives.py: Upside``).
* The tree grows one parent at a time. The parent gets N_start children. Every
  ``upside_phase`` steps: while every child is discriminable (accuracy >= eta) a child is
  added, up to N_max; once one is not, the least discriminable child is removed (phase after
  phase, adding no more). A parent's children are final when all meet eta and no child can
  be added; they are frozen (a copy of the policy is kept for each), the replay starts afresh
  for the next group, and the leaf with the highest accuracy becomes the next parent.

The tree's rules are pure functions (``choose_parent``, ``tree_step``, ``path_to_node``),
unit-tested in ``tests/test_upside.py``.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from discodance.agents.sac import act
from discodance.skills import skillset as sk
from discodance.train.engine import Engine, TrainState, _select

ADD, REMOVE, FINALISE, WAIT = 0, 1, 2, 3  # the decisions of tree_step


class Tree(NamedTuple):
    frozen: jax.Array        # (K,) bool: final nodes, never trained again
    depth: jax.Array         # (K,) int32: 1 for children of the start
    actors: dict             # frozen copy of the policy per node (K, ...)
    init_rows: dict          # each slot's initial skill rows (actor, critic), to start new nodes fresh
    group_parent: jax.Array  # () int32: the node whose children are being trained; -1: the start
    last_change: jax.Array   # () int32: env step at which the training group last changed
    pruning: jax.Array       # () bool: a child was removed; the group only shrinks from now on
    finished: jax.Array      # () bool: no room to grow further


# ---------------------------------------------------------------------------------- the tree's rules

def training_group(skills: sk.SkillSet, tree: Tree):
    return skills.active & ~tree.frozen


def leaves(skills: sk.SkillSet, tree: Tree):
    """Final nodes without active children."""
    has_child = jax.vmap(lambda j: (skills.active & (skills.parent == j)).any())(jnp.arange(skills.active.shape[0]))
    return skills.active & tree.frozen & ~has_child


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
                             parent=jnp.where(new, parent, skills.parent),
                             accuracy_fifo=jnp.where(new[:, None], 0.0, skills.accuracy_fifo),
                             fifo_next=jnp.where(new, 0, skills.fifo_next), growths=skills.growths + 1)
    return skills, tree._replace(depth=jnp.where(new, depth_below, tree.depth)), new


def path_to_node(skills: sk.SkillSet, node, max_depth: int):
    """The ancestors of ``node`` from the start down to its parent, (max_depth,) padded with
    -1 at the end; and the number of ancestors."""
    def up(carry, _):
        current, ancestors = carry
        parent = jnp.where(current >= 0, skills.parent[jnp.maximum(current, 0)], -1)
        return (parent, ancestors), parent

    _, chain = jax.lax.scan(up, (node, 0), None, length=max_depth)  # parent, grandparent, ... then -1s
    n = (chain >= 0).sum()
    order = n - 1 - jnp.arange(max_depth)  # the start's child first
    path = jnp.where(order >= 0, chain[jnp.clip(order, 0, max_depth - 1)], -1)
    return path.astype(jnp.int32), n


# ---------------------------------------------------------------------------------- the engine

class UpsideEngine(Engine):
    """Training, growth and evaluation of an UPSIDE skill tree (the rest as ``Engine``)."""

    tagged = True  # the replay marks diffusing-part transitions

    def __init__(self, cfg, env):
        self.directed, self.diffusing = cfg.upside_T, cfg.upside_H
        self.max_depth = cfg.upside_max_depth
        super().__init__(cfg, env)
        self.T = self.directed + self.diffusing  # a node's own part: what the replay and updates see
        self.warmup_episodes = -(-cfg.seed_steps // self.T)
        self.episodes_per_chunk = max(1, -(-cfg.check_every // self.T))

    def _init(self, key) -> TrainState:
        state = super()._init(key)
        cfg, capacity = self.cfg, self.capacity
        skills = state.skills._replace(active=jnp.zeros(capacity, bool), n_active=jnp.int32(0))
        actor, critic = state.agent.actor, state.agent.critic
        tree = Tree(frozen=jnp.zeros(capacity, bool), depth=jnp.zeros(capacity, jnp.int32),
                    actors=jax.tree.map(lambda p: jnp.broadcast_to(p, (capacity,) + p.shape), actor),
                    init_rows={"actor": actor["trunk"]["skill"], "critic": critic["trunk"]["skill"]},
                    group_parent=jnp.int32(-1), last_change=jnp.int32(0), pruning=jnp.asarray(False),
                    finished=jnp.asarray(False))
        skills, tree, _ = add_children(skills, tree, jnp.int32(-1), cfg.upside_n_start)
        return state._replace(skills=skills, tree=tree)

    # ------------------------------------------------------------------ episodes
    def _node_actor(self, state: TrainState, agent, node):
        """The policy that executes ``node``: its frozen copy, or the live actor while trained."""
        frozen = jax.tree.map(lambda p: p[node], state.tree.actors)
        return jax.tree.map(lambda f, a: jnp.where(state.tree.frozen[node], f, a), frozen, agent.actor)

    def _ancestor_part(self, state: TrainState, ancestor, env_state, key):
        """One ancestor's directed part with its frozen policy (a no-op for ancestor -1)."""
        actor = jax.tree.map(lambda p: p[jnp.maximum(ancestor, 0)], state.tree.actors)

        def step(es, k):
            moved = self.env.step(es, act(actor, es.obs, jnp.maximum(ancestor, 0), k, self.r))
            es = jax.tree.map(lambda n, o: jnp.where(ancestor >= 0, n, o), moved, es)
            return es, self.env.position(es.obs)

        return jax.lax.scan(step, env_state, jax.random.split(key, self.directed))

    def _run_ancestors(self, state: TrainState, env_state, node, key):
        """Execute ``node``'s ancestors' directed parts in order; returns the state at the
        node's start and the number of ancestors (a loop as long as the path)."""
        path, n = path_to_node(state.skills, node, self.max_depth)
        keys = jax.random.split(key, self.max_depth)
        env_state = jax.lax.fori_loop(
            0, n, lambda i, es: self._ancestor_part(state, path[i], es, keys[i])[0], env_state)
        return env_state, n

    def _episode(self, state: TrainState, random_actions: bool, learn: bool):
        cfg = self.cfg
        live = state.env_steps < cfg.steps
        key, k_reset, k_node, k_path, k_steps, k_rest = jax.random.split(state.key, 6)
        group = training_group(state.skills, state.tree)
        node = jax.random.categorical(k_node, jnp.where(group, 0.0, -jnp.inf)).astype(jnp.int32)
        env_state, n_ancestors = self._run_ancestors(state, self.env.reset(k_reset), node, k_path)
        env_state, agent, replay, sums, n_updates = self._segment(
            env_state, state.agent, state.replay, state.skills, node, self.T, (k_steps, k_rest), live,
            random_actions, learn, directed=self.directed)
        q_final = self.objective.accuracy(agent.objective, env_state.obs, node, state.skills)
        skills = sk.record_episode(state.skills, node, q_final)
        steps = n_ancestors * self.directed + self.T
        learned = (agent, skills, state.env_steps + steps, state.updates + n_updates, state.episodes + 1)
        before = (state.agent, state.skills, state.env_steps, state.updates, state.episodes)
        agent, skills, env_steps, updates, episodes = _select(live, learned, before)
        sums = jax.tree.map(lambda v: v * live, sums)
        return state._replace(agent=agent, skills=skills, replay=replay, key=key, env_steps=env_steps,
                              updates=updates, episodes=episodes), (sums, n_updates * live)

    # ------------------------------------------------------------------ growing the tree
    def _needs_growth(self, state: TrainState):
        live = state.env_steps < self.cfg.steps
        return live & ~state.tree.finished & (state.env_steps - state.tree.last_change >= self.cfg.upside_phase)

    def _grow(self, state: TrainState, need, key):
        cfg, skills, tree, agent = self.cfg, state.skills, state.tree, state.agent
        decision, worst = tree_step(skills, tree, cfg.upside_eta, cfg.upside_n_max)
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
                                                           parent, cfg.upside_n_start)
        finished = (parent < 0) | ~grown_new.any()
        grown_tree = grown_tree._replace(finished=finished, pruning=jnp.asarray(False))

        pick = lambda *options: jax.tree.map(lambda a, r, f: jnp.where(decision == ADD, a, jnp.where(
            decision == REMOVE, r, f)), *options)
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
        grown = state._replace(agent=agent, skills=skills, tree=tree, replay=replay)
        fields = ("agent", "skills", "tree", "replay")
        picked = _select(need, tuple(getattr(grown, f) for f in fields), tuple(getattr(state, f) for f in fields))
        expanded = jnp.where(decision == FINALISE, parent, tree.group_parent)
        return state._replace(**dict(zip(fields, picked))), {"guide": expanded, "search_steps": 0 * need}

    # ------------------------------------------------------------------ evaluation
    def _evaluate(self, state: TrainState, key):
        """``eval_episodes`` executions of every node: ancestors, own directed part, diffusing
        part. Positions (K, E, max_depth * T + T + H + 1, d); a node with fewer ancestors
        stays put at its start for the unused ancestor steps."""
        nodes = jnp.repeat(jnp.arange(self.capacity), self.cfg.eval_episodes)
        keys = jax.random.split(key, nodes.shape[0])

        def execute(node, k):
            k_reset, k_path, k_own = jax.random.split(k, 3)
            start = self.env.reset(k_reset)
            path, _ = path_to_node(state.skills, node, self.max_depth)
            env_state, path_positions = jax.lax.scan(
                lambda es, xs: self._ancestor_part(state, xs[0], es, xs[1]), start,
                (path, jax.random.split(k_path, self.max_depth)))
            path_positions = path_positions.reshape(-1, path_positions.shape[-1])
            actor = self._node_actor(state, state.agent, node)

            def step(es, xs):
                t, kk = xs
                k_act, k_random = jax.random.split(kk)
                a = act(actor, es.obs, node, k_act, self.r, self.cfg.eval_deterministic)
                a = jnp.where(t >= self.directed, jax.random.uniform(k_random, a.shape, minval=-self.r,
                                                                     maxval=self.r), a)
                es = self.env.step(es, a)
                return es, self.env.position(es.obs)

            _, own = jax.lax.scan(step, env_state, (jnp.arange(self.T), jax.random.split(k_own, self.T)))
            first = self.env.position(start.obs)[None]
            return jnp.concatenate([first, path_positions, own], 0)

        positions = jax.vmap(execute)(nodes, keys)
        return positions.reshape(self.capacity, self.cfg.eval_episodes, positions.shape[1], -1)


def _fresh_rows(params: dict, init_rows, new) -> dict:
    """Give the slots in ``new`` their initial skill rows back (a fresh policy for new nodes)."""
    trunk = params["trunk"]
    return {**params, "trunk": {**trunk, "skill": jnp.where(new[:, None], init_rows, trunk["skill"])}}
