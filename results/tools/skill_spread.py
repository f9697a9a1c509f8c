"""How spread out a run's skills are at its last evaluation, from its rollouts.npz: per seed,
the number of distinct maze cells (centred on integer positions) the skills end in, and the
median distance from each skill's mean terminal position to the guide's. Used to read
Table 2's ablations (docs/reproduction.md).

    python results/tools/skill_spread.py RUN_DIR [RUN_DIR ...]
"""
import sys
from pathlib import Path

import numpy as np


def spread(run: Path) -> None:
    with np.load(run / "rollouts.npz") as data:
        positions, active, guides = data["positions"], data["active"], data["guides"]
    for seed in range(positions.shape[0]):
        skills = np.flatnonzero(active[seed])
        ends = positions[seed, skills, :, -1, :]                   # (skills, episodes, 2)
        cells = {tuple(c) for c in np.rint(ends.reshape(-1, 2)).astype(int)}
        guide_end = positions[seed, guides[seed], :, -1, :].mean(0)
        distance = np.linalg.norm(ends.mean(1) - guide_end, axis=-1)
        print(f"{run}  seed {seed}: {len(skills)} skills end in {len(cells)} cells; "
              f"median distance of a skill's end to the guide's: {np.median(distance):.2f}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for arg in sys.argv[1:]:
        spread(Path(arg))
