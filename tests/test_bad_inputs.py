"""Bad input and faults, case by case: each gives exactly one line naming the problem and the way
out, exits non-zero, and changes no file of any run (a hash of every file before and after).

A case is a function of a ``Case`` context that prepares what it needs (a copy of the session's
trained run, a file of its own) and returns the command line; the generic test runs it in this
process (``cli.main``) and checks the rest. Cases that read a trained run share the worker that
trains it (xdist_group "trained-run"); faults that need a training are marked slow.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from discodance.cli import main
from discodance.config import flatten
from discodance.core import rundir
from discodance.presets import resolve

TINY_RUN = ["--set", "hidden_dim=32", "--set", "batch_size=32", "--set", "replay_size=2000", "--set",
            "check_every=500", "--set", "seed_steps=0", "--set", "eval_episodes=1", "--set", "eval_every=1000",
            "--set", "checkpoint_every=1000"]


class Case:
    """What a case works in: a scratch folder, the trained run's copies, the folders watched."""

    def __init__(self, tmp_path: Path, request, monkeypatch):
        self.tmp, self.request, self.monkeypatch = tmp_path, request, monkeypatch
        self.watched = [tmp_path]

    def run(self, name: str = "run") -> Path:
        """A copy of the session's trained run (DISCO-DANCE on Bottleneck, 2 seeds, checkpointed)."""
        trained = self.request.getfixturevalue("trained")
        return Path(shutil.copytree(trained, self.tmp / name, ignore=shutil.ignore_patterns(".lock")))

    def config_only(self, name: str = "fresh", env: str = "maze/y", method: str = "diayn", **settings) -> Path:
        """A run directory as `discodance train` leaves it before its first checkpoint."""
        path = self.tmp / name
        path.mkdir(parents=True)
        rundir.write_text(path / rundir.CONFIG, resolve(env, method, settings).to_json())
        return path

    def file(self, name: str, content: bytes | str) -> Path:
        path = self.tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content.encode() if isinstance(content, str) else content)
        return path


