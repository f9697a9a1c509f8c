"""Finetuning results (docs/finetuning.md): the paper's Appendix E.2 table next to its numbers,
the aggregates of Agarwal et al. (2021) through ``rliable``, and the Ant goal-reaching curves.

A *cell* is (method, task): the final returns (eval.json, the run's own protocol: the policy
mean) of every seed of the finetuning runs under a folder; SCRATCH runs form the ``scratch`` row.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from discodance.core.errors import DiscoDanceError
from discodance.core.extras import need
from discodance.core.rundir import CONFIG, EVAL, RETURNS, read_json, read_table
from discodance.core.types import actions_name
from discodance.eval.summary import skip_broken

# Appendix E.2: returns after 100k finetuning frames, mean and std over 15 seeds.
TASKS = ("cheetah_run", "cheetah_run_backward", "cheetah_flip", "cheetah_flip_backward",
         "quadruped_jump", "quadruped_run", "quadruped_stand", "quadruped_walk")
PAPER_E2 = {
    "scratch": ((411.25, 58.24), (386.20, 16.35), (704.54, 16.84), (714.10, 8.62), (345.05, 196.17),
                (140.64, 80.13), (552.07, 224.75), (119.90, 171.63)),
    "diayn": ((532.63, 143.12), (450.35, 8.90), (571.16, 164.78), (717.72, 20.01), (629.26, 217.02),
              (414.89, 230.47), (743.53, 257.33), (367.65, 344.14)),
    "smm": ((580.79, 54.92), (436.35, 13.04), (668.12, 169.16), (733.79, 16.86), (460.38, 245.73),
            (342.51, 214.29), (434.17, 266.74), (511.40, 330.69)),
    "aps": ((574.00, 56.47), (437.66, 16.96), (640.51, 80.81), (684.86, 48.82), (572.32, 247.61),
            (337.20, 217.22), (640.51, 279.73), (366.45, 305.55)),
    "disdain": ((586.44, 59.24), (445.85, 15.87), (673.54, 89.86), (731.95, 8.24), (476.16, 200.91),
                (246.45, 124.32), (725.42, 200.08), (347.24, 179.32)),
    "upside": ((309.81, 121.52), (259.17, 94.74), (607.96, 117.82), (622.84, 78.48), (495.39, 269.78),
               (248.32, 198.72), (635.24, 312.12), (359.62, 307.36)),
    "disco-dance": ((602.74, 36.64), (448.50, 12.93), (703.80, 60.44), (705.23, 56.96), (693.23, 249.01),
                    (477.41, 239.69), (941.94, 125.25), (664.66, 346.16)),
}
# URLB's expert returns of the quadruped tasks (URLB issue #1); the cheetah has none.
EXPERT = {"quadruped_walk": 866.0, "quadruped_run": 888.0, "quadruped_stand": 920.0, "quadruped_jump": 888.0}
MAX_RETURN = 1000.0  # every DMC task rewards each of its 1,000 steps in [0, 1]
SHORT = {"cheetah_run": "Ch. Run", "cheetah_run_backward": "Ch. Run Bwd", "cheetah_flip": "Ch. Flip",
         "cheetah_flip_backward": "Ch. Flip Bwd", "quadruped_jump": "Qd. Jump", "quadruped_run": "Qd. Run",
         "quadruped_stand": "Qd. Stand", "quadruped_walk": "Qd. Walk"}


def label_of(summary: dict) -> str:
    return "scratch" if summary.get("init") == "scratch" else summary["method"]


def finetune_runs(folder: Path):
    """(run directory, config, eval.json) of every finished finetuning run under ``folder``."""
    for path in sorted(Path(folder).rglob(EVAL)):
        config_path = path.parent / CONFIG
        if not config_path.exists():
            continue
        try:
            config = read_json(config_path)
            if config.get("task"):
                summary = read_json(path)
                for key in ("seeds", "return", "task", "method"):
                    summary[key]  # noqa: B018 (a run without them is broken)
                yield path.parent, config, summary
        except (DiscoDanceError, KeyError) as err:
            skip_broken(path.parent, err)


def collect(folder: Path) -> dict[tuple[str, str], dict[int, float]]:
    """{(label, task): {seed: final return}}; a seed in two runs counts once (the later run read)."""
    cells: dict[tuple[str, str], dict[int, float]] = {}
    for _, _, summary in finetune_runs(folder):
        cell = cells.setdefault((label_of(summary), summary["task"]), {})
        cell.update(zip(summary["seeds"], summary["return"]))
    return cells


def _fmt(values) -> str:
    values = np.asarray(list(values), float)
    std = values.std(ddof=1) if len(values) > 1 else 0.0
    return f"{values.mean():.1f} ± {std:.1f} [{len(values)}]"


def e2_table(cells) -> str | None:
    """The E.2 table: per task, ours (mean ± std [seeds]) above the paper's; the raw average over
    the tasks a row has (the paper's Avg over all eight) and the quadruped's expert-normalised mean."""
    dmc = {k: v for k, v in cells.items() if k[1] in TASKS}
    if not dmc:
        return None
    tasks = [t for t in TASKS if any(k[1] == t for k in dmc)]
    labels = sorted({k[0] for k in dmc}, key=lambda m: list(PAPER_E2).index(m) if m in PAPER_E2 else 99)
    head = "| method | " + " | ".join(SHORT[t] for t in tasks) + " | avg | quadruped / expert |"
    lines = [head, "|" + "---|" * (len(tasks) + 3)]
    for label in labels:
        ours = [dmc.get((label, t)) for t in tasks]
        means = [np.mean(list(c.values())) for c in ours if c]
        quad = [np.mean(list(c.values())) / EXPERT[t] for t, c in zip(tasks, ours) if c and t in EXPERT]
        lines.append(f"| {label} | " + " | ".join(_fmt(c.values()) if c else "–" for c in ours) +
                     f" | {np.mean(means):.1f} over {len(means)} | " + (f"{np.mean(quad):.2f}" if quad else "–") + " |")
        if label in PAPER_E2:
            paper = dict(zip(TASKS, PAPER_E2[label]))
            pmeans = [paper[t][0] for t in tasks]
            pquad = [paper[t][0] / EXPERT[t] for t in tasks if t in EXPERT]
            lines.append("| paper | " + " | ".join(f"{paper[t][0]:.1f} ± {paper[t][1]:.1f}" for t in tasks) +
                         f" | {np.mean(pmeans):.1f} | " + (f"{np.mean(pquad):.2f}" if pquad else "–") + " |")
    return "\n".join(lines)


def score_matrices(cells, tasks=None) -> dict[str, np.ndarray]:
    """Per label, the (seeds, tasks) matrix of returns / 1,000 over the tasks every label has and
    the seeds every one of its tasks has (rliable's layout: runs x tasks)."""
    dmc = {k: v for k, v in cells.items() if k[1] in TASKS}
    labels = sorted({k[0] for k in dmc})
    tasks = tasks or [t for t in TASKS if all((m, t) in dmc for m in labels)]
    out = {}
    for label in labels:
        seeds = sorted(set.intersection(*(set(dmc[(label, t)]) for t in tasks))) if tasks else []
        if seeds:
            out[label] = np.array([[dmc[(label, t)][s] / MAX_RETURN for t in tasks] for s in seeds])
    return out


AGGREGATES = ("IQM", "Mean", "Median", "Optimality gap")


def aggregates(matrices: dict[str, np.ndarray], reps: int = 2000, seed: int = 0):
    """rliable's IQM, mean, median and optimality gap of each label's scores with stratified-
    bootstrap 95% intervals: ({label: (4,)}, {label: (2, 4)})."""
    need("rliable")
    from rliable import library as rly
    from rliable import metrics

    def fn(x):
        return np.array([metrics.aggregate_iqm(x), metrics.aggregate_mean(x), metrics.aggregate_median(x),
                         metrics.aggregate_optimality_gap(x)])

    # rliable's stratified bootstrap draws its indices from NumPy's global generator and ignores
    # its random_state, so the intervals are reproducible only with that generator seeded: seeded
    # here and restored after, leaving the caller's random state as it was.
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():  # (rliable hands arch a RandomState the way arch now deprecates)
            warnings.simplefilter("ignore", FutureWarning)
            return rly.get_interval_estimates(matrices, fn, reps=reps, random_state=np.random.RandomState(seed))
    finally:
        np.random.set_state(saved)


def aggregates_table(matrices) -> str | None:
    if not matrices:
        return None
    points, intervals = aggregates(matrices)
    lines = ["| method | runs (seeds x tasks) | " + " | ".join(AGGREGATES) + " |", "|---|---|" + "---|" * 4]
    for label, m in matrices.items():
        cells = [f"{points[label][i]:.3f} [{intervals[label][0][i]:.3f}, {intervals[label][1][i]:.3f}]"
                 for i in range(4)]
        lines.append(f"| {label} | {m.shape[0]} x {m.shape[1]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def goal_curves(folder: Path) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray, int]]:
    """{(label, env): (env steps, seeds that have reached the goal by then, seeds)} from the
    returns.csv of every Ant goal run under ``folder`` (the run's own protocol)."""
    curves: dict[tuple[str, str], dict] = {}
    for run_dir, config, summary in finetune_runs(folder):
        if config["task"] != "goal":
            continue
        protocol = actions_name(config.get("eval_deterministic"))
        first = dict(zip(summary["seeds"], summary["protocols"][protocol]["reached_at"]))
        steps = sorted({int(r["env_steps"]) for r in read_table(run_dir / RETURNS)})
        entry = curves.setdefault((label_of(summary), config["env"]), {"first": {}, "steps": set()})
        entry["first"].update(first)
        entry["steps"].update(steps)
    out = {}
    for key, entry in curves.items():
        steps = np.array(sorted(entry["steps"]))
        reached = np.array([sum(1 for f in entry["first"].values() if f is not None and f <= s) for s in steps])
        out[key] = (steps, reached, len(entry["first"]))
    return out


def goal_table(curves) -> str | None:
    if not curves:
        return None
    lines = ["| method | maze | seeds that reached the goal | first reached (env steps, median) |", "|---|---|---|---|"]
    for (label, env), (steps, reached, n) in sorted(curves.items()):
        firsts = [s for s, r, prev in zip(steps, reached, np.r_[0, reached[:-1]]) for _ in range(r - prev)]
        median = f"{int(np.median(firsts)):,}" if firsts else "–"
        lines.append(f"| {label} | {env} | {int(reached[-1]) if len(reached) else 0}/{n} | {median} |")
    return "\n".join(lines)


def aggregate_figure(matrices, path: Path) -> Path:
    """rliable's interval plot of the four aggregates, and the performance profiles (the
    fraction of runs above each score, with 95% bands), side by side."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    need("rliable")
    from rliable import library as rly
    from rliable import plot_utils

    points, intervals = aggregates(matrices)
    fig, axes = plot_utils.plot_interval_estimates(points, intervals, metric_names=list(AGGREGATES),
                                                   algorithms=list(matrices), xlabel="return / 1,000",
                                                   # (in figure coordinates: a short figure needs it lower)
                                                   xlabel_y_coordinate=-0.1 - 0.6 / len(matrices))
    path = Path(path)
    fig.savefig(path.with_name(path.stem + "-aggregates.png"), dpi=130, bbox_inches="tight")
    plt.close(fig)
    thresholds = np.linspace(0.0, 1.0, 41)
    profiles, bands = rly.create_performance_profile(matrices, thresholds)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    plot_utils.plot_performance_profiles(profiles, thresholds, performance_profile_cis=bands, ax=ax,
                                         xlabel=r"return / 1,000 ($\tau$)")
    ax.legend(list(matrices), fontsize=8)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def goal_figure(curves, path: Path) -> Path:
    """Seeds that have reached the goal against finetuning env steps, one line per (method, maze)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    for (label, env), (steps, reached, n) in sorted(curves.items()):
        ax.step(steps, reached, where="post", label=f"{label} ({env}, {n} seeds)")
    ax.set_xlabel("finetuning env steps")
    ax.set_ylabel("seeds that reached the goal")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return Path(path)
