"""How spread out a run's skills are at its last evaluation (its rollouts.npz, or its checkpoint
evaluated afresh, as `discodance plot` reads them): per seed, the number of distinct maze cells
(centred on integer positions) the skills end in, how many of those lie in Bottleneck's last,
top-left room (x <= 3, y >= 6: a seed that crossed its second bottleneck), and the median distance from each skill's mean
terminal position to the guide's; and the means over training of the guide reward, skill reward
and share of guided samples (metrics.csv). Used to read Table 2's ablations
(docs/reproduction.md).

    python scripts/skill_spread.py RUN_DIR [RUN_DIR ...]
"""
import sys
from pathlib import Path

import numpy as np

from discodance.core.errors import CheckpointError
from discodance.core.rundir import read_table
from discodance.training.trainer import load_rollouts, open_run


def spread(run_dir: str) -> None:
    means = training_means(Path(run_dir) / "metrics.csv", ("r_guide", "r_skill", "guided_share"))
    for seed, values in sorted(means.items()):
        listed = ", ".join(f"{column} {mean:.4f}" for column, mean in values.items())
        print(f"{run_dir}  seed {seed}: mean over training {listed}")
    try:
        run = open_run(run_dir)
        rollouts = load_rollouts(run)
    except CheckpointError as err:  # a run from before rollouts.npz, its checkpoint gone
        print(f"{run_dir}: no skill ends to read ({err})")
        return
    positions, active, guides = rollouts["positions"], rollouts["active"], rollouts["guides"]
    for i, seed in enumerate(run.seeds):                            # the seeds metrics.csv names
        skills = np.flatnonzero(active[i])
        ends = positions[i, skills, :, -1, :]                      # (skills, episodes, 2)
        cells = {tuple(c) for c in np.rint(ends.reshape(-1, 2)).astype(int)}
        last_room = sum(x <= 3 and y >= 6 for x, y in cells)
        guide_end = positions[i, guides[i], :, -1, :].mean(0)
        distance = np.linalg.norm(ends.mean(1) - guide_end, axis=-1)
        print(f"{run_dir}  seed {seed}: {len(skills)} skills end in {len(cells)} cells, {last_room} in the top-left room; "
              f"median distance of a skill's end to the guide's: {np.median(distance):.2f}")


def training_means(path: Path, columns) -> dict:
    """Per seed, the mean of each column over every logged chunk."""
    rows = read_table(path)
    return {seed: {c: float(np.mean([r[c] for r in rows if r["seed"] == seed])) for c in columns}
            for seed in sorted({r["seed"] for r in rows})}


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for arg in sys.argv[1:]:
        spread(arg)
