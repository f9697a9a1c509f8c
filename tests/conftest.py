"""Test settings that make compile-heavy tests affordable on a small CPU machine.

Set before JAX starts, and inherited by the subprocesses tests start:
* each xdist worker runs on one core of its own (one process per core is fastest, and XLA
  sizes its thread pool from the process's CPUs);
* XLA compiles at backend optimisation level 0: programs compile about 3x faster and run
  slower, which suits tiny trainings; the tests check behaviour, not speed;
* JAX's persistent compilation cache, fresh for each session and shared by its workers and
  subprocesses, so a program compiled once (the same tiny configuration trained by several
  tests) is loaded from disk afterwards.
"""

import os
import shutil
import tempfile

import pytest

if "PYTEST_XDIST_WORKER" not in os.environ:  # the session's first process: workers inherit the cache
    os.environ["JAX_COMPILATION_CACHE_DIR"] = tempfile.mkdtemp(prefix="discodance-test-jax-cache-")
    _OWN_CACHE = os.environ["JAX_COMPILATION_CACHE_DIR"]
else:
    _OWN_CACHE = None


def _pin_worker() -> None:
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    if worker.startswith("gw") and hasattr(os, "sched_setaffinity"):
        cpus = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpus[int(worker[2:]) % len(cpus)]})


_pin_worker()
os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " --xla_backend_optimization_level=0").strip()
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES", "0")

# A configuration small enough to compile and train in seconds on a CPU. Tests that train share
# it (and its compiled programs) wherever they can.
TINY = {"hidden_dim": 32, "batch_size": 32, "replay_size": 5000, "check_every": 500, "seed_steps": 200,
        "skills": 4, "max_skills": 12, "guide.growth_threshold": 2, "eval_episodes": 2, "guide.walk_repeats": 2,
        "eval_every": 2000, "checkpoint_every": 2000, "steps": 6000}


# The settings of the command-line trainings (smoke runs per method, sweeps).
RUN = {"hidden_dim": 32, "batch_size": 32, "replay_size": 2000, "check_every": 500, "seed_steps": 0,
       "eval_episodes": 1, "eval_every": 1000, "checkpoint_every": 1000, "guide.walk_repeats": 1}


def checkpoint_arrays(path) -> dict:
    """A checkpoint's arrays by name, without its metadata."""
    import numpy as np
    with np.load(path) as data:
        return {k: data[k] for k in data.files if k != "__meta__"}


def set_args(settings: dict) -> list[str]:
    """``--set key=value`` for each setting."""
    return [arg for key, value in settings.items() for arg in ("--set", f"{key}={value}")]


@pytest.fixture
def tiny():
    return dict(TINY)


# The session's trained run: DISCO-DANCE on Bottleneck, 2 seeds (a vmapped pair), growing and
# guided, at the tiny settings. Tests that read it share a worker (xdist_group "trained-run"), so
# that it is trained once; each works on a copy (``copy``).
TRAINED_STEPS = 3000


@pytest.fixture(scope="session")
def trained(tmp_path_factory):
    from discodance.cli import main
    run = tmp_path_factory.mktemp("trained") / "run"
    settings = {k: v for k, v in TINY.items() if k != "steps"}
    assert main(["train", "--env", "maze/bottleneck", "--seeds", "2", "--steps", str(TRAINED_STEPS), "--out",
                 str(run), "--no-progress", *set_args(settings)]) == 0
    return run


@pytest.fixture
def copy(trained, tmp_path):
    """A copy of the session's trained run to change."""
    import shutil
    return shutil.copytree(trained, tmp_path / "run")


def pytest_unconfigure(config):
    if _OWN_CACHE:
        shutil.rmtree(_OWN_CACHE, ignore_errors=True)