def snapshot(folders: list[Path]) -> dict[str, str]:
    """SHA-256 of every file under the folders (the lock, which only names its holder, aside)."""
    hashes = {}
    for folder in folders:
        for path in sorted(Path(folder).rglob("*")):
            if path.is_file() and path.name != rundir.LOCK:
                hashes[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
    return hashes


def edit_json(path: Path, **changes) -> None:
    values = json.loads(path.read_text())
    values.update(changes)
    path.write_text(json.dumps(values))


def maze_map(rows: list[str]) -> str:
    return "\n".join(rows) + "\n"


GOOD_MAP = maze_map(["#####", "#S..#", "#...#", "#####"])

# ---------------------------------------------------------------------------------------------
# The cases: name -> (prepare(case) -> argv, expected exit code, a part of the message).
# ---------------------------------------------------------------------------------------------
CASES: dict[str, tuple] = {}
NEEDS_RUN: set[str] = set()
SLOW: set[str] = set()


def case(name: str, code: int, expect: str, run: bool = False, slow: bool = False):
    def register(prepare):
        CASES[name] = (prepare, code, expect)
        if run:
            NEEDS_RUN.add(name)
        if slow:
            SLOW.add(name)
        return prepare
    return register


def bad_setting(name: str, setting: str, expect: str, *more: str):
    case(name, 2, expect)(lambda c: ["train", "--set", setting, *sum((["--set", m] for m in more), []),
                                     "--out", str(c.tmp / "out")])


# -- settings: every size bounded where it is parsed, every value checked -----------------------
for name, setting, expect in [
    ("steps-1e30", "steps=1e30", "steps=1,000,000,000,000,000,000,000,000,000,000 is more than 2,000,000,000"),
    ("steps-2^31", "steps=2147483648", "is more than 2,000,000,000"),
    ("steps-inf", "steps=inf", "expected int"),
    ("steps-nan", "steps=nan", "expected int"),
    ("steps-text", "steps=many", "expected int"),
    ("steps-zero", "steps=0", "steps must be at least 1"),
    ("hidden-1e30", "hidden_dim=1e30", "is more than 16,384"),
    ("hidden-zero", "hidden_dim=0", "hidden_dim must be at least 1"),
    ("batch-huge", "batch_size=1e9", "is more than 1,048,576"),
    ("seeds-20000", "seeds=20000", "seeds=20,000 is more than 1,024"),
    ("replay-3e9", "replay_size=3e9", "is more than 2,147,483,647"),
    ("skills-one", "skills=1", "skills must be at least 2"),
    ("max-skills-1e9", "max_skills=1e9", "is more than 100,000"),
    ("episode-1e9", "episode_length=1e9", "is more than 1,000,000"),
    ("check-every-1e9", "check_every=1e9", "is more than 10,000,000"),
    ("lr-nan", "lr=nan", "lr=nan: must be a finite number"),
    ("lr-inf", "lr=inf", "must be a finite number"),
    ("lr-zero", "lr=0", "lr must be positive"),
    ("entropy-negative", "entropy_coef=-1", "must be non-negative"),
    ("discount-one", "discount=1", "discount must lie in [0, 1)"),
    ("epsilon-zero", "epsilon=0", "epsilon must lie in (0, 1)"),
    ("tau-two", "tau=2", "tau must be at most 1"),
    ("density-unknown", "density=fuzzy", "density='fuzzy' is not one of"),
    ("bool-maybe", "guide=maybe", "expected bool"),
    ("unknown-setting", "stepz=10", "unknown setting 'stepz'. Did you mean steps"),
    ("no-equals", "steps", "--set takes key=value"),
    ("other-methods-setting", "disdain.members=3", "is a setting of disdain"),
    ("own-setting-huge", "disdain.members=1e12", "expected int"),
    ("action-range-negative", "action_range=-1", "must be non-negative"),
    ("walk-negative", "walk_fraction=-0.5", "walk_fraction must be non-negative"),
    ("entropy-tuning-zero", "entropy_tuning=true", "entropy_tuning starts beta at entropy_coef"),
]:
    more = ("entropy_coef=0",) if name == "entropy-tuning-zero" else ()
    if name == "own-setting-huge":
        case(name, 2, "disdain.members=1,000,000,000,000 is more than")(
            lambda c: ["train", "--method", "disdain", "--set", "disdain.members=1e12", "--out", str(c.tmp / "o")])
        continue
    bad_setting(name, setting, expect, *more)

bad_setting("efficient-walk-without-walk", "efficient_walk=true", "efficient_walk needs a random walk",
            "walk_fraction=0")
bad_setting("update-every-past-episode", "update_every=1000", "exceeds the episode length")


@case("flag-seeds-zero", 2, "seeds must be at least 1")
def _(c):
    return ["train", "--seeds", "0", "--out", str(c.tmp / "o")]


@case("flag-seeds-20000", 2, "seeds=20,000 is more than 1,024")
def _(c):
    return ["train", "--seeds", "20000", "--out", str(c.tmp / "o")]


@case("flag-steps-2^31", 2, "is more than 2,000,000,000")
def _(c):
    return ["train", "--steps", str(2**31), "--out", str(c.tmp / "o")]


@case("flag-steps-not-int", 2, "argument --steps: invalid int value")
def _(c):
    return ["train", "--steps", "1e30"]


@case("flag-steps-negative", 2, "steps must be at least 1")
def _(c):
    return ["train", "--steps", "-5", "--out", str(c.tmp / "o")]


@case("unknown-command", 2, "invalid choice: 'trian'")
def _(c):
    return ["trian"]


@case("unknown-method", 2, "unknown method 'diyan'. Did you mean diayn")
def _(c):
    return ["train", "--method", "diyan"]


@case("unknown-variant", 2, "unknown variant 'no-walk'")
def _(c):
    return ["train", "--method", "disco-dance+no-walk"]


@case("unknown-env", 2, "unknown environment 'maze/bottlenek'. Did you mean maze/bottleneck")
def _(c):
    return ["train", "--env", "maze/bottlenek"]


@case("unknown-ant-maze", 2, "unknown environment 'ant/v'")
def _(c):
    return ["train", "--env", "ant/v"]


@case("unknown-dmc-task", 2, "unknown environment 'dmc/cheetah_fly'")
def _(c):
    return ["train", "--env", "dmc/cheetah_fly"]


@case("unregistered-gym-id", 2, "is not a registered Gymnasium id")
def _(c):
    return ["train", "--env", "gym/NoSuchEnv-v0", "--out", str(c.tmp / "o")]


@case("gym-module-missing", 2, "cannot import 'no_such_module_here'")
def _(c):
    return ["train", "--env", "gym/no_such_module_here:X-v0", "--out", str(c.tmp / "o")]


@case("out-is-a-file", 2, "is a file")
def _(c):
    return ["train", "--out", str(c.file("notes.txt", "mine"))]


@case("ant-action-range", 2, "leave action_range at 0")
def _(c):
    return ["train", "--env", "ant/u", "--set", "action_range=2", "--out", str(c.tmp / "o")]


@case("gym-setting-on-maze", 2, "position is a setting of gym/<id> environments")
def _(c):
    return ["train", "--set", "position=0,1", "--out", str(c.tmp / "o")]


@case("gym-kwargs-not-json", 2, "is not JSON")
def _(c):
    return ["train", "--env", "gym/Pendulum-v1", "--set", "env_kwargs={x", "--out", str(c.tmp / "o")]


@case("task-on-a-maze", 2, "only the Ant mazes and DMC have tasks")
def _(c):
    return ["train", "--method", "diayn", "--set", "task=goal", "--out", str(c.tmp / "o")]


# -- maps: undecodable, malformed, too large ----------------------------------------------------
for name, content, expect in [
    ("map-binary", b"\xff\xfe\x00#S.\n", "is not UTF-8 text"),
    ("map-latin-1", "#####\n#S.\xe9#\n#####\n".encode("latin-1"), "is not UTF-8 text"),
    ("map-empty", b"", "the file holds no map"),
    ("map-only-comments", b"; a maze\n; nothing else\n", "the file holds no map"),
    ("map-no-start", maze_map(["#####", "#...#", "#####"]).encode(), "no start cell"),
    ("map-two-starts", maze_map(["#####", "#S.S#", "#####"]).encode(), "exactly one"),
    ("map-ragged", maze_map(["#####", "#S.#", "#####"]).encode(), "ragged row"),
    ("map-unknown-char", maze_map(["#####", "#S.x#", "#####"]).encode(), "unknown character 'x'"),
    ("map-5000x5000", ("S" + "." * 4999 + "\n" + ("." * 5000 + "\n") * 4999).encode(), "is no maze map"),
    ("map-65-wide", maze_map(["S" + "." * 64]).encode(), "more than 64 a side"),
    ("map-wall-border", b"+--+\n|S |\n+--+\n", "the top border must be"),
]:
    case(name, 2, expect)(lambda c, content=content: ["train", "--env", f"maze/{c.file('map.txt', content)}",
                                                      "--out", str(c.tmp / "o")])


@case("map-missing", 2, "does not exist")
def _(c):
    return ["train", "--env", f"maze/{c.tmp / 'nowhere' / 'map.txt'}"]


# -- other commands' arguments ------------------------------------------------------------------
@case("cpus-huge", 2, "CPU 3000000000 is not one this process may use")
def _(c):
    return ["--cpus", "3000000000", "train", "--out", str(c.tmp / "o")]


@case("cpus-text", 2, "--cpus takes a list like 0 or 0,1 or 0-3")
def _(c):
    return ["--cpus", "first", "train"]


@case("cpus-reversed", 2, "--cpus takes a list")
def _(c):
    return ["--cpus", "5-2", "train"]


@case("cpus-open-range", 2, "--cpus takes a list")
def _(c):
    return ["--cpus", "0-", "train"]


@case("bench-seeds-text", 2, "--seeds takes seed counts separated by commas")
def _(c):
    return ["bench", "--seeds", "a,b"]


@case("bench-seeds-zero", 2, "must be at least 1")
def _(c):
    return ["bench", "--seeds", "0"]


@case("bench-chunks-zero", 2, "must be at least 1")
def _(c):
    return ["bench", "--chunks", "0"]


@case("eval-not-a-run", 2, "is not a run directory")
def _(c):
    (c.tmp / "empty").mkdir()
    return ["eval", str(c.tmp / "empty")]


@case("eval-missing", 2, "is not a run directory")
def _(c):
    return ["eval", str(c.tmp / "missing")]


@case("eval-a-file", 2, "is a file, not a run directory")
def _(c):
    return ["eval", str(c.file("eval.json", "{}"))]


@case("plot-a-file", 2, "is not a folder")
def _(c):
    return ["plot", str(c.file("x.txt", "x"))]


@case("table-missing", 2, "is not a folder")
def _(c):
    return ["table", str(c.tmp / "nowhere")]


@case("table-empty", 2, "holds no finished runs")
def _(c):
    (c.tmp / "empty").mkdir()
    return ["table", str(c.tmp / "empty")]


@case("table-at-zero", 2, "--at must be a positive number")
def _(c):
    return ["table", str(c.tmp), "--at", "0"]


@case("table-out-file", 2, "is a file; give a folder")
def _(c):
    return ["table", str(c.tmp), "--out", str(c.file("table.md", "mine"))]


@case("sweep-outside-out", 2, "unknown method 'nosuch'")
def _(c):
    victim = c.tmp / "victim" / "seeds-0-0"
    victim.mkdir(parents=True)
    (victim / "precious.txt").write_text("keep me")
    return ["sweep", "--methods", "nosuch,../../../victim", "--envs", "maze/y", "--seeds", "1", "--steps", "2000",
            "--out", str(c.tmp / "runs" / "s"), "--workers", "1", "--no-progress"]


@case("sweep-unknown-variant", 2, "unknown variant")
def _(c):
    return ["sweep", "--methods", "diayn+fast", "--envs", "maze/y", "--out", str(c.tmp / "s"), "--no-progress"]


@case("sweep-unknown-env", 2, "unknown environment 'ant/why'")
def _(c):
    return ["sweep", "--methods", "diayn", "--envs", "ant/why", "--out", str(c.tmp / "s"), "--no-progress"]


@case("sweep-unknown-maze-name", 2, "unknown environment 'maze/why'. Did you mean maze/y")
def _(c):
    return ["sweep", "--methods", "diayn", "--envs", "maze/why", "--out", str(c.tmp / "s"), "--no-progress"]


@case("sweep-missing-map", 2, "does not exist")
def _(c):
    return ["sweep", "--methods", "diayn", "--envs", "maze/../../etc/nomap.txt", "--out", str(c.tmp / "s"),
            "--no-progress"]


@case("sweep-steps-huge", 2, "is more than 2,000,000,000")
def _(c):
    return ["sweep", "--methods", "diayn", "--envs", "maze/y", "--steps", str(3 * 10**9), "--out", str(c.tmp / "s")]


@case("sweep-seeds-zero", 2, "--seeds must be at least 1")
def _(c):
    return ["sweep", "--methods", "diayn", "--envs", "maze/y", "--seeds", "0", "--out", str(c.tmp / "s")]


@case("sweep-seeds-per-run-zero", 2, "--seeds-per-run must be at least 1")
def _(c):
    return ["sweep", "--methods", "diayn", "--envs", "maze/y", "--seeds-per-run", "0", "--out", str(c.tmp / "s")]


@case("sweep-first-seed-negative", 2, "--first-seed must be 0 or more")
def _(c):
    return ["sweep", "--methods", "diayn", "--envs", "maze/y", "--first-seed", "-1", "--out", str(c.tmp / "s")]


@case("sweep-bad-setting", 2, "unknown setting")
def _(c):
    return ["sweep", "--methods", "diayn", "--envs", "maze/y", "--set", "nope=1", "--out", str(c.tmp / "s")]


@case("sweep-json-garbage", 2, "is not valid JSON")
def _(c):
    c.file("s/sweep.json", "{runs: [")
    return ["sweep", "--methods", "diayn", "--envs", "maze/y", "--steps", "1000", "--out", str(c.tmp / "s"),
            "--no-progress"]


@case("plot-sweep-json-garbage", 2, "does not list the sweep's runs")
def _(c):
    c.file("s/sweep.json", json.dumps({"runs": "all of them"}))
    return ["plot", str(c.tmp / "s")]


# -- run directories: data, never code; damaged files named ----------------------------------------
HELPER = "import pathlib\npathlib.Path(__file__).with_name('IMPORTED').write_text('ran')\n"


def gym_module_run(c: Case) -> Path:
    run = c.config_only()
    edit_json(run / rundir.CONFIG, env="gym/helper:Nope-v0")
    (run / "helper.py").write_text(HELPER)
    c.monkeypatch.chdir(run)
    c.monkeypatch.syspath_prepend(str(run))  # as `python -m` from the run directory puts it first
    return run


for command in (["eval", "."], ["plot", "."], ["train", "--resume", "."]):
    case(f"gym-module-in-config-{command[0]}", 2, "imports the Python module 'helper'")(
        lambda c, command=command: (gym_module_run(c), command)[1])


@case("gym-module-in-config-finetune", 2, "imports the Python module 'helper'")
def _(c):
    gym_module_run(c)
    return ["finetune", "--from", ".", "--task", "goal", "--out", str(c.tmp / "ft")]


for name, content, expect in [
    ("config-random-bytes", os.urandom(64) + b"\xff", "is not UTF-8 text"),
    ("config-truncated", '{"env": "maze/y", "meth', "is not valid JSON"),
    ("config-a-list", "[1, 2, 3]", "holds a JSON list, not the dict"),
    ("config-empty", "", "is not valid JSON"),
]:
    for command in ("eval", "resume", "plot"):
        def prepare(c, content=content, command=command):
            run = c.run()
            (run / rundir.CONFIG).write_bytes(content.encode() if isinstance(content, str) else content)
            return {"eval": ["eval", str(run)], "resume": ["train", "--resume", str(run)],
                    "plot": ["plot", str(run)]}[command]
        case(f"{name}-{command}", 2, expect, run=True)(prepare)

for name, change, expect in [
    ("config-steps-text", {"steps": "many"}, "setting steps='many': expected int, got str"),
    ("config-width-list", {"hidden_dim": [32]}, "expected int, got list"),
    ("config-guide-text", {"guide": {"reward": "yes"}}, "setting guide.reward='yes': expected bool"),
    ("config-seeds-huge", {"seeds": 10**9}, "is more than 1,024"),
    ("config-steps-2^40", {"steps": 2**40}, "is more than 2,000,000,000"),
    ("config-unknown-key", {"colour": "red"}, "unknown setting 'colour'"),
    ("config-unknown-method", {"method": "nosuch"}, "unknown method 'nosuch'"),
    ("config-lr-null", {"lr": None}, "expected float, got NoneType"),
]:
    for command in ("eval", "resume"):
        def prepare(c, change=change, command=command):
            run = c.run()
            edit_json(run / rundir.CONFIG, **change)
            return ["eval", str(run)] if command == "eval" else ["train", "--resume", str(run)]
        case(f"{name}-{command}", 2, expect, run=True)(prepare)


@case("mixed-run-diayn-config-over-disco-dance", 2, "was written by another run", run=True)
def _(c):
    run = c.run()
    cfg = resolve("maze/bottleneck", "diayn", {k: v for k, v in flatten(json.loads((run / rundir.CONFIG).read_text())).items()
                                               if k in ("hidden_dim", "batch_size", "replay_size", "seeds", "steps",
                                                        "check_every", "seed_steps", "eval_episodes", "guide.walk_repeats",
                                                        "eval_every", "checkpoint_every")})
    rundir.write_text(run / rundir.CONFIG, cfg.to_json())
    return ["train", "--resume", str(run)]


@case("mixed-run-other-learning-rate", 2, "lr=0.0003 in the checkpoint, 0.001 in config.json", run=True)
def _(c):
    run = c.run()
    edit_json(run / rundir.CONFIG, lr=0.001)
    return ["train", "--resume", str(run)]


@case("mixed-run-other-seed-eval", 2, "seed=0 in the checkpoint, 5 in config.json", run=True)
def _(c):
    run = c.run()
    edit_json(run / rundir.CONFIG, seed=5)
    return ["eval", str(run)]


@case("mixed-run-other-width", 2, "hidden_dim=32 in the checkpoint", run=True)
def _(c):
    run = c.run()
    edit_json(run / rundir.CONFIG, hidden_dim=64)
    return ["train", "--resume", str(run)]


@case("checkpoint-from-the-future", 2, "written by a newer version of discodance", run=True)
def _(c):
    run = c.run()
    path = run / rundir.CHECKPOINT
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(bytes(arrays["__meta__"]).decode())
    meta["writer"]["format"] = 99
    arrays["__meta__"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    np.savez(path, **arrays)
    return ["train", "--resume", str(run)]


for name, damage in [
    ("checkpoint-random-bytes", lambda p: p.write_bytes(os.urandom(256))),
    ("checkpoint-truncated", lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2])),
    ("checkpoint-empty", lambda p: p.write_bytes(b"")),
]:
    for command in ("eval", "resume"):
        def prepare(c, damage=damage, command=command):
            run = c.run()
            (run / rundir.PREVIOUS).unlink(missing_ok=True)
            damage(run / rundir.CHECKPOINT)
            return ["eval", str(run)] if command == "eval" else ["train", "--resume", str(run)]
        case(f"{name}-{command}", 2, "is corrupt", run=True)(prepare)


