"""Sweeps: methods x environments x seeds, as many runs, on local processes or a Ray cluster.

A sweep is a directory: ``sweep.json`` records what was asked for, and every run lives in
``<env>/<method>/seeds-<first>-<last>/``, an ordinary run directory (docs/runs.md). Seeds
are vmapped inside a run (``--seeds-per-run`` of them); running a sweep again skips the runs
that are complete, resumes the interrupted ones from their checkpoints, and starts the
rest, so raising ``--seeds`` later adds runs for the new seeds only, and raising ``--steps``
continues the finished runs from their checkpoints to the new budget.

Backends: ``local`` runs one process per core, each pinned to its core (the fastest layout on
a CPU); ``ray`` sends each run as a task to a Ray cluster (``--address``) or to a local Ray
instance, with a GPU per task when the cluster has GPUs. Run directories must be on a file
system every worker sees.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

from discodance.compat import current_name
from discodance.config import GUIDE, apply_overrides
from discodance.core import rundir
from discodance.core.extras import need
from discodance.core.errors import EXIT_INTERRUPTED as INTERRUPTED, ConfigError, RunFileError
from discodance.core.rundir import CHECKPOINT, CONFIG, EVAL, PREVIOUS, SWEEP as SWEEP_FILE
from discodance.envs import check_name
from discodance.envs.gym import module_of
from discodance.presets import describe_settings, resolve, settings_changed, split_method


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a method (with its variant) on an environment, for a group of seeds."""

    method: str
    env: str
    first_seed: int
    seeds: int
    steps: int | None = None
    settings: tuple[str, ...] = ()

    @property
    def relpath(self) -> Path:
        env = self.env.replace("/", "-").replace(".", "_")
        return Path(env) / self.method / f"seeds-{self.first_seed}-{self.first_seed + self.seeds - 1}"

    def run_dir(self, sweep_dir: Path) -> Path:
        """The run's directory, refused unless it lies inside ``sweep_dir`` (every part of the
        relative path one plain name, checked again after resolving links)."""
        parts = self.relpath.parts
        if len(parts) != 3 or any(part in ("", ".", "..") or "/" in part or "\\" in part for part in parts):
            raise ConfigError(f"the run {self.method} on {self.env} would not have a folder of its own inside the "
                              f"sweep ({self.relpath}); give plain method and environment names")
        base = Path(sweep_dir).resolve()
        path = (base / self.relpath).resolve()
        if base not in path.parents:
            raise ConfigError(f"{Path(sweep_dir) / self.relpath} resolves to {path}, outside the sweep's folder "
                              f"{base} (a link?); a sweep writes only inside its --out")
        return Path(sweep_dir) / self.relpath

    def budget(self) -> int:
        """Env steps per seed asked of this run: ``steps``, else the preset's (or a --set steps=)."""
        if self.steps is not None:
            return self.steps
        return resolve(self.env, self.method, apply_overrides({}, list(self.settings))).steps

    def train_args(self, run_dir: Path) -> list[str]:
        args = ["train", "--env", self.env, "--method", self.method, "--seeds", str(self.seeds),
                "--set", f"seed={self.first_seed}", "--out", str(run_dir), "--no-progress"]
        if self.steps is not None:
            args += ["--steps", str(self.steps)]
        for pair in self.settings:
            args += ["--set", pair]
        return args


def expand(methods: list[str], envs: list[str], seeds: int, seeds_per_run: int | None = None,
           steps: int | None = None, settings: list[str] | None = None, first_seed: int = 0) -> list[RunSpec]:
    """The runs of a sweep: every (method, env), seeds first_seed .. first_seed+seeds-1 in groups
    of ``seeds_per_run`` (a later first seed adds seeds to a sweep without touching earlier ones)."""
    if seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, got {seeds}")
    if first_seed < 0:
        raise ConfigError(f"--first-seed must be 0 or more, got {first_seed}")
    per_run = seeds if seeds_per_run is None else seeds_per_run
    if per_run < 1:
        raise ConfigError(f"--seeds-per-run must be at least 1, got {per_run}")
    settings = list(settings or [])
    apply_overrides({}, settings)  # fail on a bad setting before anything runs
    specs = []
    for method in methods:
        own = tuple(pair for pair in settings if _applies(pair, split_method(method)[0]))
        for env in envs:
            # every name and setting checked now, before any folder is made, written or cleared:
            # the method and variant against the registry, the budget and sizes against their bounds
            check_name(env)
            extra = {"seeds": min(per_run, seeds), "seed": first_seed + seeds - 1}
            resolve(env, method, {**apply_overrides({}, list(own)), **extra,
                                  **({"steps": steps} if steps is not None else {})})
            for offset in range(0, seeds, per_run):
                specs.append(RunSpec(method=method, env=env, first_seed=first_seed + offset,
                                     seeds=min(per_run, seeds - offset), steps=steps, settings=own))
    return specs


