"""One-off: rename the discriminator arrays of checkpoints written before the objective
refactor (commit 3cd3cd7) to the current layout, so the runs started then can resume.

    python results/tools/migrate_checkpoint.py results/bottleneck/disco-dance

The original files are kept as *.pre-objective.npz.
"""
import sys
from pathlib import Path

import numpy as np

RENAMES = {".agent.disc_opt": ".agent.objective['opt']", ".agent.disc": ".agent.objective['params']"}
# Added later: the skill-tree parent of each slot, -1 (the root) outside UPSIDE.
NEW_ARRAYS = {".skills.parent": lambda arrays: np.full(arrays[".skills.active"].shape, -1, np.int32)}


def migrate(path: Path) -> None:
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    out = {}
    for key, value in arrays.items():
        for old, new in RENAMES.items():
            if key.startswith(old + "[") or key.startswith(old + "."):
                key = new + key[len(old):]
                break
        out[key] = value
    for key, make in NEW_ARRAYS.items():
        out.setdefault(key, make(arrays))
    backup = path.with_suffix(".pre-objective.npz")
    path.rename(backup)
    with open(path, "wb") as f:
        np.savez(f, **out)
    print(f"{path}: {sum(k != j for k, j in zip(arrays, out))} arrays renamed, original in {backup}")


if __name__ == "__main__":
    for run in sys.argv[1:]:
        for name in ("checkpoint.npz", "checkpoint.prev.npz"):
            if (Path(run) / name).exists():
                migrate(Path(run) / name)