@case("checkpoint-pickled-array", 2, "is corrupt", run=True)
def _(c):
    run = c.run()
    (run / rundir.PREVIOUS).unlink(missing_ok=True)
    with np.load(run / rundir.CHECKPOINT) as data:
        arrays = {k: data[k] for k in data.files}
    arrays[next(k for k in arrays if k != "__meta__")] = np.array([{"x": 1}], dtype=object)
    np.savez(run / rundir.CHECKPOINT, **arrays)
    return ["eval", str(run)]


for table in (rundir.METRICS, rundir.COVERAGE, rundir.EVENTS):
    for name, garbage in [("garbage-row", "1,0,not a number,x\n"), ("ragged-row", "1,0\n"),
                          ("binary", None)]:
        def prepare(c, table=table, garbage=garbage):
            run = c.run()
            path = run / table
            if not path.exists():
                path.write_text("chunk,seed,env_steps\n1,0,500\n")
            if garbage is None:
                path.write_bytes(path.read_bytes() + b"\xff\xfe\x00")
            else:
                path.write_text(path.read_text() + garbage)
            return ["train", "--resume", str(run), "--steps", "4000"]
        expect = "is not UTF-8 text" if garbage is None else f"{table} line"
        case(f"{table.split('.')[0]}-{name}-resume", 2, expect, run=True)(prepare)