def _applies(pair: str, method: str) -> bool:
    """Whether ``--set key=value`` is for runs of ``method``: a shared setting (the guidance
    settings too) is for every run, a method's own (``disdain.members=3``) for that method's runs only."""
    prefix, dot, _ = current_name(pair.partition("=")[0].strip()).partition(".")
    return not dot or prefix in (GUIDE, method)


def run_state(run_dir: Path, steps: int | None = None) -> str:
    """'done' (eval.json written at the budget: ``steps`` if given, else the run's own),
    'resume' (a run to continue: from its checkpoint, also to raise a finished run's budget, or
    from step 0 where it stopped before its first) or 'new' (no run there yet)."""
    run_dir = Path(run_dir)
    summary, config = run_dir / EVAL, run_dir / CONFIG
    has_checkpoint = (run_dir / CHECKPOINT).exists() or (run_dir / PREVIOUS).exists()
    if summary.exists() and config.exists():
        own_budget, reached = _budget_and_reached(run_dir)
        wanted = own_budget if steps is None else steps
        if reached >= wanted:
            return "done"
        if reached >= own_budget and not has_checkpoint:
            raise ConfigError(f"{run_dir} finished its {own_budget:,} steps but has no checkpoint to continue "
                              f"from, so it cannot be extended to {wanted:,}; run it with a new --out, or "
                              f"leave --steps at {own_budget:,}")
    return "resume" if has_checkpoint or config.exists() else "new"


def _budget_and_reached(run_dir: Path) -> tuple[int, int]:
    """A finished run's budget (config.json) and the fewest env steps a seed reached (eval.json);
    RunFileError naming the file that does not say."""
    config, summary = rundir.read_json(run_dir / CONFIG), rundir.read_json(run_dir / EVAL)
    budget, reached = config.get("steps"), summary.get("env_steps")
    if not isinstance(budget, int) or not isinstance(reached, list) or not reached or \
            not all(isinstance(r, int) for r in reached):
        raise RunFileError(f"{run_dir}: its config.json or eval.json does not record the run's env steps; restore "
                           f"them from a backup, or delete eval.json to evaluate the run again")
    return budget, min(reached)


# A run's process: the CLI, with the working directory off the import path (``python -m`` and
# ``-c`` put it first), so that no module lying there is imported in its place.
_BOOT = "import sys; sys.path[:] = [p for p in sys.path if p]; from discodance.cli import main; sys.exit(main())"


def command(spec: RunSpec, sweep_dir: Path, state: str, cpu: int | None = None) -> list[str]:
    """The command that advances ``spec``: start it, or resume it (raising its budget if asked).
    A Gymnasium module the sweep's environment names (named on the sweep's command line) is
    passed on as ``--import``, which a resume needs to open the run."""
    run_dir = spec.run_dir(sweep_dir)
    module = module_of(spec.env) if spec.env.startswith("gym/") else ""
    base = ([sys.executable, "-c", _BOOT] + (["--cpus", str(cpu)] if cpu is not None else [])
            + (["--import", module] if module else []))
    if state == "resume":
        return base + ["train", "--resume", str(run_dir), "--no-progress", "--steps", str(spec.budget())]
    return base + spec.train_args(run_dir)


