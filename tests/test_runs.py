"""End to end: the command line trains, evaluates, plots, resumes and refuses bad input.

Most tests read one run trained once for the module (``trained``) and work on copies of it;
they share a worker (xdist_group) so that it is trained once."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import TINY, TRAINED_STEPS, checkpoint_arrays, set_args
from discodance.cli import main

# the session's run (conftest.py: trained): DISCO-DANCE on Bottleneck, 2 seeds, growing and guided
SETTINGS = {k: v for k, v in TINY.items() if k != "steps"}
STEPS = TRAINED_STEPS


pytestmark = pytest.mark.xdist_group("trained-run")


@pytest.mark.slow
def test_train_writes_the_run_directory(trained):
    for name in ("config.json", "metrics.csv", "coverage.csv", "eval.json", "checkpoint.npz",
                 "rollouts.npz", "skills.png", "coverage.png"):
        assert (trained / name).exists(), name
    assert list((trained / "tb").glob("seed_0/events.out.tfevents.*"))
    summary = json.loads((trained / "eval.json").read_text())
    assert all(0 < c <= 100 for c in summary["coverage"]) and summary["reachable_buckets"] == 100
    assert min(summary["env_steps"]) >= STEPS and summary["seeds"] == [0, 1]
    assert not list(trained.glob("*.tmp")) and not list(trained.glob("*.new"))


@pytest.mark.slow
def test_eval_and_another_protocol_beside_the_run(copy, tmp_path, capsys):
    assert main(["eval", str(copy)]) == 0
    assert "+-" in capsys.readouterr().out
    # another protocol goes elsewhere: the run's own eval.json (its table cell) is kept
    result = (copy / "eval.json").read_bytes()
    assert main(["eval", str(copy), "--deterministic", "--out", str(tmp_path / "mean-action")]) == 0
    assert (copy / "eval.json").read_bytes() == result
    assert json.loads((tmp_path / "mean-action" / "eval.json").read_text())["deterministic"] is True
    assert (tmp_path / "mean-action" / "rollouts.npz").exists()
    assert main(["eval", str(copy), "--out", str(copy / "eval.json")]) == 2
    assert "is a file" in capsys.readouterr().err


@pytest.mark.slow
def test_a_finished_run_is_extended_by_raising_its_budget_alone(copy, capsys):
    assert main(["train", "--out", str(copy)]) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert main(["train", "--resume", str(copy), "--env", "maze/y"]) == 2
    assert "settings cannot change on resume" in capsys.readouterr().err
    assert main(["train", "--resume", str(copy), "--steps", str(STEPS + 1000), "--no-progress"]) == 0
    assert min(json.loads((copy / "eval.json").read_text())["env_steps"]) >= STEPS + 1000
    assert json.loads((copy / "config.json").read_text())["steps"] == STEPS + 1000


@pytest.mark.slow
def test_a_run_that_ends_in_its_warm_up_still_ends_with_a_checkpoint(tmp_path, capsys):
    """A budget under the seed steps ends before the first chunk: that run once had no
    checkpoint, and `--resume --steps MORE` could not extend it."""
    from discodance.training.trainer import Trainer

    run = tmp_path / "run"
    assert main(["train", "--env", "maze/bottleneck", "--seeds", "2", "--steps", "100", "--out", str(run),
                 "--no-progress", *set_args(SETTINGS)]) == 0
    assert (run / "checkpoint.npz").exists()
    trainer = Trainer.resume(run, steps=STEPS)
    try:
        assert not trainer.done() and int(trainer.state.budget[0]) == STEPS
    finally:
        trainer.run.close()


@pytest.mark.slow
def test_figures_come_from_the_stored_rollouts_once_the_checkpoint_is_gone(copy, capsys):
    from discodance.training.trainer import evaluate, load_state, open_run

    opened = open_run(copy)
    state, meta = load_state(opened)
    fresh = evaluate(opened, state, meta["chunk"])  # the final evaluation, repeated from the checkpoint
    with np.load(copy / "rollouts.npz") as stored:
        assert stored["positions"].shape == fresh["positions"].shape
        np.testing.assert_allclose(stored["positions"], fresh["positions"], atol=0.02, rtol=1e-3)
        np.testing.assert_array_equal(stored["active"], fresh["active"])
        np.testing.assert_allclose(stored["coverage"], json.loads((copy / "eval.json").read_text())["coverage"],
                                   atol=1e-3)
        assert stored["guides"].shape == (2,)
    for path in copy.glob("checkpoint*.npz"):
        path.unlink()
    (copy / "skills.png").unlink()
    assert main(["plot", str(copy)]) == 0
    assert (copy / "skills.png").stat().st_size > 10_000 and (copy / "coverage.png").exists()
    whole = (copy / "rollouts.npz").read_bytes()
    for corrupt in (b"not a zip", whole[: len(whole) // 2]):  # garbage, and a file cut short
        (copy / "rollouts.npz").write_bytes(corrupt)
        assert main(["plot", str(copy)]) == 2
        assert "rollouts.npz is unreadable" in capsys.readouterr().err
    (copy / "rollouts.npz").unlink()
    assert main(["plot", str(copy)]) == 2
    assert "neither rollouts.npz nor a checkpoint" in capsys.readouterr().err


@pytest.mark.slow
def test_corrupt_checkpoint(copy, capsys):
    good = (copy / "checkpoint.npz").read_bytes()
    (copy / "checkpoint.npz").write_bytes(good[: len(good) // 2])
    assert main(["eval", str(copy)]) == 2
    err = capsys.readouterr().err
    assert "is corrupt" in err and ("checkpoint.prev.npz" not in err or "previous checkpoint" in err)


@pytest.mark.slow
def test_nan_in_training_stops_with_the_checkpoint_kept(tmp_path):
    from discodance.core.errors import TrainingDiverged
    from discodance.presets import resolve
    from discodance.training.trainer import Trainer

    cfg = resolve("maze/bottleneck", "disco-dance", {**SETTINGS, "seeds": 2, "steps": STEPS})
    trainer = Trainer.start(cfg, tmp_path / "run")
    trainer._train_chunk()
    trainer.save()
    saved = (tmp_path / "run" / "checkpoint.npz").read_bytes()
    real_chunk = trainer.run.engine.chunk

    def poisoned(state):
        state, metrics = real_chunk(state)
        return state, {**metrics, "critic_loss": metrics["critic_loss"] * np.nan}

    trainer.run.engine = trainer.run.engine._replace(chunk=poisoned)
    with pytest.raises(TrainingDiverged, match=r"critic_loss is nan for seed 0 .* last checkpoint"):
        trainer.train(progress=False)
    assert (tmp_path / "run" / "checkpoint.npz").read_bytes() == saved


@pytest.mark.slow
def test_killed_and_resumed_run_ends_with_the_same_parameters(tmp_path):
    """SIGKILL after the first checkpoint, then resume: bit-identical final state."""
    cmd = [sys.executable, "-m", "discodance.cli", "train", "--env", "maze/bottleneck", "--seeds", "2",
           "--steps", "8000", "--no-progress", *set_args(SETTINGS)]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    subprocess.run(cmd + ["--out", str(whole)], check=True, env=env, capture_output=True)

    proc = subprocess.Popen(cmd + ["--out", str(killed)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 900  # generous: compiling is slow on a busy 2-core machine
    while not (killed / "checkpoint.npz").exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed"
    assert (killed / "checkpoint.npz").exists(), "no first checkpoint within the deadline"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    meta = json.loads(bytes(np.load(killed / "checkpoint.npz")["__meta__"]).decode())
    assert min(meta["env_steps"]) < 8000
    subprocess.run([sys.executable, "-m", "discodance.cli", "train", "--resume", str(killed), "--no-progress"],
                   check=True, env=env, capture_output=True)

    a, b = checkpoint_arrays(whole / "checkpoint.npz"), checkpoint_arrays(killed / "checkpoint.npz")
    assert a.keys() == b.keys()
    different = [k for k in a if not np.array_equal(a[k], b[k])]
    assert not different, different[:5]
    assert json.loads((whole / "eval.json").read_text())["coverage"] == \
        json.loads((killed / "eval.json").read_text())["coverage"]
    # the tables hold each chunk once
    rows = (killed / "metrics.csv").read_text().splitlines()
    assert len(rows) == len(set(rows)) == len((whole / "metrics.csv").read_text().splitlines())
    # two runs on one coverage axis
    assert main(["plot", str(whole), str(killed), "--out", str(tmp_path / "both")]) == 0
    assert (tmp_path / "both" / "coverage.png").exists()


@pytest.mark.parametrize("args,message", [
    (["train", "--env", "maze/botleneck"], "Did you mean maze/bottleneck"),
    (["train", "--method", "diyan"], "unknown method 'diyan'. Did you mean diayn"),
    (["train", "--set", "guide_cof=1"], "unknown setting 'guide_cof'. Did you mean guide.coef"),
    (["train", "--set", "epsilon=1.5"], "epsilon must lie in (0, 1)"),
    (["train", "--set", "batch_size=many"], "batch_size='many': expected int"),
    (["train", "--seeds", "0"], "seeds must be at least 1"),
    (["train", "--method", "diayn", "--set", "stall_steps=250000"], "stall_steps is a fallback of guided growth"),
    (["eval", "/nonexistent/run"], "is not a run directory"),
    (["train", "--resume", "/nonexistent/run"], "is not a run directory"),
])
def test_bad_input_exits_with_one_clear_message(args, message, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_malformed_maze_file(tmp_path, capsys):
    maze = tmp_path / "bad.txt"
    maze.write_text("#####\n#S..#\n#..\n#####\n")
    assert main(["train", "--env", f"maze/{maze}", "--out", str(tmp_path / "run")]) == 2
    assert "line 3 column 4: ragged row" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # nothing is created for a run that cannot start


@pytest.mark.slow
def test_user_drawn_maze(tmp_path):
    from conftest import RUN

    maze = tmp_path / "corridor.txt"
    maze.write_text("#########\n#S......#\n#.#####.#\n#.......#\n#########\n")
    run = tmp_path / "run"
    assert main(["train", "--env", f"maze/{maze}", "--method", "diayn", "--steps", "1500", "--out", str(run),
                 "--no-progress", *set_args({**RUN, "skills": 4, "max_skills": 4})]) == 0
    summary = json.loads((run / "eval.json").read_text())
    # 10 x 10 buckets of 0.9 x 0.5 over the 9 x 5 map: the two long corridors (x 1..7, rows
    # y = 1 and 3) touch bucket columns 1..8 in 2 bucket rows each (32), the two connecting
    # cells (x = 1 and 7, y = 2) 2 columns each in 2 rows (8): 40 reachable buckets
    assert summary["reachable_buckets"] == 40


@pytest.mark.slow
def test_eval_at_another_episode_length_goes_beside_the_run(copy, tmp_path, capsys):
    """Runs trained at different lengths are compared under one horizon: the policy acts on for
    T steps; with the policy mean, from the same resets, a shorter horizon is a prefix of the run's."""
    result = (copy / "eval.json").read_bytes()
    assert main(["eval", str(copy), "--episode-length", "20"]) == 2
    assert "--out" in capsys.readouterr().err and (copy / "eval.json").read_bytes() == result
    assert main(["eval", str(copy), "--episode-length", "0", "--out", str(tmp_path / "x")]) == 2
    assert "at least 1 step" in capsys.readouterr().err
    trained = json.loads(result)["episode_length"]  # (Bottleneck's 50)
    for name, length in (("own", trained), ("short", 20)):
        assert main(["eval", str(copy), "--deterministic", "--episode-length", str(length),
                     "--out", str(tmp_path / name)]) == 0
        assert json.loads((tmp_path / name / "eval.json").read_text())["episode_length"] == length
    own, short = (np.load(tmp_path / name / "rollouts.npz")["positions"] for name in ("own", "short"))
    assert own.shape[-2] == trained + 1 and short.shape[-2] == 21
    np.testing.assert_allclose(short, own[..., :21, :], atol=1e-5)
    assert (copy / "eval.json").read_bytes() == result