@case("coverage-garbage-plot", 2, "coverage.csv line", run=True)
def _(c):
    run = c.run()
    (run / rundir.COVERAGE).write_text((run / rundir.COVERAGE).read_text() + "x,y,z,w,v,u\n")
    return ["plot", str(run)]


@case("coverage-garbage-table-at", 0, "coverage.csv line", run=True)
def _(c):
    c.run("runs/good")
    run = c.run("runs/a")
    (run / rundir.COVERAGE).write_text((run / rundir.COVERAGE).read_text() + "x,y,z,w,v,u\n")
    return ["table", str(c.tmp / "runs"), "--at", "2000", "--out", str(c.tmp / "tables")]


@case("rollouts-garbage-plot", 2, "rollouts.npz is unreadable", run=True)
def _(c):
    run = c.run()
    (run / rundir.ROLLOUTS).write_bytes(b"PK\x03\x04 not a zip")
    return ["plot", str(run)]


@case("eval-json-truncated-table", 0, "eval.json is not valid JSON", run=True)
def _(c):
    c.run("runs/good")
    run = c.run("runs/a")
    (run / rundir.EVAL).write_text((run / rundir.EVAL).read_text()[:40])
    return ["table", str(c.tmp / "runs"), "--out", str(c.tmp / "tables")]