def _check_settings(spec: RunSpec, run_dir: Path) -> None:
    """Refuse to skip or continue a run that was made with other settings than ``spec`` asks
    for (a run's folder names its method and seeds, not its ``--set`` settings)."""
    config = run_dir / CONFIG
    if not config.exists():
        return
    try:
        have = settings_changed(rundir.read_json(config))
    except (ConfigError, KeyError, TypeError, AttributeError) as err:
        raise RunFileError(f"{config} cannot be read as a run's configuration ({err}); restore it from a backup, "
                           f"or move the folder aside to train the run anew") from None
    want = settings_changed(resolve(spec.env, spec.method, apply_overrides({}, list(spec.settings))).to_dict())
    if have != want:
        have_text, want_text = (describe_settings(c) or "the preset's settings" for c in (have, want))
        raise ConfigError(f"{run_dir} was trained with {have_text}, but this sweep asks for {want_text}; "
                          f"give this sweep its own --out (`discodance table` and `plot` read several sweeps "
                          f"under one folder), or repeat the --set settings the folder was made with")


def _prepare(spec: RunSpec, sweep_dir: Path, claimed_here: bool = False) -> str:
    """The run's state (``run_state``); nothing is deleted: a directory left without checkpoint
    by a crash resumes from step 0. 'busy': another process is training the run (its lock is
    held) or another sweep over the same folder has claimed it (``_claim``); it is left to
    them, untouched."""
    run_dir = spec.run_dir(sweep_dir)
    if rundir.lock_holder(run_dir) is not None or (not claimed_here and rundir.claimed(log_path(spec, sweep_dir))):
        return "busy"
    _check_settings(spec, run_dir)
    state = run_state(run_dir, spec.budget())
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    return state


def log_path(spec: RunSpec, sweep_dir: Path) -> Path:
    run_dir = spec.run_dir(sweep_dir)
    return run_dir.with_name(run_dir.name + ".log")


