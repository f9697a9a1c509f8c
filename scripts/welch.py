"""Welch's t-test between two cells, from their runs' eval.json (coverage, or a finetuning run's
return; seeds pooled within a side), or
between a cell and a published mean ± std over n seeds (discodance.eval.stats, scipy's test).

    python scripts/welch.py RUN_DIR [RUN_DIR ...] -- RUN_DIR [RUN_DIR ...]
    python scripts/welch.py RUN_DIR [RUN_DIR ...] -- paper:MEAN,STD,N
    python scripts/welch.py --actions policy-mean RUN_DIR ... -- RUN_DIR ...   (the coverage under
        that protocol, from eval.json's protocols; default: sampled)
"""
import json
import sys
from pathlib import Path

from discodance.compat import eval_summary
from discodance.eval.stats import describe, summary, welch

ACTIONS = "sampled"


def side(args: list[str]) -> tuple[float, float, int]:
    """(mean, sample std, n) of one side."""
    if len(args) == 1 and args[0].startswith("paper:"):
        try:
            mean, std, n = args[0][len("paper:"):].split(",")
            return float(mean), float(std), int(n)
        except ValueError:
            sys.exit(f"{args[0]}: a published cell is paper:MEAN,STD,N (e.g. paper:86.3,17.0,10)")
    missing = [run for run in args if not (Path(run) / "eval.json").is_file()]
    if missing:
        sys.exit(f"{', '.join(missing)}: not a run directory with an eval.json; "
                 "pass run directories (.../seeds-A-B, after `discodance eval` or a finished run) or paper:MEAN,STD,N")
    return summary([c for run in args for c in cell_values(json.loads((Path(run) / "eval.json").read_text()))])


def cell_values(summary_: dict) -> list[float]:
    """A run's per-seed values: coverage under ``ACTIONS`` (pretraining) or final return (finetuning)."""
    if "coverage" not in summary_:
        return summary_["return"]
    protocols = eval_summary(summary_, 0, "episode")["protocols"]
    if ACTIONS not in protocols:
        sys.exit(f"an eval.json has no {ACTIONS} coverage; `discodance eval RUN` evaluates both protocols")
    return protocols[ACTIONS]["coverage"]


if __name__ == "__main__":
    if sys.argv[1:2] == ["--actions"]:
        ACTIONS = sys.argv[2]
        del sys.argv[1:3]
    if "--" not in sys.argv[2:-1]:
        sys.exit(__doc__)
    cut = sys.argv.index("--")
    (m1, s1, n1), (m2, s2, n2) = side(sys.argv[1:cut]), side(sys.argv[cut + 1:])
    print(f"{m1:.2f} ± {s1:.2f} [{n1}] vs {m2:.2f} ± {s2:.2f} [{n2}]: {describe(welch(m1, s1, n1, m2, s2, n2))}")