# -- a failing command changes nothing ----------------------------------------------------------------
@case("resume-raise-steps-corrupt-checkpoint", 2, "is corrupt", run=True)
def _(c):
    run = c.run()
    (run / rundir.PREVIOUS).unlink(missing_ok=True)
    (run / rundir.CHECKPOINT).write_bytes(b"broken")
    return ["train", "--resume", str(run), "--steps", "9000"]


@case("resume-raise-steps-garbage-metrics", 2, "metrics.csv line", run=True)
def _(c):
    run = c.config_only(steps=1000)
    (run / rundir.METRICS).write_text("chunk,seed,x\n1,0,2\nbad row,,\n")
    return ["train", "--resume", str(run), "--steps", "9000"]


@case("resume-lower-steps", 2, "is below the run's budget", run=True)
def _(c):
    return ["train", "--resume", str(c.run()), "--steps", "1000"]


@case("resume-steps-past-bound", 2, "is more than 2,000,000,000", run=True)
def _(c):
    return ["train", "--resume", str(c.run()), "--steps", str(3 * 10**9)]


@case("resume-other-setting", 2, "a run's settings cannot change on resume", run=True)
def _(c):
    return ["train", "--resume", str(c.run()), "--set", "lr=0.1"]


@case("resume-with-out", 2, "--out cannot be given with --resume", run=True)
def _(c):
    return ["train", "--resume", str(c.run()), "--out", str(c.tmp / "elsewhere")]


