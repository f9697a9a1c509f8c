"""Give committed runs' eval.json the one protocol's coverage (docs/coverage.md), from what the
runs left: their rollouts.npz and, for the policy mean, a ``discodance eval RUN --deterministic
--out DIR`` made while their checkpoint existed.

    python scripts/one_protocol.py RUN_DIR [POLICY_MEAN_DIR]

* sampled actions: the run's own coverage; for an UPSIDE run evaluated over whole executions,
  recomputed from its rollouts.npz with every execution cut to the episode length
  (``scripts/upside_horizon.py``);
* policy mean: POLICY_MEAN_DIR's coverage (UPSIDE: its rollouts cut the same way), refused
  unless it evaluated the same seeds at the same env steps.

The run's own fields are kept; ``protocols`` is added (each entry says its horizon), which is
what ``discodance table`` reads.
"""
import json
import sys
from pathlib import Path

import numpy as np

from discodance.config import Config
from discodance.core.rundir import CONFIG, EVAL, ROLLOUTS, write_json
from discodance.eval.tables import horizon_of
from discodance.training.trainer import protocol_summary
from upside_horizon import cut_executions  # (beside this script)


def episode_coverage(cfg: Config, config: dict, run: Path, folder: Path) -> dict:
    """One evaluation of ``run`` (in ``folder``): its coverage per seed and buckets at the episode horizon."""
    summary = json.loads((folder / EVAL).read_text())
    if horizon_of(config) == "execution":
        with np.load(folder / ROLLOUTS) as data:
            cut = cut_executions(cfg, run, {k: data[k] for k in data.files}, where=str(folder))
        return {"coverage": cut["cut"], "buckets": cut["cut_buckets"]}
    return {"coverage": summary["coverage"], "buckets": summary["buckets"]}


def main(run: Path, policy_mean: Path | None) -> None:
    config = json.loads((run / CONFIG).read_text())
    cfg = Config.from_dict(config)
    summary = json.loads((run / EVAL).read_text())
    if summary.get("deterministic"):
        sys.exit(f"{run} was evaluated with the policy mean; give its sampled evaluation instead")
    protocols = {"sampled": episode_coverage(cfg, config, run, run)}
    if policy_mean is not None:
        other = json.loads((policy_mean / EVAL).read_text())
        if not other.get("deterministic") or other["seeds"] != summary["seeds"] or \
                other["env_steps"] != summary["env_steps"]:
            sys.exit(f"{policy_mean} is not a policy-mean evaluation of {run}'s seeds at its env steps")
        protocols["policy-mean"] = episode_coverage(cfg, config, run, policy_mean)
    summary["protocols"] = {name: {**protocol_summary(p), "horizon": "episode"} for name, p in protocols.items()}
    write_json(run / EVAL, summary)
    print(run, {name: (p["mean"], p["std"]) for name, p in summary["protocols"].items()})


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    main(Path(sys.argv[1]), Path(sys.argv[2]) if len(sys.argv) == 3 else None)
