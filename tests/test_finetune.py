"""Downstream finetuning (training/finetune.py, envs/geodesic.py): the goal task's distance field
worked by hand, the initialisation protocol, the skill selection, SCRATCH, and a finetuning run
end to end on an Ant maze."""

import json

import jax
import numpy as np
import pytest

from conftest import set_args
from discodance.agents import sac
from discodance.cli import main
from discodance.envs.geodesic import distance_field
from discodance.presets import resolve
from discodance.training.finetune import ENTROPY_COEF, finetune_config, only_skill, transplant

SQRT2 = np.sqrt(2.0)


def test_the_distance_field_goes_round_a_wall_by_hand():
    # a 4 x 2 m room, a wall x in [1.9, 2.1] from the floor up to y = 1.5; cells of 0.1 m.
    # From the goal's cell (centre (0.55, 0.55)) to the cell at (3.45, 0.55): up-right at 45
    # degrees to (1.55, 1.55), right along y = 1.55 to (2.45, 1.55) past the wall's top, down-right
    # at 45 degrees to (3.45, 0.55): 10 sqrt(2) + 9 + 10 sqrt(2) cells of 0.1 m.
    walls = [((2.0, 0.75), (0.1, 0.75))]
    field = distance_field(walls, ((0.0, 4.0), (0.0, 2.0)), goal=(0.55, 0.55), cell=0.1)
    assert field.at(np.array([0.55, 0.55])) == 0.0
    np.testing.assert_allclose(field.at(np.array([3.45, 0.55])), 0.1 * (20 * SQRT2 + 9), rtol=1e-9)
    np.testing.assert_allclose(field.at(np.array([1.05, 0.55])), 0.5, rtol=1e-9)  # straight, 5 cells
    assert np.isinf(field.at(np.array([2.0, 0.5])))  # inside the wall
    with pytest.raises(ValueError, match="in a wall"):
        distance_field(walls, ((0.0, 4.0), (0.0, 2.0)), goal=(2.0, 0.5), cell=0.1)


@pytest.mark.parametrize("maze,start_to_goal,farthest", [("u", 11.0, 12.4), ("pi", 13.9, 14.8)])
def test_the_ant_goals_distances_are_the_references(maze, start_to_goal, farthest):
    # shared/reference/antmazes.md section 6: start and goal centres, 0.05 m grid, no inflation
    from discodance.envs.ant import GOALS, MAZES
    spec = MAZES[maze]
    field = distance_field(spec.walls, spec.free, GOALS[maze])
    start = np.array([np.mean(spec.start[0]), np.mean(spec.start[1]) if maze == "pi" else 2.5])
    assert abs(field.at(start) - start_to_goal) < 0.15 and abs(field.farthest - farthest) < 0.15


def test_the_goal_reward_is_minus_the_normalised_distance():
    from discodance.envs.ant import AntMaze
    ant = AntMaze("u", "ant/u", goal=True)
    states = ant.reset(np.array([3], np.uint32))
    xy = states[:, ant._qpos][:, :2]
    np.testing.assert_allclose(ant.reward(states), -ant.goal_distance(xy) / ant.field.farthest, rtol=1e-6)
    assert -1.0 <= ant.reward(states)[0] < -0.8  # the start is nearly the farthest point from the goal


def test_initialisation_keeps_the_actor_and_the_critic_trunk_only():
    keys = jax.random.split(jax.random.PRNGKey(0), 4)
    fresh = sac.init_agent(keys[0], keys[1], 5, 2, 4, 16, 1e-3)
    pre = sac.init_agent(keys[2], keys[3], 5, 2, 4, 16, 1e-3)
    agent = transplant(fresh, pre, "trunk")
    same = lambda a, b: all(np.array_equal(x, y) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))  # noqa: E731
    assert same(agent.actor, pre.actor) and same(agent.critic["trunk"], pre.critic["trunk"])
    assert same(agent.critic["hidden"], fresh.critic["hidden"]) and same(agent.critic["out"], fresh.critic["out"])
    assert not same(agent.critic["hidden"], pre.critic["hidden"])
    assert same(agent.target_critic, agent.critic)
    assert same(agent.actor_opt, fresh.actor_opt)  # fresh Adam moments
    other = transplant(fresh, pre, "all-but-last")
    assert same(other.critic["hidden"], pre.critic["hidden"]) and same(other.critic["out"], fresh.critic["out"])


