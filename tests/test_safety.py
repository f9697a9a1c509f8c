"""Runs that cannot be corrupted: one writer per run directory, every file written whole, the
run's settings fixed on resume, impossible sizes refused before anything is built."""

import json
import subprocess
import sys
import time

import pytest

from discodance.cli import main
from discodance.core import rundir
from discodance.presets import resolve


def a_run(path, env="maze/y", method="diayn"):
    """A run directory as `discodance train` leaves it before its first checkpoint."""
    path.mkdir(parents=True)
    rundir.write_text(path / rundir.CONFIG, resolve(env, method).to_json())
    return path


def test_a_second_writer_is_refused_naming_the_holder(tmp_path, capsys):
    run = a_run(tmp_path / "run")
    holder = subprocess.Popen([sys.executable, "-c", "import sys; from discodance.core.rundir import RunLock; "
                               f"RunLock({str(run)!r}).acquire(); print('locked', flush=True); sys.stdin.read()"],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        for args in (["train", "--resume", str(run)], ["eval", str(run)]):
            assert main(args) == 2
            err = capsys.readouterr().err
            assert f"is in use by pid {holder.pid} on host" in err and err.count("\n") == 1, err
        empty = tmp_path / "empty"
        empty.mkdir()
        # a new run into a directory another process holds is refused too
        other = subprocess.Popen([sys.executable, "-c", "import sys; from discodance.core.rundir import RunLock; "
                                  f"RunLock({str(empty)!r}).acquire(); print('locked', flush=True); sys.stdin.read()"],
                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert other.stdout.readline().strip() == "locked"
        assert main(["train", "--method", "diayn", "--out", str(empty)]) == 2
        assert f"in use by pid {other.pid}" in capsys.readouterr().err
        assert not (empty / rundir.CONFIG).exists()
        other.communicate("")
    finally:
        holder.communicate("")
    with rundir.RunLock(run):  # the holder has exited: its lock went with it
        pass


def test_out_naming_a_file_is_refused_and_the_file_kept(tmp_path, capsys):
    path = tmp_path / "notes.txt"
    path.write_text("mine")
    assert main(["train", "--out", str(path)]) == 2
    assert "--out" in capsys.readouterr().err and path.read_text() == "mine"


@pytest.mark.parametrize("setting", ["replay_size=2000000000", "eval_episodes=1000000", "max_skills=100000"])
def test_impossible_sizes_are_refused_before_anything_is_built(tmp_path, setting, capsys):
    """Sizes each within its bound, too large together for the machine: the memory check."""
    started = time.perf_counter()
    assert main(["train", "--set", setting, "--set", "walk_repeats=1000", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    name, _, value = setting.partition("=")
    assert "would need" in err and f"{name}={value}" in err and "lower one of these settings" in err, err
    assert not (tmp_path / "run").exists()
    assert time.perf_counter() - started < 120  # refused from shapes alone, nothing compiled or allocated


def test_resume_refuses_a_flag_that_changes_the_run_even_one_equal_to_its_default(tmp_path, capsys):
    """--env maze/bottleneck is train's default: compared with the default, it once passed
    silently on a maze/y run."""
    run = a_run(tmp_path / "run", env="maze/y")
    assert main(["train", "--resume", str(run), "--env", "maze/bottleneck"]) == 2
    assert "env='maze/bottleneck' (the run has 'maze/y')" in capsys.readouterr().err
    assert main(["train", "--resume", str(run), "--set", "lr=0.1"]) == 2
    assert "lr=0.1 (the run has 0.0003)" in capsys.readouterr().err
    # repeating the run's own settings is fine: here it then stops at its damaged checkpoint
    (run / rundir.CHECKPOINT).write_bytes(b"not a checkpoint")
    assert main(["train", "--resume", str(run), "--env", "maze/y", "--method", "diayn"]) == 2
    assert "is corrupt" in capsys.readouterr().err


def test_run_files_are_replaced_whole(tmp_path):
    path = tmp_path / "eval.json"
    rundir.write_json(path, {"a": 1})
    rundir.append_rows(tmp_path / "t.csv", [{"chunk": 1, "x": 2}])
    rundir.append_rows(tmp_path / "t.csv", [{"chunk": 2, "x": 3}, {"chunk": 3, "x": 4}])
    assert json.loads(path.read_text()) == {"a": 1}
    assert rundir.read_table(tmp_path / "t.csv") == [{"chunk": 1, "x": 2}, {"chunk": 2, "x": 3}, {"chunk": 3, "x": 4}]
    rundir.truncate_rows(tmp_path / "t.csv", 2)
    assert [r["chunk"] for r in rundir.read_table(tmp_path / "t.csv")] == [1, 2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["eval.json", "t.csv"]  # no temporary left behind

    def fail(f):
        f.write(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError):
        rundir.replace_atomically(path, fail)
    assert json.loads(path.read_text()) == {"a": 1}  # the old file, not half a new one
    assert sorted(p.name for p in tmp_path.iterdir()) == ["eval.json", "t.csv"]
