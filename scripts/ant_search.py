"""The Ant CPU search as a table (docs/reproduction.md, "Ant on a CPU"): one row per run below
the folders given and per budget, with the settings it changed from the `cpu` preset, the mean
over its seeds of the discriminator's and the skills' accuracy (metrics.csv, the chunk at that
budget), the sampled coverage (coverage.csv), the policy-mean coverage and the sampled one from
its final evaluation (eval.json; a run trained at another episode length also at the horizon of
its `eval-T<n>/` folder, `discodance eval RUN --episode-length n --out RUN/eval-T<n>`), its
growths, whether any guide reward was paid, and its wall time (provenance.json's, or for older
runs the times of its files, which a checkout does not keep). A run that learns nothing
(`--method random`, the floor) has one row: its final evaluation.

    python scripts/ant_search.py diagnostics/ant-cpu-search [--at 300000,600000]
"""
import argparse
import json
from pathlib import Path

import numpy as np

from discodance.core.rundir import read_table
from discodance.presets import describe_settings, settings_changed


def at(rows: list[dict], steps: int, column: str):
    """The mean over seeds of ``column`` at the first chunk at or past ``steps`` (None before it)."""
    reached = sorted({r["env_steps"] for r in rows if r["env_steps"] >= steps})
    if not reached:
        return None
    here = [r[column] for r in rows if r["env_steps"] == reached[0] and column in r]
    return float(np.mean(here)) if here else None


def fmt(value, digits=2):
    return "–" if value is None else f"{value:.{digits}f}"


def wall_time(run: Path) -> str:
    """The run's wall time: its processes' `wall_s` in provenance.json, else (runs from before
    it was recorded) the time between its config.json and eval.json, which a checkout loses."""
    record = json.loads((run / "provenance.json").read_text()) if (run / "provenance.json").exists() else {}
    entries = [e for e in [record.get("created"), *record.get("resumed", [])] if isinstance(e, dict)]
    if entries and all("wall_s" in e for e in entries):
        return f"{sum(e['wall_s'] for e in entries) / 60:.0f} min"
    if (run / "eval.json").exists():
        minutes = ((run / "eval.json").stat().st_mtime - (run / "config.json").stat().st_mtime) / 60
        return f"{minutes:.0f} min" if minutes > 1 else "–"
    return "–"


def both_protocols(path: Path) -> str:
    """'sampled · policy mean' from an eval.json ('–' where there is none)."""
    if not path.exists():
        return "–"
    protocols = json.loads(path.read_text()).get("protocols", {})
    return " · ".join(fmt(protocols.get(p, {}).get("mean"), 1) for p in ("sampled", "policy-mean"))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--at", default="300000,600000,1200000")
    args = parser.parse_args()
    budgets = [int(b) for b in args.at.split(",")]
    print("| run | env | settings | env steps | disc. acc. | skill acc. | coverage (sampled) | final: sampled · policy mean "
          "| growths | guide term active | wall |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for config in sorted(p for folder in args.folders for p in folder.rglob("config.json")):
        run = config.parent
        values = json.loads(config.read_text())
        metrics, coverage = read_table(run / "metrics.csv"), read_table(run / "coverage.csv")
        final = both_protocols(run / "eval.json")
        for other in sorted(run.glob("eval-T*/eval.json")):  # the run evaluated at another horizon
            length = json.loads(other.read_text()).get("episode_length")
            final += f" (at T = {length}: {both_protocols(other)})"
        changed = describe_settings(settings_changed(values))
        if not metrics:  # nothing learned (the random floor): its evaluation alone
            if final != "–":
                print(f"| {run.name} | {values['env']} | {changed} | – | – | – | – | {final} | – | – | – |")
            continue
        growths = max(r["growths"] for r in metrics)
        guided = any(r.get("r_guide", 0) != 0 for r in metrics)  # (r_guide = -alpha w KL <= 0: active when nonzero)
        wall = wall_time(run)
        # a method without a discriminator (METRA) has no accuracies to show
        accuracies = ("disc_accuracy", "skill_accuracy") if "disc_accuracy" in metrics[0] else (None, None)
        for steps in budgets:
            if at(metrics, steps, "env_steps") is None:
                continue
            disc, skill = (fmt(at(metrics, steps, c)) if c else "–" for c in accuracies)
            print(f"| {run.name} | {values['env']} | {changed} | {steps:,} | {disc} "
                  f"| {skill} | {fmt(at(coverage, steps, 'coverage'), 1)} "
                  f"| {final if steps == budgets[-1] or steps >= max(r['env_steps'] for r in metrics) else ''} "
                  f"| {growths} | {'yes' if guided else 'no'} | {wall} |")


if __name__ == "__main__":
    main()
