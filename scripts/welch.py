"""Welch's t-test between two cells, from their runs' eval.json (coverage, or a finetuning run's
return; seeds pooled within a side), or
between a cell and a published mean ± std over n seeds (discodance.eval.stats, scipy's test).

    python scripts/welch.py RUN_DIR [RUN_DIR ...] -- RUN_DIR [RUN_DIR ...]
    python scripts/welch.py RUN_DIR [RUN_DIR ...] -- paper:MEAN,STD,N
"""
import json
import sys
from pathlib import Path

from discodance.eval.stats import describe, summary, welch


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
    """A run's per-seed values: coverage (pretraining) or final return (finetuning)."""
    return summary_["coverage"] if "coverage" in summary_ else summary_["return"]


if __name__ == "__main__":
    if "--" not in sys.argv[2:-1]:
        sys.exit(__doc__)
    cut = sys.argv.index("--")
    (m1, s1, n1), (m2, s2, n2) = side(sys.argv[1:cut]), side(sys.argv[cut + 1:])
    print(f"{m1:.2f} ± {s1:.2f} [{n1}] vs {m2:.2f} ± {s2:.2f} [{n2}]: {describe(welch(m1, s1, n1, m2, s2, n2))}")