def _claim(spec: RunSpec, sweep_dir: Path):
    """The run claimed for this sweep as its turn comes: (state, log). The log is opened under a
    lock that the run's process inherits as its stdout, so the claim lasts as long as the run,
    and the state is prepared anew under it: a sweep over the same folder that reached the run
    first makes it 'busy' (or, finished meanwhile, 'done'), and then no log is returned.
    'failed': the run can no longer be prepared (its message is in the log)."""
    path = log_path(spec, sweep_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    log = rundir.claim(path)
    if log is None:
        return "busy", None
    try:
        state = _prepare(spec, sweep_dir, claimed_here=True)
    except Exception as error:  # (a folder changed since the sweep planned; the claim must not leak)
        log.write(f"discodance sweep: cannot start this run: {error}\n")
        state = "failed"
    if state in ("new", "resume"):
        return state, log
    log.close()
    return state, None


# What the backends report of a run whose turn came but that was not started (``_claim``):
# its kind of event, and its exit code where it counts as a failure.
NOT_STARTED = {"busy": ("busy", None), "done": ("skipped", None), "failed": ("end", 2)}


def _not_started(spec: RunSpec, state: str, codes: dict, on_event) -> None:
    """Report a run ``_claim`` did not start (its state 'busy', 'done' or 'failed')."""
    kind, code = NOT_STARTED[state]
    if code is not None:
        codes[spec] = code
    on_event(kind, spec, code)


# ---------------------------------------------------------------------------------- backends

def _child_env() -> dict:
    """The environment of a run's process: several runs may share one GPU, so none may take
    JAX's default 75% of its memory up front (a setting the user made is kept)."""
    env = dict(os.environ)
    env.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")
    return env


class LocalBackend:
    """Up to ``workers`` runs at once as local processes, each pinned to its own core.

    Stopping: Ctrl-C or SIGTERM to the sweep starts no more runs and passes one interrupt to each
    running one, which then finishes its chunk, writes a checkpoint and exits (a second Ctrl-C is
    passed on too: stop at once). The runs sit in their own session so that this is the only
    interrupt they get. A run interrupted on its own (exit 130) is reported as interrupted, not
    failed, and the sweep starts no more runs after it either."""

    def __init__(self, workers: int | None = None):
        pinnable = hasattr(os, "sched_getaffinity")  # (Linux; macOS has no CPU affinity)
        cores = sorted(os.sched_getaffinity(0)) if pinnable else list(range(os.cpu_count() or 1))
        self.workers = workers or len(cores)
        self.cores = cores if pinnable and self.workers <= len(cores) else None  # pin only one process per core

    def run(self, jobs, on_event):
        """``jobs``: (spec, sweep dir) pairs; ``on_event(kind, spec, info)`` hears of every run
        handed out ("start"), and of how it ends: "end" with its exit code, or, claimed first by
        another sweep or found complete when its turn came, "busy" or "skipped". Returns
        {spec: exit code}; raises KeyboardInterrupt, once the running runs have stopped, if the
        sweep or one of its runs was interrupted."""
        pending, running, codes = list(jobs), {}, {}
        free = list(range(self.workers))
        passed_on = 0  # how many of the sweep's interrupts were passed to the runs
        # handlers can only be set from the main thread; elsewhere the runs keep the terminal's signals
        self.own_signals = _owns_signals()
        with _stop_requests() as stops:
            def stopping():
                return bool(stops) or INTERRUPTED in codes.values()

            while pending or running:
                while pending and free and not stopping():
                    spec, sweep_dir = pending.pop(0)
                    on_event("start", spec, None)
                    state, log = _claim(spec, sweep_dir)
                    if log is None:
                        _not_started(spec, state, codes, on_event)
                    else:
                        self._start(spec, state, sweep_dir, log, free.pop(0), running)
                for _ in range(len(stops) - passed_on):
                    for proc in running:
                        proc.send_signal(signal.SIGINT)
                passed_on = len(stops)
                if stopping() and not running:
                    break
                time.sleep(0.5)
                self._collect_ended(running, free, codes, on_event)
        if stops or INTERRUPTED in codes.values():
            raise KeyboardInterrupt
        return codes

    def _start(self, spec, state, sweep_dir, log, slot, running):
        cpu = None if self.cores is None else self.cores[slot % len(self.cores)]
        try:
            proc = subprocess.Popen(command(spec, sweep_dir, state, cpu), stdout=log, stderr=subprocess.STDOUT,
                                    env=_child_env(), start_new_session=self.own_signals)
        except BaseException:
            log.close()
            raise
        running[proc] = (spec, slot, log)

    @staticmethod
    def _collect_ended(running, free, codes, on_event):
        for proc in [p for p in running if p.poll() is not None]:
            spec, slot, log = running.pop(proc)
            log.close()
            free.append(slot)
            codes[spec] = proc.returncode
            on_event("end", spec, proc.returncode)
        on_event("tick", None, None)


class RayBackend:
    """Each run a Ray task (one CPU, and a GPU when the cluster has them).

    Stopping: as on the local backend, Ctrl-C or SIGTERM to the sweep passes one interrupt to
    every running run, which checkpoints and exits, and runs not yet begun are not begun. A
    cluster's nodes do not see the driver's signals, so the driver counts its interrupts into
    a stop file in the sweep directory (on the file system every node shares), which each task
    watches and passes on to its run as SIGINT."""

    def __init__(self, address: str | None = None, workers: int | None = None):
        ray = need("ray")
        self.ray = ray
        if not ray.is_initialized():
            kwargs = {"address": address} if address else {"num_cpus": workers or os.cpu_count()}
            if not address:
                # a local instance's services listen on every interface (Ray maps a loopback node
                # address to the machine's own), so they take requests only with its token
                # (docs/sweeps.md, "Security"); a cluster's authentication is its own
                os.environ.setdefault("RAY_AUTH_MODE", "token")
            ray.init(include_dashboard=False, log_to_driver=False, ignore_reinit_error=True, **kwargs)
        self.gpus = 1 if ray.cluster_resources().get("GPU", 0) >= 1 else 0

    def run(self, jobs, on_event):
        """As ``LocalBackend.run`` (a run is claimed by its task, on its node); a run stopped
        before it began ends with the event "withdrawn" and the code None."""
        ray, jobs = self.ray, list(jobs)
        # no retries: a run that outlived its lost worker would share its folder with the retry
        advance = ray.remote(num_cpus=1, num_gpus=self.gpus, max_retries=0)(_advance_as_ray_task)
        stop_file = Path(jobs[0][1]) / f".stop-{uuid.uuid4().hex}"  # one per sweep: sweeps may share a folder
        futures = {}
        for spec, sweep_dir in jobs:
            futures[advance.remote(spec, str(sweep_dir), str(stop_file))] = (spec, str(log_path(spec, sweep_dir)))
            on_event("start", spec, None)
        codes = {}
        try:
            with _stop_requests() as stops:
                while futures:
                    if stops and _interrupts_asked(stop_file) < len(stops):
                        rundir.write_text(stop_file, str(len(stops)))  # other nodes read it whole
                    done, _ = ray.wait(list(futures), timeout=1.0)
                    for ref in done:
                        spec, log = futures.pop(ref)
                        code = self._exit_code(ref, log)
                        if isinstance(code, str):  # not started: claimed elsewhere, done or failed
                            _not_started(spec, code, codes, on_event)
                        elif code is None:
                            on_event("withdrawn", spec, None)
                        else:
                            codes[spec] = code
                            on_event("end", spec, code)
                    on_event("tick", None, None)
        finally:
            stop_file.unlink(missing_ok=True)
        if stops or INTERRUPTED in codes.values():
            raise KeyboardInterrupt
        return codes

    def _exit_code(self, ref, log):
        """The run's exit code; a task Ray itself lost (a dead node, a killed worker) is a failure,
        with Ray's reason appended to the run's log."""
        try:
            return self.ray.get(ref)
        except self.ray.exceptions.RayError as error:
            with open(log, "a") as f:
                f.write(f"\ndiscodance sweep: the Ray task of this run failed: {error}\n")
            return 1


def _advance_as_ray_task(spec: RunSpec, sweep_dir: str, stop_file: str) -> int | str | None:
    """One run as a child process of a Ray task, claimed on the task's node (``_claim``); the
    child gets one SIGINT for every interrupt the sweep's driver has counted into ``stop_file``.
    None: the sweep was stopped before it began; 'busy', 'done' or 'failed': not started."""
    if _interrupts_asked(stop_file):
        return None
    state, log = _claim(spec, Path(sweep_dir))
    if log is None:
        return state
    with log as f:
        # its own session: a terminal's Ctrl-C reaches the run only through the driver, once
        proc = subprocess.Popen(command(spec, Path(sweep_dir), state), stdout=f, stderr=subprocess.STDOUT,
                                env=_child_env(), start_new_session=True)
        passed_on = 0
        try:
            while True:
                try:
                    return proc.wait(timeout=1.0)
                except subprocess.TimeoutExpired:
                    asked = _interrupts_asked(stop_file)
                    for _ in range(asked - passed_on):
                        proc.send_signal(signal.SIGINT)
                    passed_on = max(passed_on, asked)
        except BaseException:  # the task cancelled or its worker stopped: the run checkpoints first
            if not passed_on:  # (a second interrupt would stop it without that checkpoint)
                proc.send_signal(signal.SIGINT)
            proc.wait()
            raise


def _interrupts_asked(stop_file) -> int:
    try:
        return int(Path(stop_file).read_text())
    except (FileNotFoundError, ValueError):
        return 0


def _owns_signals() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def _stop_requests():
    """The sweep's Ctrl-C and SIGTERM, counted into the list yielded instead of raised. Handlers
    can only be set from the main thread; elsewhere the list stays empty."""
    stops = []
    signals = (signal.SIGINT, signal.SIGTERM) if _owns_signals() else ()
    previous = {sig: signal.signal(sig, lambda signum, frame: stops.append(signum)) for sig in signals}
    try:
        yield stops
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


# ---------------------------------------------------------------------------------- the sweep

def run_sweep(specs: list[RunSpec], sweep_dir: Path, backend, progress: bool = True) -> dict:
    """Advance every run of the sweep; returns {'done': [...], 'failed': [(spec, code, log)],
    'skipped': [...], 'busy': [...], 'interrupted': [...]} ('stopped': True if the sweep was
    stopped early). 'busy' runs were being trained by another process, when the sweep began or
    when their turn came (another sweep over the folder reached them first), and are left to it;
    'skipped' runs were complete then."""
    sweep_dir = Path(sweep_dir)
    sweep_dir.mkdir(parents=True, exist_ok=True)
    _record(sweep_dir, specs)
    states, failed = {}, []
    for spec in specs:
        try:
            states[spec] = _prepare(spec, sweep_dir)
        except RunFileError as err:  # a damaged run: named, left as it is, and the sweep goes on
            states[spec] = "broken"
            failed.append((spec, 2, err))
            if progress:
                print(f"skipping {spec.relpath}: {err}", file=sys.stderr)
    todo = [(spec, sweep_dir) for spec in specs if states[spec] in ("new", "resume")]
    already = [spec for spec in specs if states[spec] == "done"]
    busy = [spec for spec in specs if states[spec] == "busy"]
    display = SweepProgress(len(specs), len(already), enabled=progress)
    finished, interrupted = list(already), []

    def on_event(kind, spec, info):
        if kind == "start":
            display.started(spec, info)
        elif kind == "end":
            if info == 0:
                finished.append(spec)
            elif info == INTERRUPTED:
                interrupted.append(spec)
                display.note(f"run {spec.relpath} interrupted; it continues from its checkpoint next time")
            else:
                failed.append((spec, info, log_path(spec, sweep_dir)))
                display.note(f"run {spec.relpath} failed (exit {info}); see {log_path(spec, sweep_dir)}")
            display.ended(info == 0)
        elif kind == "withdrawn":  # queued on Ray, and the sweep was stopped before it began
            display.withdrawn()
        elif kind in ("busy", "skipped"):  # when its turn came: another sweep's, or complete
            (busy if kind == "busy" else already).append(spec)
            if kind == "skipped":
                finished.append(spec)
            display.found(done=kind == "skipped")
        display.show()

    stopped = False
    try:
        if todo:
            backend.run(todo, on_event)
    except KeyboardInterrupt:
        stopped = True
    display.close()
    return {"done": finished, "failed": failed, "skipped": already, "busy": busy, "interrupted": interrupted,
            "stopped": stopped}


def _record(sweep_dir: Path, specs: list[RunSpec]) -> None:
    """sweep.json: every run ever asked for in this directory."""
    path = sweep_dir / SWEEP_FILE
    known = _recorded_runs(path) if path.exists() else []
    names = {r["path"] for r in known}
    for spec in specs:
        if str(spec.relpath) not in names:
            known.append({"path": str(spec.relpath), **dataclasses.asdict(spec)})
    rundir.write_json(path, {"runs": known})


def sweep_runs(sweep_dir: Path) -> list[dict]:
    """The runs recorded in a sweep directory."""
    path = Path(sweep_dir) / SWEEP_FILE
    if not path.exists():
        raise ConfigError(f"{sweep_dir} is not a sweep directory (no {SWEEP_FILE}); start one with "
                          f"`discodance sweep --out {sweep_dir} ...`")
    return _recorded_runs(path)


def _recorded_runs(path: Path) -> list[dict]:
    runs = rundir.read_json(path).get("runs")
    if not isinstance(runs, list) or not all(isinstance(r, dict) and isinstance(r.get("path"), str) for r in runs):
        raise RunFileError(f"{path} does not list the sweep's runs as discodance writes it; restore it from a backup")
    return runs


class SweepProgress:
    """One status line: runs done, running, failed, and an ETA from the runs' pace."""

    def __init__(self, total: int, done: int, enabled: bool = True):
        self.total, self.done, self.running, self.failed = total, done, 0, 0
        self.enabled = enabled
        self.start, self.finished_here, self.last = time.time(), 0, 0.0
        self.tty = sys.stderr.isatty()

    def started(self, spec, state):
        self.running += 1

    def ended(self, ok: bool):
        self.running -= 1
        self.done += ok
        self.failed += not ok
        self.finished_here += 1

    def withdrawn(self):
        self.running -= 1

    def found(self, done: bool):
        """A run handed out and not started: complete (done) or another process's."""
        self.running -= 1
        self.done += done

    def note(self, text: str):
        if self.enabled:
            print(("\n" if self.tty else "") + text, file=sys.stderr, flush=True)

    def show(self):
        if not self.enabled or (not self.tty and time.time() - self.last < 30 and self.running):
            return
        self.last = time.time()
        left = self.total - self.done - self.failed
        eta = "?"
        if self.finished_here:
            per_run = (time.time() - self.start) / self.finished_here
            eta = f"{per_run * left / max(self.running, 1) / 60:.0f} min"
        line = (f"sweep: {self.done}/{self.total} runs done, {self.running} running, {self.failed} failed"
                f" | ETA {eta}")
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", file=sys.stderr, flush=True)

    def close(self):
        if self.enabled and self.tty:
            print(file=sys.stderr)