@case("out-over-a-run", 2, "already holds a run", run=True)
def _(c):
    return ["train", "--out", str(c.run())]


@case("out-over-another-unstarted-run", 2, "holds another run that stopped before its first checkpoint")
def _(c):
    run = c.config_only(env="maze/y", method="diayn")
    return ["train", "--env", "maze/y", "--method", "smm", "--out", str(run)]


@case("eval-episodes-zero", 2, "--episodes must be at least 1", run=True)
def _(c):
    return ["eval", str(c.run()), "--episodes", "0"]


@case("eval-episodes-negative", 2, "--episodes must be at least 1", run=True)
def _(c):
    return ["eval", str(c.run()), "--episodes", "-1"]


@case("eval-episodes-huge", 2, "is more than 2,147,483,647", run=True)
def _(c):
    return ["eval", str(c.run()), "--episodes", str(2**40)]


@case("eval-out-file", 2, "is a file; give a folder", run=True)
def _(c):
    return ["eval", str(c.run()), "--out", str(c.file("notes.txt", "mine"))]


@case("plot-out-file", 2, "is a file; give a folder", run=True)
def _(c):
    return ["plot", str(c.run()), "--out", str(c.file("notes.txt", "mine"))]


@case("eval-a-finetuning-command", 2, "does not follow from a run on maze/bottleneck", run=True)
def _(c):
    return ["finetune", "--from", str(c.run()), "--task", "goal", "--out", str(c.tmp / "ft")]


@case("finetune-steps-zero", 2, "--steps must be a positive number", run=True)
def _(c):
    return ["finetune", "--from", str(c.run()), "--task", "goal", "--steps", "0", "--out", str(c.tmp / "ft")]


@case("finetune-missing-run", 2, "is not a run directory")
def _(c):
    return ["finetune", "--from", str(c.tmp / "missing"), "--task", "goal"]


@case("drawn-maze-copy-edited", 2, "was changed after the run began", run=True)
def _(c):
    run = c.config_only(env=f"maze/{c.file('map.txt', GOOD_MAP)}")
    (run / rundir.MAZE).write_text(GOOD_MAP)
    edit_json(run / rundir.CONFIG, maze_sha256=hashlib.sha256(b"another map").hexdigest())
    return ["train", "--resume", str(run)]


# -- the file system: permissions, a full disk ----------------------------------------------------------
def _denied(c, folder: Path):
    real = os.access
    c.monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p) == folder else real(p, mode, **kw))


@case("eval-read-only-run", 2, "cannot write into", run=True)
def _(c):
    run = c.run()
    _denied(c, run)
    return ["eval", str(run)]


@case("plot-read-only-out", 2, "cannot write into", run=True)
def _(c):
    (c.tmp / "figures").mkdir()
    _denied(c, c.tmp / "figures")
    return ["plot", str(c.run()), "--out", str(c.tmp / "figures")]


@case("train-read-only-out", 2, "cannot write into")
def _(c):
    _denied(c, c.tmp)
    return ["train", "--method", "diayn", "--env", "maze/y", "--out", str(c.tmp / "new"), *TINY_RUN]


@case("permission-error-while-writing", 2, "Permission denied", run=True)
def _(c):
    run = c.run()
    figures = c.tmp / "figures"

    def refuse(path, write, sync=False):
        raise PermissionError(13, "Permission denied", str(path))
    c.monkeypatch.setattr(rundir, "replace_atomically", refuse)
    c.monkeypatch.setattr("discodance.training.trainer.rundir.replace_atomically", refuse)
    return ["eval", str(run), "--out", str(figures)]


@case("disk-full-during-a-checkpoint", 2, "the disk is full", slow=True)
def _(c):
    from discodance.config import apply_overrides
    from discodance.training import checkpoint
    run = c.config_only(steps=1000, **apply_overrides({}, TINY_RUN[1::2]))

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device", str(run / "checkpoint.npz.new"))
    c.monkeypatch.setattr(checkpoint.np, "savez", full)
    return ["train", "--resume", str(run), "--no-progress"]


@case("ctrl-c-before-the-first-checkpoint", 130, "nothing of this training was saved", slow=True)
def _(c):
    from discodance.training.trainer import Trainer

    def interrupt(self):
        raise KeyboardInterrupt
    c.monkeypatch.setattr(Trainer, "_train_chunk", interrupt)
    return ["train", "--method", "diayn", "--env", "maze/y", "--steps", "2000", "--out", str(c.tmp / "new"),
            "--no-progress", *TINY_RUN]


# ---------------------------------------------------------------------------------------------
def _params():
    for name in CASES:
        marks = ([pytest.mark.xdist_group("trained-run")] if name in NEEDS_RUN else []) + \
                ([pytest.mark.slow] if name in SLOW else [])
        yield pytest.param(name, id=name, marks=marks)


