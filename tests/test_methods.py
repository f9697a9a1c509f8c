"""Every method trains end to end, evaluates and is drawn: one smoke run per method, the mazes
shared out among them. The full method x maze matrix is the `matrix` tier:
``python -m pytest -m matrix`` (docs/architecture.md)."""

import json
import re

import numpy as np

import pytest

from conftest import RUN, set_args
from discodance.cli import main
from discodance.envs.layouts import PAPER_MAZES
from discodance.methods import METHODS

SKILLS = {"disco-dance": {"skills": 4, "max_skills": 8, "guide.growth_threshold": 4},
          "metra-disco": {"skills": 4, "max_skills": 8, "guide.growth_threshold": 4},
          "lsd-disco": {"skills": 4, "max_skills": 8, "guide.growth_threshold": 4},
          "disdain": {"skills": 4, "max_skills": 4, "disdain.members": 3},
          "upside": {"max_skills": 8, "upside.n_max": 3, "upside.phase": 500}}
# every maze trained by some method; the sweep tests train diayn on Y and Bottleneck too
SMOKE = {"disco-dance": "bottleneck", "diayn": "y", "disdain": "w", "smm": "s", "aps": "empty", "lsd": "bottleneck",
         "lsd-disco": "s", "upside": "w", "random": "y", "metra": "empty", "metra-disco": "bottleneck"}


def train(tmp_path, method, maze, capsys, **more):
    env = maze if "/" in maze else f"maze/{maze}"
    run = tmp_path / "run"
    args = ["train", "--env", env, "--method", method, "--steps", "1500", "--out", str(run),
            "--no-progress"] + set_args({**RUN, **SKILLS.get(method, {"skills": 4, "max_skills": 4}), **more})
    assert main(args) == 0, capsys.readouterr().err
    summary = json.loads((run / "eval.json").read_text())
    if env.startswith("dmc/"):  # no coverage metric there
        assert summary["mean"] is None and set(summary["protocols"]) == {"sampled", "policy-mean"}
    else:
        assert 0 < summary["coverage"][0] <= 100, (method, maze)
    assert summary["env_steps"][0] >= 1500
    assert (run / "skills.png").stat().st_size > 5000 and (run / "checkpoint.npz").exists()
    return run


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
def test_method_trains_evaluates_and_is_drawn(tmp_path, method, capsys):
    run = train(tmp_path, method, SMOKE[method], capsys)
    assert main(["plot", str(run)]) == 0
    if method == "random":  # the floor: nothing learned, both protocols the same uniform rollouts
        from conftest import checkpoint_arrays
        from discodance.presets import resolve
        from discodance.training.trainer import _INIT, Run, budgets, build_engine, make_env
        summary = json.loads((run / "eval.json").read_text())
        assert summary["protocols"]["sampled"] == summary["protocols"]["policy-mean"]
        arrays = checkpoint_arrays(run / "checkpoint.npz")
        cfg = resolve("maze/y", "random", {**RUN, "skills": 4, "max_skills": 4, "steps": 1500})
        fresh = Run(run, cfg, make_env(cfg), build_engine(cfg, make_env(cfg)))
        init = fresh.engine.init(fresh.keys(_INIT), budgets(cfg))
        assert np.array_equal(arrays[".agent.actor['out']['w']"], np.asarray(init.agent.actor["out"]["w"]))
        assert int(arrays[".updates"][0]) == 0


@pytest.mark.slow
@pytest.mark.matrix
@pytest.mark.parametrize("maze", PAPER_MAZES)
@pytest.mark.parametrize("method", METHODS)
def test_method_trains_on_maze(tmp_path, method, maze, capsys):
    train(tmp_path, method, maze, capsys)


# Every method on every Ant maze and DMC domain, stepped on the host (episodes cut to 50 steps).
HOST_ENVS = ("ant/empty", "ant/u", "ant/pi", "dmc/cheetah_run", "dmc/quadruped_walk")


@pytest.mark.slow
@pytest.mark.matrix
@pytest.mark.parametrize("env", HOST_ENVS)
@pytest.mark.parametrize("method", METHODS)
def test_method_trains_on_host_env(tmp_path, method, env, capsys):
    pytest.importorskip("mujoco")
    train(tmp_path, method, env, capsys, episode_length=50)


def test_every_maze_has_a_smoke_run():
    assert set(SMOKE) == set(METHODS) and set(SMOKE.values()) == set(PAPER_MAZES)


@pytest.mark.parametrize("method", METHODS)
def test_train_help_names_every_method(method, capsys):
    assert main(["train", "--help"]) == 0
    help_text = " ".join(capsys.readouterr().out.split())  # argparse wraps at hyphens and spaces
    named = re.findall(r"[\w-]+", help_text.replace("- ", "-").rpartition("--method METHOD")[2].partition("--seeds")[0])
    assert method in named
