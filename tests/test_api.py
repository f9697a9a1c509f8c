"""discodance from Python (api.py): the README's example as written, loading and acting,
Gymnasium environments as objects, and what a run records of what made it (provenance.json)."""

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import discodance
from conftest import RUN
from discodance.cli import main
from discodance.config import CONFIG_FORMAT
from discodance.core import rundir
from discodance.core.errors import ConfigError

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_python() -> str:
    """The README's first Python block (the one after 'From Python')."""
    text = README.read_text().partition("## From Python")[2]
    return re.search(r"```python\n(.*?)```", text, re.S).group(1)


@pytest.mark.slow
def test_the_readmes_example_trains_loads_and_acts_as_written(tmp_path, monkeypatch, capsys):
    code = readme_python()
    assert len([line for line in code.splitlines() if line.strip()]) < 10
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(code, "README.md", "exec"), namespace)
    run, skills, episode, action = (namespace[k] for k in ("run", "skills", "episode", "action"))
    assert run.dir == Path("runs/example") and (tmp_path / "runs/example/eval.json").exists()
    assert skills.method == "disco-dance" and skills.skills == list(range(len(skills.skills)))
    assert episode["positions"].shape[:2] == (2, skills.env.episode_length + 1)
    assert action.shape == (2,) and np.all(np.abs(action) <= skills.env.action_range)
    assert "sampled" in capsys.readouterr().out


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("api") / "run"
    settings = {k: v for k, v in RUN.items() if k not in ("eval_every", "checkpoint_every")}
    return discodance.train("maze/y", "diayn", steps=1000, seeds=2, out=out, skills=4, max_skills=4, **settings)


@pytest.mark.slow
@pytest.mark.xdist_group("api-run")
def test_load_acts_as_the_evaluation_does(small_run):
    skills = discodance.load(small_run)
    assert skills.seed == 0 and skills.skills == [0, 1, 2, 3] and skills.config.hidden_dim == 32
    obs = np.array([2.0, -2.0], np.float32)
    mean = skills.act(obs, skill=1)
    assert np.array_equal(mean, skills.act(obs, skill=1))  # the policy mean: no randomness
    assert not np.array_equal(skills.act(obs, 1, deterministic=False, key=0), skills.act(obs, 1, False, key=1))
    batch = skills.act(np.stack([obs, obs]), skill=[1, 2])
    assert batch.shape == (2, 2) and np.allclose(batch[0], mean)
    assert not np.allclose(discodance.load(small_run, seed=1).act(obs, 1), mean)  # another seed's policy
    with pytest.raises(ConfigError, match="not one of this run's"):
        skills.act(obs, skill=7)
    episode = skills.rollout(skill=2, episodes=3)
    assert episode["positions"].shape == (3, 31, 2) and np.allclose(episode["returns"], 0)


@pytest.mark.slow
@pytest.mark.xdist_group("api-run")
def test_evaluate_repeats_the_runs_own_evaluation(small_run):
    result = discodance.evaluate(small_run)
    summary = json.loads((small_run.dir / "eval.json").read_text())
    assert result["protocols"]["sampled"]["coverage"] == pytest.approx(summary["protocols"]["sampled"]["coverage"])
    assert result["reachable"] == summary["reachable_buckets"] == 68
    # one step from the resets reaches fewer buckets than the run's whole episodes
    short = discodance.evaluate(small_run, episode_length=1)
    assert 0 < max(short["coverage"]) < min(result["coverage"])
    with pytest.raises(ConfigError, match="at least 1 step"):
        discodance.evaluate(small_run, episode_length=0)


@pytest.mark.slow
def test_a_gymnasium_environment_object_trains_and_skills_act_in_it(tmp_path):
    gymnasium = pytest.importorskip("gymnasium")
    sys.path.insert(0, str(README.parent / "examples" / "gymnasium"))
    try:
        import own_env  # noqa: F401  (registers PointWall-v0)
    finally:
        sys.path.pop(0)
    settings = {k: v for k, v in RUN.items() if k not in ("eval_every", "checkpoint_every")}
    run = discodance.train(gymnasium.make("PointWall-v0"), "diayn", steps=600, out=tmp_path / "run", position="0,1",
                           coverage_range="-1,1,-1,1", skills=3, max_skills=3, **settings)
    assert run.config.env == "gym/PointWall-v0" and 0 < run.summary["mean"] <= 100
    skills = run.skills()
    episode = skills.rollout(skill=1, env=gymnasium.make("PointWall-v0"), steps=12)
    assert episode["observations"][0].shape == (13, 2) and len(episode["rewards"][0]) == 12
    assert np.all(np.abs(episode["observations"][0]) <= 1.0)