def test_finetuning_takes_its_own_entropy_coefficient_unless_set():
    for env, task, pretraining in (("ant/u", "goal", 0.6), ("dmc/cheetah_run", "cheetah_flip", 0.2)):
        pretrained = resolve(env, "disco-dance")
        assert pretrained.entropy_coef == pretraining
        cfg = finetune_config(pretrained, task, "pre")
        assert cfg.entropy_coef == ENTROPY_COEF == 0.01
        assert (cfg.hidden_dim, cfg.batch_size, cfg.lr) == (pretrained.hidden_dim, pretrained.batch_size, pretrained.lr)
        assert finetune_config(pretrained, task, "pre", overrides={"entropy_coef": pretraining}).entropy_coef == pretraining


def test_one_skill_is_left_active_per_seed():
    from discodance.skills.skillset import init_skillset
    skills = jax.tree.map(lambda x: np.stack([x, x]), init_skillset(6, 4, 5))
    one = only_skill(skills, np.array([3, 1]))
    assert one.active.tolist() == [[False, False, False, True, False, False], [False, True, False, False, False, False]]
    assert one.n_active.tolist() == [1, 1]


PRETRAIN = {"hidden_dim": 32, "batch_size": 32, "replay_size": 2000, "check_every": 500, "seed_steps": 200,
            "skills": 4, "max_skills": 4, "eval_episodes": 1, "eval_every": 1000, "checkpoint_every": 1000,
            "episode_length": 50}
FINETUNE = {"eval_every": 500, "eval_episodes": 2, "check_every": 500, "checkpoint_every": 500, "seed_steps": 100,
            "success_radius": 20.0}  # a radius the whole maze lies in: every evaluation succeeds


@pytest.mark.slow
def test_a_pretrained_ant_finetunes_to_the_goal_and_scratch_runs_beside_it(tmp_path, capsys):
    pre = tmp_path / "pre"
    assert main(["train", "--env", "ant/u", "--method", "diayn", "--seeds", "2", "--steps", "1000", "--out", str(pre),
                 "--no-progress", *set_args(PRETRAIN)]) == 0, capsys.readouterr().err
    for name, more in (("ft", []), ("scratch", ["--scratch"])):
        assert main(["finetune", "--from", str(pre), "--task", "goal", "--steps", "1000", "--out",
                     str(tmp_path / name), "--no-progress", *more, *set_args(FINETUNE)]) == 0, capsys.readouterr().err
    selection = json.loads((tmp_path / "ft" / "selection.json").read_text())
    returns = np.array(selection["returns"], float)
    assert returns.shape == (2, 4) and selection["chosen"] == returns.argmax(-1).tolist()  # the best skill
    summary = json.loads((tmp_path / "ft" / "eval.json").read_text())
    assert summary["init"] == "pretrained" and summary["task"] == "goal" and summary["env_steps"] == [1000, 1000]
    for protocol in summary["protocols"].values():
        # rewards lie in [-1, 0]: a return over 50 steps in [-50, 0]
        assert all(-50 <= r <= 0 for r in protocol["return"]) and protocol["success"] == [True, True]
        assert protocol["reached_at"] == [600, 600]  # the first evaluation: seed steps 100 + one chunk
    config = json.loads((tmp_path / "ft" / "config.json").read_text())
    assert (config["task"], config["guide"]["reward"], config["guide"]["grow"], config["init_critic"]) == \
        ("goal", False, False, "trunk")
    scratch = json.loads((tmp_path / "scratch" / "eval.json").read_text())
    assert scratch["init"] == "scratch" and scratch["skill"] == [0, 0]
    assert "reached the goal: 2/2" in capsys.readouterr().out
    for command in ("eval", "plot"):  # a finetuning run has returns, not coverage
        assert main([command, str(tmp_path / "ft")]) == 2
        assert "is a finetuning run" in capsys.readouterr().err


