"""Sweeps (expansion, skip, resume, failures; local processes and Ray) and the paper's tables."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from discodance import sweep
from discodance.cli import build_parser, main
from discodance.report import panel_groups
from discodance.core import rundir
from discodance.core.errors import ConfigError
from discodance.eval import tables
from discodance.presets import resolve, run_label, settings_changed

from conftest import RUN

# the settings of the smoke runs (test_methods.py), whose compiled programs the sweeps' runs share
TINY = [f"{key}={value}" for key, value in {**RUN, "skills": 4, "max_skills": 4}.items()]


def test_expansion_into_runs_and_seed_groups():
    specs = sweep.expand(["diayn", "disco-dance+no-random-walk"], ["maze/y", "maze/bottleneck"], seeds=7,
                         seeds_per_run=3, steps=1000, settings=["lr=1e-3"])
    assert len(specs) == 2 * 2 * 3
    groups = [(s.first_seed, s.seeds) for s in specs if s.method == "diayn" and s.env == "maze/y"]
    assert groups == [(0, 3), (3, 3), (6, 1)]
    assert str(specs[-1].relpath) == "maze-bottleneck/disco-dance+no-random-walk/seeds-6-6"
    args = specs[0].train_args(Path("out"))
    assert args[args.index("--seeds") + 1] == "3" and "seed=0" in args and "lr=1e-3" in args
    with pytest.raises(ConfigError, match="unknown setting"):
        sweep.expand(["diayn"], ["maze/y"], 1, settings=["learning_rate=1"])
    with pytest.raises(ConfigError, match="unknown variant"):
        sweep.expand(["diayn+nope"], ["maze/y"], 1)


def test_first_seed_starts_the_seed_groups_later():
    specs = sweep.expand(["diayn"], ["maze/y"], seeds=3, seeds_per_run=2, first_seed=3)
    assert [(s.first_seed, s.seeds) for s in specs] == [(3, 2), (5, 1)]
    assert [str(s.relpath) for s in specs] == ["maze-y/diayn/seeds-3-4", "maze-y/diayn/seeds-5-5"]
    assert "seed=5" in specs[1].train_args(Path("out"))
    parsed = build_parser().parse_args(["sweep", "--methods", "diayn", "--envs", "maze/y", "--out", "x",
                                            "--seeds", "1", "--first-seed", "3"])
    assert parsed.first_seed == 3 and build_parser().parse_args(
        ["sweep", "--methods", "diayn", "--envs", "maze/y", "--out", "x"]).first_seed == 0
    with pytest.raises(ConfigError, match="--first-seed"):
        sweep.expand(["diayn"], ["maze/y"], 1, first_seed=-1)


def test_run_state(tmp_path):
    run = tmp_path / "run"
    assert sweep.run_state(run) == "new"
    run.mkdir()
    (run / "config.json").write_text(json.dumps({"steps": 1000}))
    (run / "checkpoint.npz").write_bytes(b"x")
    assert sweep.run_state(run) == "resume"
    (run / "eval.json").write_text(json.dumps({"env_steps": [500, 1000]}))
    assert sweep.run_state(run) == "resume"  # one seed short of its budget
    (run / "eval.json").write_text(json.dumps({"env_steps": [1000, 1000]}))
    assert sweep.run_state(run) == "done"
    assert sweep.run_state(run, steps=1000) == "done"
    assert sweep.run_state(run, steps=5000) == "resume"  # a higher budget continues the finished run
    (run / "checkpoint.npz").unlink()
    with pytest.raises(ConfigError, match="no checkpoint to continue from"):
        sweep.run_state(run, steps=5000)  # never restarted from scratch over finished results
    assert (run / "eval.json").exists()


def test_a_sweep_refuses_a_run_folder_made_with_other_settings(tmp_path):
    """A run's folder names its method and seeds only: a sweep with other --set settings must not
    skip it as done, continue it or clear it."""
    spec = sweep.expand(["disco-dance"], ["maze/s"], seeds=1, steps=1000)[0]
    run = tmp_path / spec.relpath
    run.mkdir(parents=True)
    made = resolve("maze/s", "disco-dance", {"skills": 20, "steps": 1000}).to_dict()
    (run / "config.json").write_text(json.dumps(made))
    (run / "eval.json").write_text(json.dumps({"env_steps": [1000]}))
    with pytest.raises(ConfigError, match=r"trained with skills=20, but this sweep asks for the preset's settings"):
        sweep._prepare(spec, tmp_path)
    same = sweep.expand(["disco-dance"], ["maze/s"], seeds=1, steps=1000, settings=["skills=20"])[0]
    assert sweep._prepare(same, tmp_path) == "done"
    other = sweep.expand(["disco-dance"], ["maze/s"], seeds=1, steps=1000, settings=["skills=25"])[0]
    with pytest.raises(ConfigError, match="asks for skills=25"):
        sweep._prepare(other, tmp_path)
    assert (run / "eval.json").exists()  # nothing cleared


def test_a_sweep_leaves_a_run_another_process_is_training_to_it(tmp_path, capsys):
    """Two sweeps over one folder: a run whose lock is held is neither restarted (a run that has
    not written its first checkpoint looks like a crashed one) nor started twice."""
    spec = sweep.expand(["diayn"], ["maze/s"], seeds=1, steps=1000)[0]
    run = tmp_path / spec.relpath
    run.mkdir(parents=True)
    (run / "config.json").write_text(json.dumps(resolve("maze/s", "diayn", {"steps": 1000}).to_dict()))
    started = []

    class Recording:
        def run(self, jobs, on_event):
            started.extend(jobs)
            return {}

    held = rundir.RunLock(run).acquire()  # (flock: a second open file conflicts, in this process too)
    try:
        assert rundir.lock_holder(run).startswith(f"pid {os.getpid()} on host")
        assert sweep._prepare(spec, tmp_path) == "busy"
        result = sweep.run_sweep([spec], tmp_path, Recording(), progress=False)
        assert result["busy"] == [spec] and not started
        assert main(["sweep", "--methods", "diayn", "--envs", "maze/s", "--seeds", "1", "--steps", "1000",
                     "--out", str(tmp_path), "--no-progress"]) == 0
        assert f"in use by another process, left to it: {spec.relpath}" in capsys.readouterr().out
        assert (run / "config.json").exists()
    finally:
        held.release()
    assert rundir.lock_holder(run) is None
    # its holder gone, no checkpoint: it resumes from step 0 (train --resume restarts it), nothing deleted
    assert sweep._prepare(spec, tmp_path) == "resume" and (run / "config.json").exists()


def test_a_run_two_sweeps_reach_at_once_is_started_by_the_first_to_claim_it(tmp_path, monkeypatch, capsys):
    """A sweep claims a run as its turn comes (a lock on its log, which the run's process keeps
    as its stdout), not when it plans: one another sweep claimed after this one planned is left
    to it as busy, one completed meanwhile is skipped, and neither is started or reported failed."""
    first, claimed_elsewhere, finished_meanwhile = sweep.expand(["diayn"], ["maze/s"], seeds=3, seeds_per_run=1,
                                                                steps=1000)
    started, holder = [], {}

    def command(spec, sweep_dir, state, cpu=None):
        started.append(spec)
        # while the first run starts, another sweep claims the second run and the third completes
        holder["log"] = rundir.claim(sweep.log_path(claimed_elsewhere, sweep_dir))
        done = Path(sweep_dir) / finished_meanwhile.relpath
        done.mkdir(parents=True)
        (done / "config.json").write_text(json.dumps(resolve("maze/s", "diayn", {"steps": 1000}).to_dict()))
        (done / "eval.json").write_text(json.dumps({"env_steps": [1000]}))
        return [sys.executable, "-c", "pass"]

    monkeypatch.setattr(sweep, "command", command)
    try:
        result = sweep.run_sweep([first, claimed_elsewhere, finished_meanwhile], tmp_path,
                                 sweep.LocalBackend(workers=1), progress=False)
        assert started == [first] and not result["failed"]
        assert result["busy"] == [claimed_elsewhere] and result["skipped"] == [finished_meanwhile]
        assert result["done"] == [first, finished_meanwhile]
        # a sweep planning now sees the claim: the run is busy before its turn, too
        assert sweep._prepare(claimed_elsewhere, tmp_path) == "busy"
        assert sweep._advance_as_ray_task(claimed_elsewhere, str(tmp_path), str(tmp_path / ".stop")) == "busy"
    finally:
        holder["log"].close()
    assert sweep._prepare(claimed_elsewhere, tmp_path) == "new"


def test_a_claim_lasts_as_long_as_the_process_that_inherited_it(tmp_path):
    path = tmp_path / "run.log"
    log = rundir.claim(path)
    child = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdout=log,
                             stdin=subprocess.PIPE)
    log.close()  # the sweep's own copy gone (its process killed, say): the run's keeps the claim
    try:
        assert rundir.claimed(path) and rundir.claim(path) is None
    finally:
        child.communicate(b"")
    assert not rundir.claimed(path)
    rundir.claim(path).close()


def test_a_file_system_that_cannot_lock_is_named_not_taken_for_a_busy_run(tmp_path, monkeypatch):
    import errno
    import fcntl

    def no_locks(fd, operation):
        raise OSError(errno.ENOLCK, os.strerror(errno.ENOLCK))

    monkeypatch.setattr(fcntl, "flock", no_locks)
    for attempt in (lambda: rundir.claim(tmp_path / "run.log"), lambda: rundir.RunLock(tmp_path).acquire()):
        with pytest.raises(rundir.RunLocked, match="cannot lock .*supports flock"):
            attempt()


def test_settings_changed_from_the_preset():
    preset = resolve("maze/y", "disco-dance").to_dict()
    assert settings_changed(preset) == {} and run_label(preset) == "disco-dance"
    # the budget, seeds and how often it evaluates or saves say nothing about what a run learns
    kept = {**preset, "steps": 123, "seed": 4, "seeds": 2, "eval_every": 7, "checkpoint_every": 9}
    assert settings_changed(kept) == {}
    changed = resolve("maze/y", "disco-dance", {"skills": 20, "epsilon": 0.3}).to_dict()
    assert settings_changed(changed) == {"skills": 20, "guide.epsilon": 0.3}
    assert run_label(changed) == "disco-dance (guide.epsilon=0.3, skills=20)"
    # a variant's own settings are its preset; a field a run predates counts as the preset's
    walk = resolve("maze/y", "disco-dance+walk-0.5").to_dict()
    assert run_label(walk) == "disco-dance+walk-0.5"
    assert run_label({"env": "maze/y", "method": "diayn", "variant": "", "skills": 20}) == "diayn (skills=20)"


def test_run_spec_budget_is_the_preset_unless_given():
    given, preset = sweep.expand(["diayn"], ["maze/y"], seeds=1, steps=300)[0], sweep.expand(["diayn"], ["maze/y"], 1)[0]
    assert given.budget() == 300 and preset.budget() == 2_000_000
    assert sweep.expand(["diayn"], ["maze/bottleneck"], 1, settings=["steps=70"])[0].budget() == 70


@pytest.mark.slow
def test_local_sweep_skips_resumes_extends_and_reports_failures(tmp_path, capsys):
    out = tmp_path / "sweep"
    base = ["sweep", "--methods", "diayn", "--envs", "maze/y", "--steps", "1000", "--out", str(out),
            "--no-progress", "--seeds-per-run", "1"] + [x for s in TINY for x in ("--set", s)]
    assert main(base + ["--seeds", "1"]) == 0
    runs = sorted(p.parent for p in out.rglob("eval.json"))
    assert [str(r.relative_to(out)) for r in runs] == ["maze-y/diayn/seeds-0-0"]
    assert "1 of 1 runs complete (0 already were)" in capsys.readouterr().out
    # more seeds: only the new seed group runs, a complete run is skipped
    stamp = (out / "maze-y/diayn/seeds-0-0/eval.json").stat().st_mtime
    assert main(base + ["--seeds", "2"]) == 0
    assert "2 of 2 runs complete (1 already were)" in capsys.readouterr().out
    assert (out / "maze-y/diayn/seeds-0-0/eval.json").stat().st_mtime == stamp
    assert (out / "maze-y/diayn/seeds-1-1/eval.json").exists()
    # an interrupted run (checkpoint, no final eval) is resumed
    (out / "maze-y/diayn/seeds-1-1/eval.json").unlink()
    assert main(base + ["--seeds", "2"]) == 0
    assert "2 of 2 runs complete (1 already were)" in capsys.readouterr().out
    assert (out / "maze-y/diayn/seeds-1-1/eval.json").exists()
    # a higher --steps continues the finished runs from their checkpoints
    longer = ["2000" if arg == "1000" else arg for arg in base]
    assert main(longer + ["--seeds", "1"]) == 0
    assert "1 of 1 runs complete (0 already were)" in capsys.readouterr().out
    for run in ("maze-y/diayn/seeds-0-0",):
        assert json.loads((out / run / "eval.json").read_text())["env_steps"][0] >= 2000
        assert json.loads((out / run / "config.json").read_text())["steps"] == 2000
    # a run that fails is reported with its log; the others still run
    bad = ["sweep", "--methods", "diayn,smm", "--envs", "maze/y", "--steps", "1000", "--seeds", "1",
           "--out", str(tmp_path / "bad"), "--no-progress", "--set", "update_every=1000"]
    assert main(bad) == 1
    text = capsys.readouterr().out
    assert "2 failed" in text and "maze-y/diayn/seeds-0-0.log" in text
    assert "update_every=1000 exceeds the episode length" in (tmp_path / "bad/maze-y/diayn/seeds-0-0.log").read_text()
    # tables and figures from the sweep
    assert main(["table", str(out)]) == 0
    assert "DIAYN" in (out / "table1.md").read_text() and "\\toprule" in (out / "table1.tex").read_text()
    assert not (out / "table2.md").exists()  # no runs on Bottleneck
    # the tiny settings are not the paper's preset: these runs are listed apart, not in its cells
    assert "| DIAYN | – |" in (out / "table1.md").read_text()
    assert "| diayn (batch_size=32, " in (out / "others.md").read_text()
    assert main(["plot", str(out)]) == 0
    assert (out / "coverage-maze-y.png").exists() and (out / "skills-maze-y.png").exists()
    # a seed that cannot be drawn (no rollouts, no checkpoint) gives its panel to the next seed
    for stale in [out / "skills-maze-y.png", *(out / "maze-y/diayn/seeds-0-0").glob("*.npz")]:
        stale.unlink()
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0
    assert (out / "skills-maze-y.png").exists() and "left out" not in capsys.readouterr().err
    # when no seed can be drawn, the figure is not written and each seed says why
    for stale in [out / "skills-maze-y.png", *(out / "maze-y/diayn/seeds-1-1").glob("*.npz")]:
        stale.unlink()
    assert main(["plot", str(out)]) == 0
    assert not (out / "skills-maze-y.png").exists()
    assert capsys.readouterr().err.count("left out of the skills figure") == 2


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["local", "ray"])
def test_stopping_a_sweep_checkpoints_the_running_run_and_starts_no_more(tmp_path, backend):
    """Local: SIGTERM to the sweep, as a job scheduler sends. Ray: Ctrl-C in the terminal, which
    reaches the whole process group (driver and the local Ray instance); the run must still get
    exactly one interrupt, through the driver's stop file."""
    if backend == "ray":
        pytest.importorskip("ray")
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "discodance.cli", "sweep", "--methods", "diayn", "--envs", "maze/y", "--seeds", "2",
           "--seeds-per-run", "1", "--workers", "1", "--steps", "10000000", "--out", str(out), "--no-progress",
           "--backend", backend]
    proc = subprocess.Popen(cmd + [x for s in TINY for x in ("--set", s)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    first, second = out / "maze-y/diayn/seeds-0-0", out / "maze-y/diayn/seeds-1-1"
    deadline = time.time() + 600
    while not (first / "checkpoint.npz").exists():
        assert proc.poll() is None and time.time() < deadline, proc.communicate()[0]
        time.sleep(0.5)
    time.sleep(1)  # let the first checkpoint's write finish
    before = (first / "checkpoint.npz").stat().st_mtime
    if backend == "local":
        proc.send_signal(signal.SIGTERM)
    else:
        os.killpg(proc.pid, signal.SIGINT)
    text = proc.communicate(timeout=300)[0]
    assert proc.returncode == 130, text
    assert "sweep interrupted: 1 running run(s) stopped" in text
    # the run got one interrupt, wrote a checkpoint at the end of its chunk, and ended before the sweep did
    log = (out / "maze-y/diayn/seeds-0-0.log").read_text()
    assert "finishing this chunk and writing a checkpoint" in log and "discodance: interrupted" in log
    assert log.count("finishing this chunk") == 1  # one interrupt, not two
    assert (first / "checkpoint.npz").stat().st_mtime > before
    assert sweep.run_state(first) == "resume"
    assert not second.exists()  # the pending run was never started
    assert not list(out.glob(".stop-*"))  # the Ray driver's stop file is cleaned up


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:os.fork")  # Ray starts its processes by fork + exec
def test_ray_backend_on_a_local_instance(tmp_path):
    ray = pytest.importorskip("ray")
    specs = sweep.expand(["diayn"], ["maze/w"], seeds=1, steps=1000, settings=TINY)
    try:
        result = sweep.run_sweep(specs, tmp_path, sweep.RayBackend(workers=1), progress=False)
    finally:
        ray.shutdown()
    assert len(result["done"]) == 1 and not result["failed"]
    summary = json.loads((tmp_path / "maze-w/diayn/seeds-0-0/eval.json").read_text())
    assert summary["env_steps"][0] >= 1000


# ---- the tables' maths ------------------------------------------------------------------
def fake_run(root, env, method, variant, coverage, steps, first_seed=0, **settings):
    run = root / env.replace("/", "-") / (method + (f"+{variant}" if variant else "")) / f"seeds-{len(list(root.rglob('*')))}"
    run.mkdir(parents=True)
    # a run made today records the growth rule it ran (one made before these settings ran the paper's)
    rule = {k: v for k, v in resolve(env, method).to_flat().items()
            if k in ("guide.growth_compare", "guide.convergence_test", "guide.growth_count", "guide.stall_steps")}
    config = {"env": env, "method": method, "variant": variant, "steps": steps, **rule, **settings}
    (run / "config.json").write_text(json.dumps(config))
    seeds = list(range(first_seed, first_seed + len(coverage)))
    (run / "eval.json").write_text(json.dumps({"seeds": seeds, "coverage": coverage, "env_steps": [steps] * len(coverage)}))
    return run


def test_table_cells_means_bold_and_marks(tmp_path):
    fake_run(tmp_path, "maze/bottleneck", "disco-dance", "", [90.0, 80.0], 5_000_000)
    fake_run(tmp_path, "maze/bottleneck", "disco-dance", "", [70.0], 5_000_000, first_seed=2)  # a second seed group
    fake_run(tmp_path, "maze/bottleneck", "diayn", "", [50.0, 54.0, 52.0], 1_000_000)  # a smaller budget
    fake_run(tmp_path, "maze/bottleneck", "disco-dance", "no-random-walk", [60.0, 62.0], 5_000_000)
    fake_run(tmp_path, "maze/y", "smm", "", [80.0, 80.0], 2_000_000)
    fake_run(tmp_path, "maze/y", "aps", "", [80.0, 80.0], 2_000_000)  # a tie for the best mean
    cells = tables.collect(tmp_path)
    dd = cells[("bottleneck", "disco-dance")]
    assert dd.coverage == [90.0, 80.0, 70.0] and dd.stats == pytest.approx((80.0, 10.0))
    assert not dd.short and cells[("bottleneck", "diayn")].short
    md = tables.table1(cells)
    row = {line.split(" | ")[0].strip("| "): line for line in md.splitlines()[2:]}
    assert "**80.0 ± 10.0** [3]" in row["DISCO-DANCE"] and "86.3 ± 17.0" in row["DISCO-DANCE"]
    assert "52.0 ± 2.0† [3, 1M]" in row["DIAYN"] and "**" not in row["DIAYN"].split("|")[10]
    assert "**80.0 ± 0.0** [2]" in row["SMM"] and "**80.0 ± 0.0** [2]" in row["APS"]  # ties are all bold
    assert row["UPSIDE"].count("–") == 5  # no runs: every ours-cell marked
    t2 = tables.table2(cells)
    assert "DISCO-DANCE w/o random walk | 61.0 ± 1.4 [2] | 70.3 ± 10.7" in t2
    assert "\\textbf{80.0 $\\pm$ 10.0} [3]" in tables.table2(cells, latex=True)


def test_the_ant_tables_name_the_cpu_preset_and_mark_its_budget(tmp_path):
    cpu = {"hidden_dim": 128, "batch_size": 128, "replay_size": 300_000, "eval_every": 50_000}
    fake_run(tmp_path, "ant/pi", "disco-dance", "cpu", [20.0, 24.0], 300_000, **cpu)
    fake_run(tmp_path, "ant/pi", "lsd-disco", "cpu", [30.0, 30.0, 33.0], 300_000, **cpu)
    fake_run(tmp_path, "ant/u", "diayn", "cpu", [40.0], 300_000, **cpu)
    fake_run(tmp_path, "dmc/cheetah_run", "diayn", "cpu", [None, None], 300_000, **cpu)  # no coverage on DMC
    fake_run(tmp_path, "ant/u", "random", "cpu", [27.0, 25.0], 300_000, **cpu)  # the floor, beside them
    cells = tables.collect(tmp_path)
    assert not any(env.startswith("dmc/") for env, _ in cells)
    t1b = tables.table1b(cells)
    row = {line.split(" | ")[0].strip("| "): line for line in t1b.splitlines()[2:]}
    assert "**22.0 ± 2.8**† [2, 300k]" in row["DISCO-DANCE (cpu preset)"] and "39.0 ± 4.8" in row["DISCO-DANCE (cpu preset)"]
    assert "**40.0**† [1, 300k]" in row["DIAYN (cpu preset)"] and "SMM (cpu preset)" not in row  # no SMM runs
    assert "26.0 ± 1.4† [2, 300k]" in row["uniform random actions (cpu preset)"]
    t3 = tables.table3(cells)
    assert "LSD + r_guide (cpu preset) | **31.0 ± 1.7**† [3, 300k] | 45.8 ± 3.3" in t3
    assert "DIAYN (cpu preset)" not in t3  # its only run is on U
    assert tables.others(cells) is None and tables.table1b({}) is None
    assert tables.table1(cells) is None and tables.table2(cells) is None  # no 2D-maze runs


def test_methods_beyond_the_papers_table_get_rows_marked_as_such(tmp_path):
    fake_run(tmp_path, "maze/y", "metra", "", [95.0, 93.0], 2_000_000)
    fake_run(tmp_path, "maze/y", "metra-disco", "", [90.0], 2_000_000)
    fake_run(tmp_path, "maze/y", "diayn", "", [70.0], 2_000_000)
    fake_run(tmp_path, "maze/y", "metra", "", [50.0], 2_000_000, first_seed=5, skills=10)  # changed: not the row's
    cpu = {"hidden_dim": 128, "batch_size": 128, "replay_size": 300_000, "eval_every": 50_000}
    fake_run(tmp_path, "ant/pi", "metra", "cpu", [30.0, 32.0], 300_000, **cpu)
    cells = tables.collect(tmp_path)
    row = {line.split(" | ")[0].strip("| "): line.split(" | ") for line in tables.table1(cells).splitlines()[2:]}
    beyond = "METRA (not in the paper's table)", "METRA + guide (not in the paper's table)"
    assert row[beyond[0]][3:5] == ["**94.0 ± 1.4** [2]", "–"]  # Y: ours, and no paper number
    assert row[beyond[1]][3] == "90.0 [1]" and row["DIAYN"][3:5] == ["70.0 [1]", "69.8 ± 5.4"]
    assert set(row) - set(beyond) == {
        "DIAYN", "SMM", "APS", "DISDAIN", "UPSIDE", "DISCO-DANCE", "DISCO-DANCE (the paper's text of the growth rule)"}
    assert "| metra (skills=10) |" in tables.others(cells)  # changed settings stay a cell of their own
    t1b = {line.split(" | ")[0].strip("| "): line for line in tables.table1b(cells).splitlines()[2:]}
    assert "**31.0 ± 1.4**† [2, 300k]" in t1b["METRA (cpu preset) (not in the paper's table)"]
    assert beyond[0] not in t1b  # no runs at the paper's preset: no row
    assert t1b["DIAYN"].count("–") == 3  # the paper's rows stay, ours empty where not run


def test_table_keeps_runs_with_changed_settings_out_of_the_preset_cell(tmp_path):
    fake_run(tmp_path, "maze/s", "disco-dance", "", [60.0, 62.0], 2_000_000, skills=10)  # the preset's value
    fake_run(tmp_path, "maze/s", "disco-dance", "", [80.0, 90.0], 2_000_000, first_seed=5, skills=20)
    fake_run(tmp_path, "maze/s", "disco-dance", "release", [70.0], 2_000_000)
    fake_run(tmp_path, "maze/y", "diayn", "", [50.0], 2_000_000)
    fake_run(tmp_path, "maze/s", "disco-dance", "", [40.0], 2_000_000, first_seed=7, priority_floor=0.3)
    mean_action = fake_run(tmp_path, "maze/s", "disco-dance", "", [95.0], 2_000_000, first_seed=9)
    summary = json.loads((mean_action / "eval.json").read_text())  # re-evaluated in place, another protocol
    (mean_action / "eval.json").write_text(json.dumps({**summary, "deterministic": True, "eval_episodes": 5}))
    cells = tables.collect(tmp_path)
    assert cells[("s", "disco-dance")].coverage == [60.0, 62.0]
    assert tables.collect(tmp_path, actions="policy-mean")[("s", "disco-dance")].coverage == [95.0]  # its column
    assert cells[("s", "disco-dance (skills=20)")].coverage == [80.0, 90.0]
    assert "**61.0 ± 1.4** [2]" in tables.table1(cells) and "85.0 ± 7.1" not in tables.table1(cells)
    md = tables.others(cells)
    rows = {line.split(" | ")[0].strip("| "): line for line in md.splitlines()[2:]}
    assert md.splitlines()[0] == "| method | S |"  # only the mazes these runs are on; ours only
    assert set(rows) == {"disco-dance (skills=20)", "disco-dance+release", "disco-dance (priority_floor=0.3)"}
    assert "**85.0 ± 7.1** [2]" in rows["disco-dance (skills=20)"] and "70.0 [1]" in rows["disco-dance+release"]
    latex = tables.others(cells, latex=True)
    assert "\\begin{tabular}{lr}" in latex
    # the labels' underscores are LaTeX's subscript character: escaped, or the .tex does not compile
    assert "disco-dance (priority\\_floor=0.3)" in latex and not re.search(r"(?<!\\)_", latex)
    assert tables.others({key: cells[key] for key in [("s", "disco-dance"), ("y", "diayn")]}) is None


def test_table_shows_sampled_and_policy_mean_side_by_side_at_the_episode_horizon(tmp_path):
    both = fake_run(tmp_path, "maze/w", "aps", "", [90.0, 80.0], 2_000_000)
    summary = json.loads((both / "eval.json").read_text())
    protocols = {"sampled": {"coverage": [90.0, 80.0]}, "policy-mean": {"coverage": [70.0, 74.0]}}
    (both / "eval.json").write_text(json.dumps({**summary, "protocols": protocols}))
    # an UPSIDE run from before the one protocol: whole executions, then cut to the episode length
    old = fake_run(tmp_path, "maze/w", "upside", "", [99.0, 97.0], 2_000_000)
    whole = tables.collect(tmp_path)
    assert whole[("w", "upside [whole executions]")].coverage == [99.0, 97.0] and ("w", "upside") not in whole
    summary = json.loads((old / "eval.json").read_text())
    cut = {"sampled": {"coverage": [95.0, 93.0], "horizon": "episode"}}
    (old / "eval.json").write_text(json.dumps({**summary, "protocols": cut}))
    sampled, mean = tables.collect(tmp_path), tables.collect(tmp_path, actions="policy-mean")
    assert sampled[("w", "upside")].coverage == [95.0, 93.0] and ("w", "upside") not in mean
    assert mean[("w", "aps")].coverage == [70.0, 74.0]
    md = tables.table1(sampled, mean_cells=mean)
    header = md.splitlines()[0].split(" | ")
    assert header[7:10] == ["W (ours)", "W (ours, policy mean)", "W (paper)"]
    row = {line.split(" | ")[0].strip("| "): line.split(" | ") for line in md.splitlines()[2:]}
    assert row["APS"][7:10] == ["85.0 ± 7.1 [2]", "72.0 ± 2.8 [2]", "81.5 ± 11.3"]
    assert row["UPSIDE"][7:9] == ["**94.0 ± 1.4** [2]", "–"]


def test_table_at_one_budget_from_coverage_csv(tmp_path):
    """--at reads each seed's evaluation for the budget (the first at or after it), finished or not."""
    run = tmp_path / "long"
    run.mkdir()
    (run / "config.json").write_text(json.dumps({"env": "maze/bottleneck", "method": "diayn", "steps": 5_000_000}))
    (run / "coverage.csv").write_text("chunk,seed,env_steps,coverage,buckets,reachable\n"
                                      "1,0,100000,40.0,40,100\n1,1,100000,44.0,44,100\n"
                                      "2,0,200000,46.0,46,100\n2,1,200000,50.0,50,100\n"
                                      "3,0,300000,99.0,99,100\n3,1,300000,99.0,99,100\n")
    short = tmp_path / "short"  # stopped at 100k: counted at 100k, and its budget says so
    short.mkdir()
    (short / "config.json").write_text(json.dumps({"env": "maze/bottleneck", "method": "smm", "steps": 500_000}))
    (short / "coverage.csv").write_text("chunk,seed,env_steps,coverage,buckets,reachable\n1,0,100000,30.0,30,100\n")
    cells = tables.collect(tmp_path, at=200_000)
    assert cells[("bottleneck", "diayn")].coverage == [46.0, 50.0]
    assert cells[("bottleneck", "diayn")].env_steps == 200_000
    assert cells[("bottleneck", "smm")].env_steps == 100_000
    md = tables.table1(cells)
    assert "**48.0 ± 2.8**† [2, 200k]" in md and "30.0† [1, 100k]" in md
    assert "200,000 env steps" in tables.note(200_000)
    assert tables.collect(tmp_path) == {}  # no eval.json: no finished runs


def test_table_counts_a_seed_found_twice_once_at_its_longest_run(tmp_path):
    """The same seeds trained again in a new --out (e.g. a longer run) are one seed each, not two."""
    fake_run(tmp_path / "old", "maze/y", "diayn", "", [60.0, 62.0], 600_000)
    fake_run(tmp_path / "new", "maze/y", "diayn", "", [70.0, 72.0], 2_000_000)
    fake_run(tmp_path / "new", "maze/y", "diayn", "", [50.0], 600_000, first_seed=2)
    cells = tables.collect(tmp_path)
    cell = cells[("y", "diayn")]
    assert cell.by_seed == {0: (2_000_000, 70.0), 1: (2_000_000, 72.0), 2: (600_000, 50.0)}
    assert cell.env_steps == 600_000 and cell.stats == pytest.approx((64.0, 12.166), abs=1e-3)
    assert "**64.0 ± 12.2**† [3, 600k–2M]" in tables.table1(cells)  # a mix says so


def test_table_at_a_budget_reads_a_seed_twice_trained_from_its_furthest_run(tmp_path):
    """Read at 500k, seed 0 of a 600k run (evaluated at 501k) and of a 2M run (at 500.4k) is
    the 2M run's, as at every other budget: not whichever evaluation lies a few steps later."""
    for name, rows in (("short", [(501_000, 60.0), (601_000, 61.0)]),
                       ("long", [(500_400, 80.0), (1_000_800, 90.0), (2_000_010, 95.0)])):
        run = tmp_path / name / "maze-y/diayn/seeds-0-0"
        run.mkdir(parents=True)
        (run / "config.json").write_text(json.dumps({"env": "maze/y", "method": "diayn", "steps": rows[-1][0]}))
        (run / "coverage.csv").write_text("chunk,seed,env_steps,coverage,buckets,reachable\n" + "".join(
            f"{i},0,{steps},{cov},0,68\n" for i, (steps, cov) in enumerate(rows)))
    assert tables.collect(tmp_path, at=500_000)[("y", "diayn")].by_seed == {0: (500_400, 80.0)}
    assert tables.collect(tmp_path, at=600_000)[("y", "diayn")].by_seed == {0: (1_000_800, 90.0)}


def test_cells_more_than_one_paper_std_off_are_listed_with_welchs_test(tmp_path, capsys):
    fake_run(tmp_path, "maze/w", "diayn", "", [80.0, 82.0, 84.0], 2_000_000)   # 82 against 71.5 +- 5.1
    fake_run(tmp_path, "maze/y", "smm", "", [89.0, 90.0], 2_000_000)           # 89.5 against 89.2 +- 5.8
    fake_run(tmp_path, "maze/empty", "diayn", "", [100.0, 100.0, 99.0], 2_000_000)  # the paper's has no spread
    fake_run(tmp_path, "maze/s", "disco-dance", "", [50.0], 500_000)           # one seed, short of the budget
    fake_run(tmp_path, "maze/s", "diayn", "", [40.0, 41.0], 2_000_000, skills=20)  # no paper cell: not listed
    mean = fake_run(tmp_path, "maze/y", "aps", "", [92.0, 92.0], 2_000_000)    # within the paper's sampled
    summary = json.loads((mean / "eval.json").read_text())
    protocols = {"sampled": {"coverage": [92.0, 92.0]}, "policy-mean": {"coverage": [70.0, 72.0]}}
    (mean / "eval.json").write_text(json.dumps({**summary, "protocols": protocols}))
    gaps = tables.paper_gaps(tables.collect(tmp_path), tables.collect(tmp_path, actions="policy-mean"))
    found = {(g.column, g.row, g.actions): g for g in gaps}
    assert set(found) == {("W", "DIAYN", "sampled"), ("Empty", "DIAYN", "sampled"), ("S", "DISCO-DANCE", "sampled"),
                          ("Y", "APS", "policy-mean")}
    w = found[("W", "DIAYN", "sampled")]
    assert w.in_paper_stds == pytest.approx(10.5 / 5.1)
    # Welch by hand: t = 10.5 / sqrt(2^2 / 3 + 5.1^2 / 10) = 5.294, df = (v1 + v2)^2 / (v1^2 / 2 + v2^2 / 9) = 9.4
    assert w.test.t == pytest.approx(10.5 / (4 / 3 + 5.1 ** 2 / 10) ** 0.5)
    assert found[("Empty", "DIAYN", "sampled")].in_paper_stds == -float("inf")
    assert found[("S", "DISCO-DANCE", "sampled")].test is None
    md = tables.gaps_table(gaps)
    assert "| Table 1(a) | W, DIAYN | sampled | 82.0 ± 2.0 [3] | 71.5 ± 5.1 | +2.1 | t = 5.29 (df 9.4), p < 0.001 |" in md
    assert "| S, DISCO-DANCE | sampled | 50.0† [1, 500k] | 88.5 ± 6.5 | -6.0 | one seed: no test |" in md  # the paper: 6.45
    assert "| Empty, DIAYN | sampled | 99.7 ± 0.6 [3] | 100.0 ± 0.0 | -∞ |" in md
    assert tables.gaps_table([]) is None
    assert main(["table", str(tmp_path), "--out", str(tmp_path / "t")]) == 0
    assert (tmp_path / "t/gaps.md").read_text().startswith(md)


def test_table_step_labels_have_three_significant_figures():
    assert [tables._steps(n) for n in (5_000_000, 1_500_000, 500_000, 213_500, 200_010, 104_220)] == \
        ["5M", "1.5M", "500k", "214k", "200k", "104k"]


def test_panel_groups_keep_sweep_order_and_sort_seeds():
    runs = [{"method": "smm", "first_seed": 0}, {"method": "diayn", "first_seed": 3},
            {"method": "smm", "first_seed": 1}, {"method": "diayn", "first_seed": 0}]
    groups = panel_groups(runs, lambda run: run["method"])
    assert [[(r["method"], r["first_seed"]) for r in g] for g in groups] == [
        [("smm", 0), ("smm", 1)], [("diayn", 0), ("diayn", 3)]]
