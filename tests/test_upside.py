"""UPSIDE's tree: growth, pruning, the choice of parent, and the order of execution."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from discodance.skills import skillset as sk
from discodance.methods.upside import (ADD, FINALISE, REMOVE, Tree, add_children, choose_parent, first_steps, leaves,
                                     path_to_node, tree_step)

K = 10


def empty_tree():
    skills = sk.init_skillset(K, 0, fifo_length=1)
    tree = Tree(frozen=jnp.zeros(K, bool), depth=jnp.zeros(K, jnp.int32), parent=jnp.full(K, -1, jnp.int32),
                actors={}, init_rows={},
                group_parent=jnp.int32(-1), last_change=jnp.int32(0), pruning=jnp.asarray(False),
                finished=jnp.asarray(False))
    return skills, tree


def with_accuracy(skills, values):
    fifo = skills.accuracy_fifo.at[: len(values), 0].set(jnp.asarray(values, jnp.float32))
    return skills._replace(accuracy_fifo=fifo)


def test_children_of_the_start_and_below():
    skills, tree = empty_tree()
    skills, tree, new = add_children(skills, tree, jnp.int32(-1), 2)
    np.testing.assert_array_equal(np.nonzero(new)[0], [0, 1])
    assert list(tree.parent[:2]) == [-1, -1] and list(tree.depth[:2]) == [1, 1]
    skills, tree, new = add_children(skills, tree, jnp.int32(1), 3)
    np.testing.assert_array_equal(np.nonzero(new)[0], [2, 3, 4])
    assert list(tree.parent[2:5]) == [1, 1, 1] and list(tree.depth[2:5]) == [2, 2, 2]
    assert int(skills.n_active) == 5


def test_growth_then_pruning_then_finalising():
    skills, tree = empty_tree()
    skills, tree, _ = add_children(skills, tree, jnp.int32(-1), 2)
    # every child discriminable and fewer than N_max: add one
    decision, _ = tree_step(with_accuracy(skills, [0.9, 0.8]), tree, eta=0.5, n_max=3)
    assert int(decision) == ADD
    skills, tree, _ = add_children(skills, tree, jnp.int32(-1), 1)
    # at N_max and all discriminable: final
    assert int(tree_step(with_accuracy(skills, [0.9, 0.8, 0.7]), tree, 0.5, 3)[0]) == FINALISE
    # one child below eta: remove the least discriminable one
    decision, worst = tree_step(with_accuracy(skills, [0.9, 0.3, 0.4]), tree, 0.5, 3)
    assert int(decision) == REMOVE and int(worst) == 1
    # once pruning, no more children are added: all discriminable -> final
    pruned = with_accuracy(skills._replace(active=skills.active.at[1].set(False)), [0.9, 0.0, 0.8])
    assert int(tree_step(pruned, tree._replace(pruning=jnp.asarray(True)), 0.5, 3)[0]) == FINALISE


def test_parent_is_the_most_discriminable_leaf():
    skills, tree = empty_tree()
    skills, tree, _ = add_children(skills, tree, jnp.int32(-1), 3)
    tree = tree._replace(frozen=skills.active)
    skills = with_accuracy(skills, [0.6, 0.95, 0.7])
    assert int(choose_parent(skills, tree, max_depth=5)) == 1
    # node 1 gets children: it is no longer a leaf, the next best is node 2
    skills, tree, _ = add_children(skills, tree, jnp.int32(1), 2)
    np.testing.assert_array_equal(np.nonzero(leaves(skills, tree))[0], [0, 2])
    assert int(choose_parent(skills, tree, max_depth=5)) == 2
    # too deep: no candidate
    assert int(choose_parent(skills, tree._replace(depth=jnp.full(K, 5)), max_depth=5)) == -2


def test_a_leaf_is_executed_after_its_ancestors_in_order():
    skills, tree = empty_tree()
    skills, tree, _ = add_children(skills, tree, jnp.int32(-1), 2)   # 0, 1
    skills, tree, _ = add_children(skills, tree, jnp.int32(1), 2)    # 2, 3 under 1
    skills, tree, _ = add_children(skills, tree, jnp.int32(3), 1)    # 4 under 3
    path, n = path_to_node(tree, jnp.int32(4), max_depth=6)
    assert int(n) == 2 and list(path) == [1, 3, -1, -1, -1, -1]  # run 1, then 3, then 4 itself
    path, n = path_to_node(tree, jnp.int32(0), max_depth=6)
    assert int(n) == 0 and list(path) == [-1] * 6


@pytest.mark.slow
def test_upside_engine_grows_prunes_and_freezes():
    from conftest import RUN
    from test_methods import SKILLS

    from discodance.presets import resolve
    from discodance.training.engine import make_engine
    from discodance.training.trainer import make_env

    # the upside smoke run's settings (test_methods.py), whose compiled programs it shares
    cfg = resolve("maze/w", "upside", {**RUN, **SKILLS["upside"]})
    engine = make_engine(cfg, make_env(cfg))
    state = engine.warmup(engine.init(jax.random.PRNGKey(0)[None], jnp.array([cfg.steps], jnp.int32)))
    assert int(state.skills.n_active[0]) == 2 and int(state.method_state.group_parent[0]) == -1
    seen = set()
    for i in range(12):
        state, _ = engine.chunk(state)
        if i == 0:  # replay rows carry the diffusing flag: 5 directed steps (0), then 5 diffusing (1)
            tags = np.asarray(state.replay.data[0, :20, -1])
            np.testing.assert_array_equal(tags, [0] * 5 + [1] * 5 + [0] * 5 + [1] * 5)
        if bool(engine.needs_growth(state)[0]):
            before = jax.tree.map(lambda x: np.asarray(x[0]), (state.skills, state.method_state))
            state, info = engine.grow(state, jnp.array([True]), jax.random.PRNGKey(1)[None])
            skills, tree = jax.tree.map(lambda x: np.asarray(x[0]), (state.skills, state.method_state))
            grew = skills.active.sum() - before[0].active.sum()
            seen.add({1: "add", -1: "remove"}.get(int(grew), "finalise"))
            if tree.frozen.sum() > before[1].frozen.sum():  # finalised: the group's policies are kept
                group = tree.frozen & ~before[1].frozen
                actor = jax.tree.map(lambda x: np.array(x[0]), state.agent.actor)
                frozen = jax.tree.map(lambda f: f[group][0], tree.actors)
                # the copy equals the policy at finalisation (the new children's rows were reset since)
                new = skills.active & ~tree.frozen
                actor["trunk"]["skill"][new] = frozen["trunk"]["skill"][new]
                assert all(jax.tree.leaves(jax.tree.map(np.array_equal, frozen, actor)))
                assert int(state.replay.size[0]) == 0  # the next group trains on its own data
                parent = int(tree.group_parent)  # the new group hangs under the chosen leaf
                assert tree.frozen[parent] and (tree.parent[new] == parent).all()
                assert (tree.depth[new] == tree.depth[parent] + 1).all()
    assert "add" in seen or "remove" in seen
    evaluated = engine.evaluate(state, jax.random.PRNGKey(2)[None])
    assert set(evaluated) == {"sampled", "policy-mean"}
    for positions in evaluated.values():  # the one protocol: every execution cut to the episode length
        assert positions.shape[-2] == engine.pieces.T + 1 == 31  # maze/w


def test_an_execution_is_cut_to_the_episode_length_skipping_unused_ancestor_slots():
    # max_depth 3 slots of T = 2 steps; a node with 1 ancestor; its own part 2 + 2 steps.
    # layout: [start | slot 1 (used) | slot 2, slot 3 (unused: held at slot 1's end) | own part]
    T, max_depth = 2, 3
    start, slot1, unused, own = [0.0], [1.0, 2.0], [2.0] * 4, [3.0, 4.0, 5.0, 6.0]
    padded = jnp.asarray(start + slot1 + unused + own)[:, None]
    cut = np.asarray(first_steps(padded, 1, T, max_depth, horizon=4))[:, 0]
    np.testing.assert_array_equal(cut, [0, 1, 2, 3, 4])   # the diffusing part (5, 6) lies past T = 4
    longer = np.asarray(first_steps(padded, 1, T, max_depth, horizon=8))[:, 0]
    np.testing.assert_array_equal(longer, [0, 1, 2, 3, 4, 5, 6, 6, 6])  # shorter than T: held at its end
    root = jnp.asarray([0.0] + [0.0] * 6 + [3.0, 4.0, 5.0, 6.0])[:, None]  # a child of the start
    np.testing.assert_array_equal(np.asarray(first_steps(root, 0, T, max_depth, horizon=3))[:, 0], [0, 3, 4, 5])
    deep = jnp.asarray([0.0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10])[:, None]  # 3 ancestors: no padding
    np.testing.assert_array_equal(np.asarray(first_steps(deep, 3, T, max_depth, horizon=5))[:, 0], [0, 1, 2, 3, 4, 5])