@pytest.mark.slow
def test_aps_finetunes_the_skill_its_features_regress_the_task_reward_on(tmp_path, capsys):
    pre = tmp_path / "pre"
    settings = {**PRETRAIN, "skills": 2, "max_skills": 2}
    assert main(["train", "--env", "ant/u", "--method", "aps", "--seeds", "2", "--steps", "600", "--out", str(pre),
                 "--no-progress", *set_args(settings)]) == 0, capsys.readouterr().err
    assert main(["finetune", "--from", str(pre), "--task", "goal", "--steps", "600", "--out", str(tmp_path / "ft"),
                 "--no-progress", *set_args(FINETUNE)]) == 0, capsys.readouterr().err
    chosen = np.array(json.loads((tmp_path / "ft" / "selection.json").read_text())["chosen"])
    assert chosen.shape == (2, 5)  # APS's skill dimension on the Ant mazes, one per seed
    np.testing.assert_allclose(np.linalg.norm(chosen, axis=-1), 1.0, rtol=1e-5)
    assert not np.allclose(chosen[0], chosen[1])  # each seed's own regression
    summary = json.loads((tmp_path / "ft" / "eval.json").read_text())
    assert summary["init"] == "pretrained" and all(-50 <= r <= 0 for r in summary["return"])


def test_a_task_the_pretrained_run_cannot_serve_is_refused(tmp_path, capsys):
    (tmp_path / "pre").mkdir()
    from discodance.presets import resolve
    (tmp_path / "pre" / "config.json").write_text(resolve("ant/u", "diayn").to_json())
    assert main(["finetune", "--from", str(tmp_path / "pre"), "--task", "cheetah_run", "--out",
                 str(tmp_path / "ft")]) == 2
    assert "does not follow from a run on ant/u" in capsys.readouterr().err and not (tmp_path / "ft").exists()


def test_upside_finetunes_only_leaves_whose_ancestors_leave_them_steps():
    from discodance.methods.upside import Tree, task_leaves
    from discodance.skills.skillset import init_skillset
    # 0, 1 under the start; 2, 3 under 0; 4 under 2 (depth 3); 5 a free slot
    active = np.array([True, True, True, True, True, False])
    skills = init_skillset(6, 5, 5)._replace(active=active)
    tree = Tree(frozen=active, depth=np.array([1, 1, 2, 2, 3, 0]), parent=np.array([-1, -1, 0, 0, 2, -1]),
                actors={}, init_rows={}, group_parent=0, last_change=0, pruning=False, finished=False)
    # leaves 1, 3, 4 (0 and 2 have children, 5 is not in the tree); node 4's 2 ancestors x 10 steps
    assert task_leaves(skills, tree, directed=10, episode_length=50).tolist() == [False, True, False, True, True, False]
    assert task_leaves(skills, tree, directed=10, episode_length=20).tolist() == [False, True, False, True, False, False]