# ---------------------------------------------------------------------------------- provenance
@pytest.mark.slow
@pytest.mark.xdist_group("trained-run")
def test_a_run_names_its_versions_machine_and_command_and_a_changed_resume_says_so(copy, capsys):
    record = json.loads((copy / rundir.PROVENANCE).read_text())
    made = record["created"]
    assert made["versions"]["jax"] == __import__("jax").__version__ and made["versions"]["discodance"]
    assert made["backend"] == "cpu" and made["cores"] >= 1 and made["cpu"] and made["command"]
    assert json.loads((copy / rundir.CONFIG).read_text())["format"] == CONFIG_FORMAT
    made["versions"]["jax"] = "0.0.1"  # as if it had been made with another JAX
    made["cores"] = 512
    (copy / rundir.PROVENANCE).write_text(json.dumps(record))
    assert main(["train", "--resume", str(copy), "--steps", "3500", "--no-progress"]) == 0
    notes = [line for line in capsys.readouterr().err.splitlines() if "last ran with other software" in line]
    assert len(notes) == 1 and "jax 0.0.1 -> " in notes[0] and "cores: 512 -> " in notes[0]
    resumed = json.loads((copy / rundir.PROVENANCE).read_text())["resumed"]
    assert len(resumed) == 1 and resumed[0]["versions"]["jax"] != "0.0.1"
    # each process's entry closes with its wall time and the steps it reached
    assert made["wall_s"] > 0 and made["ended"] >= made["time"]
    assert resumed[0]["wall_s"] > 0 and min(resumed[0]["env_steps"]) >= 3500 > max(made["env_steps"])
    # resumed again on the same machine: nothing to say
    assert main(["train", "--resume", str(copy), "--steps", "4000", "--no-progress"]) == 0
    assert "last ran with other software" not in capsys.readouterr().err


def test_a_config_of_a_newer_format_is_refused(tmp_path, capsys):
    from discodance.presets import resolve
    run = tmp_path / "run"
    run.mkdir()
    (run / rundir.CONFIG).write_text(json.dumps({**json.loads(resolve("maze/y", "diayn").to_json()), "format": 9}))
    assert main(["eval", str(run)]) == 2
    assert "format 9 is not one this version of discodance reads" in capsys.readouterr().err


# ---------------------------------------------------------------------------------- videos, W&B, extras
@pytest.mark.slow
def test_a_video_of_skills_on_a_mujoco_environment_and_a_gymnasium_one(tmp_path, capsys):
    from PIL import Image
    settings = {k: v for k, v in RUN.items() if k not in ("eval_every", "checkpoint_every")}
    run = discodance.train("dmc/cheetah_run", "diayn", steps=300, out=tmp_path / "dmc", skills=3, max_skills=3,
                           episode_length=50, **settings)
    try:
        assert main(["video", str(run.dir), "--out", str(tmp_path / "dmc.gif"), "--steps", "8", "--skills", "0,2"]) == 0
    except Exception as err:  # no EGL on this machine
        pytest.skip(f"no off-screen renderer: {err}")
    video = Image.open(tmp_path / "dmc.gif")
    assert video.n_frames == 5 and video.size == (2 * 160, 120)  # steps 0, 2, ..., 8; two skills side by side
    gym_run = discodance.train("gym/InvertedPendulum-v5", "diayn", steps=300, out=tmp_path / "gym", skills=2,
                               max_skills=2, **settings)
    path = gym_run.skills().video(tmp_path / "gym.gif", steps=6, every=3)
    assert Image.open(path).n_frames == 3
    assert main(["video", str(run.dir), "--out", str(tmp_path / "dmc.avi")]) == 2
    assert "a video is a .gif or an .mp4" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.xdist_group("api-run")
def test_a_maze_has_no_video_but_a_figure(small_run, tmp_path, capsys):
    assert main(["video", str(small_run.dir), "--out", str(tmp_path / "v.gif")]) == 2
    assert "a maze's skills are drawn by `discodance plot`" in capsys.readouterr().err


@pytest.mark.slow
def test_weights_and_biases_logs_beside_the_csvs_offline(tmp_path, monkeypatch):
    pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    settings = {k: v for k, v in RUN.items() if k not in ("eval_every", "checkpoint_every")}
    run = discodance.train("maze/y", "diayn", steps=1000, out=tmp_path / "run", skills=4, max_skills=4,
                           wandb="discodance-tests", **settings)
    logged = list((run.dir / "wandb").glob("offline-run-*/run-*.wandb"))
    assert len(logged) == 1 and logged[0].stat().st_size > 0
    from discodance.presets import run_label  # the project is where it logs, not a setting of the table's row
    assert "wandb" not in run_label(json.loads((run.dir / "config.json").read_text()))


def test_a_missing_extra_is_named_in_one_line_with_its_install(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # as if it were not installed
    assert main(["train", "--env", "ant/u", "--method", "diayn+cpu", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("discodance: error: the Ant mazes, DMC and rendering need mujoco, which is not installed: "
                   "pip install 'discodance[mujoco]'")
    monkeypatch.setitem(sys.modules, "rliable", None)
    from discodance.core.extras import need
    with pytest.raises(ConfigError, match=r"pip install 'discodance\[aggregates\]'"):
        need("rliable")
