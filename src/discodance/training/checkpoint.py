"""Checkpoints: the whole training state of all seeds in one ``.npz``, written atomically.

A checkpoint is written to a temporary file, flushed to disk, and then renamed over the
old one (the previous one is kept as ``checkpoint.prev.npz``), so a crash at any moment
leaves a complete checkpoint behind. Restoring checks every array against the state the
run's config builds, so a checkpoint from another config is refused with a clear message.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import jax
import numpy as np

from discodance import compat
from discodance.core.errors import CheckpointError
from discodance.core.rundir import CHECKPOINT, PREVIOUS, replace_atomically

_META = "__meta__"


def _key(path) -> str:
    return jax.tree_util.keystr(path)


def save(run_dir: Path, state, meta: dict) -> Path:
    """Write ``state`` (a pytree of arrays) and ``meta`` (JSON-able) as the run's checkpoint."""
    run_dir = Path(run_dir)
    leaves = jax.tree_util.tree_flatten_with_path(state)[0]
    arrays = {_key(path): np.asarray(leaf) for path, leaf in leaves}
    arrays[_META] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    final = run_dir / CHECKPOINT
    tmp = replace_atomically(run_dir / (CHECKPOINT + ".new"), lambda f: np.savez(f, **arrays), sync=True)
    if final.exists():
        os.replace(final, run_dir / PREVIOUS)
    os.replace(tmp, final)
    return final


def read_meta(path: Path) -> dict:
    """The metadata of a checkpoint file, or CheckpointError if it is unreadable."""
    try:
        with np.load(path) as data:
            return json.loads(bytes(data[_META]).decode())
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError, json.JSONDecodeError) as err:
        raise CheckpointError(f"checkpoint {path} is corrupt ({type(err).__name__}: {err})") from None


def find(run_dir: Path) -> Path | None:
    """The checkpoint to resume from: the latest, or the previous one if a crash came
    between the two renames of ``save``. None if the run has none."""
    run_dir = Path(run_dir)
    for name in (CHECKPOINT, PREVIOUS):
        if (run_dir / name).exists():
            return run_dir / name
    return None


def load(path: Path, template) -> tuple[object, dict]:
    """Restore a checkpoint into the structure of ``template``; returns (state, meta)."""
    path = Path(path)
    meta = read_meta(path)
    previous = path.parent / PREVIOUS
    way_out = (f" The previous checkpoint {previous} may be intact: move {path} aside to resume from it."
               if path.name == CHECKPOINT and previous.exists() else
               " Start the run again, or restore the file from a backup.")
    leaves, treedef = jax.tree_util.tree_flatten_with_path(template)
    restored = []
    try:
        with np.load(path) as data:
            for p, leaf in leaves:
                key = _key(p)
                key = compat.stored_name(key, data)
                if key not in data and key in compat.ADDED_LATER:
                    restored.append(np.zeros(leaf.shape, leaf.dtype))
                    continue
                if key not in data:
                    raise CheckpointError(f"checkpoint {path} has no array {key}: it was written by another "
                                          f"version or config of discodance.{way_out}")
                value = data[key]
                if value.shape != leaf.shape or value.dtype != leaf.dtype:
                    raise CheckpointError(
                        f"checkpoint {path} does not match this run's config: {key} is {value.dtype}{list(value.shape)}, "
                        f"the config builds {leaf.dtype}{list(leaf.shape)}. Was config.json edited?")
                restored.append(value)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as err:
        raise CheckpointError(f"checkpoint {path} is corrupt ({type(err).__name__}: {err}).{way_out}") from None
    state = jax.tree_util.tree_unflatten(treedef, [jax.numpy.asarray(v) for v in restored])
    return state, meta