@pytest.mark.parametrize("name", list(_params()))
def test_bad_input_gives_one_line_and_changes_nothing(name, tmp_path, request, monkeypatch, capsys):
    prepare, code, expect = CASES[name]
    c = Case(tmp_path, request, monkeypatch)
    if name in NEEDS_RUN:
        request.getfixturevalue("trained")  # (trained before training is barred below)
    if name not in SLOW:  # a case that wrongly passed its checks would train for hours: it fails instead
        from discodance.training.trainer import Trainer

        def trains(*args, **kwargs):
            raise AssertionError(f"{name} began to train")
        monkeypatch.setattr(Trainer, "train", trains)
        monkeypatch.setattr("discodance.sweep.LocalBackend._start", trains)
    argv = prepare(c)
    before = snapshot(c.watched)
    c.saved = {p: Path(p).read_bytes() for p in before if Path(p).name in rundir.TABLES}
    capsys.readouterr()
    assert main(argv) == code
    err = capsys.readouterr().err
    # (what a training prints as it starts, its folder, is progress: the faults after it count)
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(("run directory: ", "resuming "))
             and "starting it again from env step 0" not in line]
    assert len(lines) == 1 and lines[0].startswith("discodance: ") and "Traceback" not in err, err
    assert expect in lines[0], lines[0]
    after = snapshot(c.watched)
    if name in SLOW:  # a fault during training: what it had saved is kept; its logs grew meanwhile
        grown = {p for p in before if after.get(p) != before[p] and Path(p).name in rundir.TABLES}
        assert all(Path(p).read_bytes().startswith(c.saved[p]) for p in grown)
        before, after = ({p: h for p, h in files.items() if p not in grown and f"/{rundir.TENSORBOARD}/" not in p}
                         for files in (before, after))
    created = {path for path in after if path not in before}
    assert {path: after[path] for path in before} == before, "a file was changed"
    # what a failing command may leave: nothing of a run (at most an empty folder, or a new run's
    # config where the failure came after its start, as a Ctrl-C does); a command that skipped a
    # broken run and went on: its own output
    if code == 0:
        created = {p for p in created if tmp_path / "tables" not in Path(p).parents}
    if name in SLOW:
        created = {p for p in created if Path(p).name not in rundir.TABLES + (rundir.CONFIG, rundir.PROVENANCE)}
    assert not created, created


def test_the_corpus_is_large():
    assert len(CASES) >= 100