@pytest.mark.slow
def test_upside_finetunes_a_leaf_with_its_ancestors_frozen(tmp_path, capsys):
    from discodance.methods.upside import path_to_node, task_leaves
    from discodance.training import finetune
    # a tree that grows a level every 150 steps (every pair of children discriminable, at most 2)
    settings = {**PRETRAIN, "hidden_dim": 16, "max_skills": 8, "check_every": 150, "upside.T": 10, "upside.H": 10, "upside.phase": 150,
                "upside.eta": 0.01, "upside.n_max": 2}
    pre = tmp_path / "pre"
    assert main(["train", "--env", "ant/u", "--method", "upside", "--seeds", "2", "--steps", "800", "--out", str(pre),
                 "--no-progress", *set_args(settings)]) == 0, capsys.readouterr().err
    trainer = finetune.start(pre, "goal", tmp_path / "ft", steps=400, overrides={**FINETUNE, "seed_steps": 50})
    try:
        state, pretrained = trainer.state, np.load(pre / "checkpoint.npz")
        tree = state.method_state
        np.testing.assert_array_equal(tree.parent, pretrained[".method_state.parent"])  # the pretrained tree
        selection = json.loads((tmp_path / "ft" / "selection.json").read_text())
        returns = np.array([[-np.inf if r is None else r for r in row] for row in selection["returns"]])
        leaves = np.stack([np.asarray(task_leaves(jax.tree.map(lambda x: x[i], state.skills)._replace(
            active=pretrained[".skills.active"][i]), jax.tree.map(lambda x: x[i], tree), 10, 50)) for i in range(2)])
        assert (np.isfinite(returns) == leaves).all() and selection["chosen"] == returns.argmax(-1).tolist()
        # finetune the deepest leaf instead: its ancestors' 10 steps each, then its own rest of the 50
        deepest = np.where(leaves, np.asarray(tree.depth), 0).argmax(-1)
        depth = np.asarray(tree.depth)[[0, 1], deepest]
        assert (depth >= 3).all()
        own_steps = 50 - 10 * (depth - 1)
        method, live = trainer.run.engine.pieces.method, state.agent.actor
        state = method.finetune_skill(state._replace(skills=finetune.only_skill(state.skills, deepest)), deepest)
        for i in range(2):  # the trained actor starts as the leaf's own policy: its frozen copy, or the live one
            frozen = bool(np.asarray(tree.frozen)[i, deepest[i]])
            own = jax.tree.map(lambda q: np.asarray(q)[i, deepest[i]] if frozen else np.asarray(q)[i], tree.actors
                               if frozen else live)
            assert all(np.array_equal(x, np.asarray(y)[i]) for x, y in zip(jax.tree.leaves(own),
                                                                           jax.tree.leaves(state.agent.actor)))
        ancestors = [int(path_to_node(jax.tree.map(lambda x: x[i], tree), deepest[i], 20)[1]) for i in range(2)]
        assert ancestors == (depth - 1).tolist()
        before = (np.asarray(state.replay.size), np.asarray(state.updates), np.asarray(state.episodes))
        pretrained_actors = [np.array(x) for x in jax.tree.leaves(tree.actors)]  # (training donates the state)
        start_actor = np.array(state.agent.actor["out"]["w"])
        trainer.state = state
        trainer.train(progress=False)
        after = trainer.state
        episodes = np.asarray(after.episodes) - before[2]
        # only the leaf's own steps of each 50-step episode are written; all 50 count, and the updates
        # keep every method's pace, one per update_every env steps
        np.testing.assert_array_equal(np.asarray(after.replay.size) - before[0], own_steps * episodes)
        update_every = trainer.run.cfg.update_every
        np.testing.assert_array_equal(np.asarray(after.updates) - before[1], 50 // update_every * episodes)
        assert np.asarray(after.env_steps).tolist() == [400, 400]
        for frozen, kept in zip(jax.tree.leaves(after.method_state.actors), pretrained_actors):
            np.testing.assert_array_equal(frozen, kept)  # the ancestors stay as pretrained
        assert not np.array_equal(after.agent.actor["out"]["w"], start_actor)
    finally:
        trainer.run.close()
    summary = json.loads((tmp_path / "ft" / "eval.json").read_text())
    assert all(-50 <= r <= 0 for r in summary["return"])  # the return of the whole episode, ancestors' steps too


def _finetune_run(folder, method, task, seeds, returns, init="pretrained", env=None, reached=None):
    """A finished finetuning run's config.json and eval.json (and returns.csv for the goal)."""
    folder.mkdir(parents=True)
    env = env or f"dmc/{task}"
    (folder / "config.json").write_text(json.dumps({"env": env, "method": method, "task": task,
                                                    "eval_deterministic": True}))
    protocol = {"return": returns}
    if reached is not None:
        protocol["reached_at"] = reached
        rows = ["chunk,seed,env_steps,return_policy-mean,success_policy-mean"]
        rows += [f"{i},{s},{steps},0,{int(r is not None and r <= steps)}" for s, r in zip(seeds, reached)
                 for i, steps in enumerate((1000, 2000, 3000))]
        (folder / "returns.csv").write_text("\n".join(rows) + "\n")
    (folder / "eval.json").write_text(json.dumps({"env": env, "method": method, "task": task, "init": init,
                                                  "seeds": seeds, "return": returns,
                                                  "protocols": {"policy-mean": protocol}}))


def test_the_finetuning_tables_and_rliable_aggregates_from_run_directories(tmp_path, capsys):
    from discodance.eval import downstream
    _finetune_run(tmp_path / "a", "disco-dance", "cheetah_run", [0, 1, 2], [600.0, 500.0, 700.0])
    _finetune_run(tmp_path / "b", "disco-dance", "cheetah_flip", [0, 1, 2], [300.0, 300.0, 300.0])
    _finetune_run(tmp_path / "c", "disco-dance", "cheetah_run", [0, 1, 2], [600.0, 500.0, 700.0], init="scratch")
    _finetune_run(tmp_path / "d", "disco-dance", "cheetah_flip", [0, 1, 2], [100.0, 200.0, 300.0], init="scratch")
    cells = downstream.collect(tmp_path)
    assert cells[("disco-dance", "cheetah_run")] == {0: 600.0, 1: 500.0, 2: 700.0}
    table = downstream.e2_table(cells)
    assert "| disco-dance | 600.0 ± 100.0 [3] | 300.0 ± 0.0 [3] | 450.0 over 2 |" in table
    assert "| paper | 602.7 ± 36.6 | 703.8 ± 60.4 |" in table  # (the paper's columns in the table's order)
    matrices = downstream.score_matrices(cells)
    assert matrices["scratch"].tolist() == [[0.6, 0.1], [0.5, 0.2], [0.7, 0.3]]  # seeds x tasks, / 1,000
    points, intervals = downstream.aggregates({"flat": np.full((3, 2), 0.3), **matrices}, reps=200)
    np.testing.assert_allclose(points["flat"], [0.3, 0.3, 0.3, 0.7])  # IQM, mean, median, optimality gap
    np.testing.assert_allclose(points["scratch"][1], np.mean([0.6, 0.5, 0.7, 0.1, 0.2, 0.3]))
    assert (intervals["scratch"][0] <= points["scratch"] + 1e-9).all() and \
        (points["scratch"] <= intervals["scratch"][1] + 1e-9).all()
    # the intervals are the seed's, whatever NumPy's global generator did before, and leave it as it was
    np.random.seed(1)
    before = np.random.get_state()[1].copy()
    again = downstream.aggregates(matrices, reps=200)[1]
    np.testing.assert_array_equal(np.random.get_state()[1], before)
    np.random.rand(5)
    np.testing.assert_array_equal(downstream.aggregates(matrices, reps=200)[1]["scratch"], again["scratch"])
    assert main(["table", str(tmp_path)]) == 0 and (tmp_path / "finetune.md").exists()
    assert main(["plot", str(tmp_path)]) == 0
    assert (tmp_path / "finetune-profiles.png").exists() and (tmp_path / "finetune-profiles-aggregates.png").exists()


def test_goal_reaching_curves_count_the_seeds_that_have_reached_the_goal(tmp_path):
    from discodance.eval import downstream
    _finetune_run(tmp_path / "a", "disco-dance", "goal", [0, 1, 2], [-10.0] * 3, env="ant/u",
                  reached=[1000, None, 3000])
    steps, reached, n = downstream.goal_curves(tmp_path)[("disco-dance", "ant/u")]
    assert steps.tolist() == [1000, 2000, 3000] and reached.tolist() == [1, 1, 2] and n == 3
    assert "| disco-dance | ant/u | 2/3 | 2,000 |" in downstream.goal_table(downstream.goal_curves(tmp_path))
