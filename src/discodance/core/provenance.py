"""What made a run: the versions, the machine and the command behind it (``provenance.json``).

A run records them when it starts and again each time it is resumed; a resume on which any of
them changed says so, once, in one line: the same seeds round differently with another JAX
build, CPU or core count (docs/runs.md, "Resume"), so such a run is no longer bit-exact with
one never interrupted.
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

# The packages whose versions a run records (those installed).
PACKAGES = ("discodance", "jax", "jaxlib", "optax", "numpy", "mujoco", "dm_control", "gymnasium", "ray")
# What a resume compares (not the command line or the time, which differ by design).
COMPARED = ("versions", "commit", "backend", "device", "cpu", "cores", "affinity", "python", "platform")


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def _commit() -> str | None:
    """The git commit of the checkout discodance runs from (with '+dirty' for uncommitted
    changes), or None for an installed release."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=5)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty else "")


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def current(argv: list[str] | None = None) -> dict:
    """This process's provenance."""
    import jax

    device = jax.devices()[0]
    affinity = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    return {"time": datetime.datetime.now().isoformat(timespec="seconds"),
            "command": list(sys.argv if argv is None else argv),
            "versions": {p: v for p in PACKAGES if (v := _version(p)) is not None},
            "commit": _commit(), "backend": jax.default_backend(), "device": device.device_kind,
            "cpu": _cpu_model(), "cores": os.cpu_count(), "affinity": affinity,
            "python": platform.python_version(), "platform": platform.platform()}


def ended(seconds: float, env_steps) -> dict:
    """What a process adds to its entry when its training ends: the time, its wall seconds and
    the env steps each seed reached."""
    return {"ended": datetime.datetime.now().isoformat(timespec="seconds"), "wall_s": round(float(seconds), 1),
            "env_steps": [int(s) for s in env_steps]}


def changes(before: dict, now: dict) -> list[str]:
    """What of ``COMPARED`` differs, as 'name: before -> now'."""
    out = []
    for key in COMPARED:
        old, new = before.get(key), now.get(key)
        if key == "versions" and isinstance(old, dict) and isinstance(new, dict):
            out += [f"{p} {old.get(p)} -> {new.get(p)}" for p in sorted(set(old) | set(new)) if old.get(p) != new.get(p)]
        elif old != new:
            out.append(f"{key}: {old} -> {new}")
    return out