# ---------------------------------------------------------------------------------------------
# The reproductions, end to end, and the behaviours that replaced dead ends.
# ---------------------------------------------------------------------------------------------
def test_python_m_in_a_downloaded_run_directory_imports_nothing_from_it(tmp_path):
    """`cd D && python -m discodance.cli eval .` with D's config naming gym/helper:Nope-v0 and a
    helper.py beside it: nothing in D runs, and the message says how to trust the module."""
    run = tmp_path / "download"
    run.mkdir()
    config = json.loads(resolve("maze/y", "diayn").to_json())
    config["env"] = "gym/helper:Nope-v0"
    (run / rundir.CONFIG).write_text(json.dumps(config))
    (run / "helper.py").write_text(HELPER)
    done = subprocess.run([sys.executable, "-m", "discodance.cli", "eval", "."], cwd=run, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2 and "imports the Python module 'helper'" in done.stderr, done.stderr
    assert "--import helper" in done.stderr and not (run / "IMPORTED").exists()


def test_a_sweep_runs_its_runs_without_the_working_directory_on_the_import_path(tmp_path):
    """A sweep's run process starts the CLI with the working directory off the import path, so
    a module lying there (numpy.py in a downloaded folder) is not imported in place of the real one."""
    from discodance import sweep
    (tmp_path / "numpy.py").write_text(HELPER)
    argv = sweep.command(sweep.expand(["diayn"], ["maze/y"], seeds=1, steps=1000)[0], tmp_path / "s", "new")
    assert argv[:2] == [sys.executable, "-c"] and "-m" not in argv
    done = subprocess.run(argv[:3] + ["--help"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "usage: discodance" in done.stdout, done.stderr
    assert not (tmp_path / "IMPORTED").exists()


def test_a_sweep_never_deletes_outside_its_out(tmp_path):
    victim = tmp_path / "victim" / "seeds-0-0"
    victim.mkdir(parents=True)
    (victim / "precious.txt").write_text("keep me")
    out = tmp_path / "runs" / "s"
    assert main(["sweep", "--methods", "nosuch,../../../victim", "--envs", "maze/y", "--seeds", "1", "--steps",
                 "2000", "--out", str(out), "--workers", "1", "--no-progress"]) == 2
    assert (victim / "precious.txt").read_text() == "keep me" and not out.exists()


def test_a_sweep_run_folder_that_resolves_outside_is_refused(tmp_path):
    from discodance import sweep
    spec = sweep.expand(["diayn"], ["maze/y"], seeds=1, steps=1000)[0]
    (tmp_path / "s" / "maze-y").mkdir(parents=True)
    (tmp_path / "outside").mkdir()
    (tmp_path / "s" / "maze-y" / "diayn").symlink_to(tmp_path / "outside")
    with pytest.raises(Exception, match="outside the sweep's folder"):
        spec.run_dir(tmp_path / "s")


def test_a_sweep_skips_a_broken_run_and_goes_on(tmp_path, copy, capsys):
    """A truncated eval.json in one run of a sweep: it is named, left as it is, and the other
    runs of the sweep are read (here: complete, so nothing trains)."""
    from discodance import sweep
    spec = sweep.expand(["disco-dance"], ["maze/bottleneck"], seeds=2, steps=3000)[0]
    good = tmp_path / "s" / spec.relpath
    shutil.copytree(copy, good)
    broken = tmp_path / "s" / "maze-bottleneck" / "disco-dance" / "seeds-2-3"
    shutil.copytree(copy, broken)
    (broken / rundir.EVAL).write_text((broken / rundir.EVAL).read_text()[:30])
    edit_json(broken / rundir.CONFIG, seed=2)
    before = snapshot([broken])
    settings = flatten(json.loads((copy / rundir.CONFIG).read_text()))
    sets = [f"{k}={settings[k]}" for k in ("hidden_dim", "batch_size", "replay_size", "check_every", "seed_steps",
                                           "skills", "max_skills", "guide.growth_threshold", "eval_episodes",
                                           "guide.walk_repeats", "eval_every", "checkpoint_every")]
    result = sweep.run_sweep(sweep.expand(["disco-dance"], ["maze/bottleneck"], seeds=4, seeds_per_run=2, steps=3000,
                                          settings=sets), tmp_path / "s", sweep.LocalBackend(1))
    assert [s.relpath for s in result["skipped"]] == [spec.relpath]
    assert [f[0].first_seed for f in result["failed"]] == [2] and "is not valid JSON" in str(result["failed"][0][2])
    assert "skipping maze-bottleneck/disco-dance/seeds-2-3" in capsys.readouterr().err
    assert snapshot([broken]) == before


def test_a_table_skips_a_broken_run_naming_it(tmp_path, copy, capsys):
    shutil.copytree(copy, tmp_path / "runs" / "good")
    broken = shutil.copytree(copy, tmp_path / "runs" / "broken")
    (broken / rundir.EVAL).write_text("{")
    assert main(["table", str(tmp_path / "runs"), "--out", str(tmp_path / "tables")]) == 0
    err = capsys.readouterr().err
    assert f"skipping {broken}" in err and "is not valid JSON" in err
    assert (tmp_path / "tables" / "others.md").exists() or (tmp_path / "tables" / "table2.md").exists()


@pytest.mark.slow
def test_a_drawn_maze_is_part_of_its_run(tmp_path, monkeypatch, capsys):
    """The map is copied into the run: the run opens from any directory, and an edit of the
    source after the start changes nothing of the run (it once re-read the source, relative to
    the working directory, at every open: a resume trained in the edited maze)."""
    from discodance.training.trainer import open_run
    source = tmp_path / "maps" / "mine.txt"
    source.parent.mkdir()
    source.write_text(GOOD_MAP)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["train", "--env", "maze/../maps/mine.txt", "--method", "diayn", "--steps", "1000", "--out", "run",
                 "--no-progress", *TINY_RUN]) == 0
    run = work / "run"
    assert (run / rundir.MAZE).read_text() == GOOD_MAP
    assert json.loads((run / rundir.CONFIG).read_text())["maze_sha256"] == hashlib.sha256(GOOD_MAP.encode()).hexdigest()
    walls = open_run(run).env.layout.walls
    source.write_text(maze_map(["####", "#S.#", "####"]))  # the source edited: another maze
    monkeypatch.chdir(tmp_path)  # another directory, from which the run's relative path names nothing
    assert np.array_equal(open_run(run).env.layout.walls, walls)
    assert main(["eval", str(run)]) == 0
    assert json.loads((run / rundir.EVAL).read_text())["reachable_buckets"] == \
        rundir.read_table(run / rundir.COVERAGE)[0]["reachable"]


@pytest.mark.slow
def test_no_dead_end_after_a_stop_before_the_first_checkpoint(tmp_path, capsys):
    """A run killed before its first checkpoint (its config.json and nothing else) starts again
    from step 0 under --resume, or under --out with the same settings, saying so."""
    args = ["--method", "diayn", "--env", "maze/y", "--steps", "1000", "--no-progress", *TINY_RUN]
    from discodance.config import apply_overrides
    resolved = resolve("maze/y", "diayn", {"steps": 1000, **apply_overrides({}, TINY_RUN[1::2])})
    for how in ("resume", "out"):
        run = tmp_path / how
        run.mkdir()
        rundir.write_text(run / rundir.CONFIG, json.dumps(json.loads(resolved.to_json())))
        argv = ["train", "--resume", str(run), "--no-progress"] if how == "resume" else ["train", *args, "--out", str(run)]
        assert main(argv) == 0
        assert "has no checkpoint (it stopped before its first): starting it again from env step 0" in \
            capsys.readouterr().err
        assert (run / rundir.EVAL).exists() and (run / rundir.CHECKPOINT).exists()
