"""What a run, a sweep and a set of finetuning runs end with: their figures and tables.

``discodance plot`` and ``discodance table`` call these (``cli.py``), as does the end of a training;
the figures themselves are drawn by ``eval/plots.py`` and the finetuning's by ``eval/downstream.py``,
the coverage tables made by ``eval/tables.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import jax
import numpy as np

from discodance import methods
from discodance.core import rundir
from discodance.core.errors import DiscoDanceError
from discodance.core.rundir import CONFIG, COVERAGE, COVERAGE_FIGURE, EVAL, read_table
from discodance.eval import downstream, plots, tables
from discodance.eval.paper import NAMES
from discodance.eval.summary import skip_broken
from discodance.presets import describe_settings, run_label, settings_changed
from discodance.sweep import sweep_runs
from discodance.training import checkpoint as ckpt
from discodance.training.trainer import Run, load_rollouts, load_state, open_run


# ---------------------------------------------------------------------------------------- a run
def run_figures(run: Run, rollouts: dict, out: Path) -> list[Path]:
    """The paper-style skills figure and the coverage curve of a run, as PNG files in ``out`` (a
    strip of rendered frames besides on a MuJoCo simulator)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    steps = int(rollouts["env_steps"].max())
    if run.env.extent is None:  # no plane to draw on (DMC): the trajectories in the discriminator's space
        titles = [f"seed {s}: {int(a.sum())} skills" for s, a in zip(run.seeds, rollouts["active"])]
        return [plots.projected_skills_figure(rollouts["positions"], rollouts["active"], titles,
                                              out / rundir.SKILLS_FIGURE, suptitle=f"{run.cfg.method} on {run.cfg.env} "
                                              f"after {steps:,} env steps")] + frames_figures(run, out)
    titles = [f"seed {s}: {c:.1f}% coverage, {int(a.sum())} skills"
              for s, c, a in zip(run.seeds, rollouts["coverage"], rollouts["active"])]
    what, hints = methods.get(run.cfg.method).figure_hints(run.cfg)
    if run.cfg.guide.reward and (np.asarray(rollouts["guides"]) < 0).all():
        what = "(no guide chosen)"
    written = [plots.skills_figure(run.env, rollouts["positions"], rollouts["active"], rollouts["guides"], titles,
                                   out / rundir.SKILLS_FIGURE, suptitle=f"{run.cfg.method} on {run.cfg.env} after "
                                   f"{steps:,} env steps {what}", **hints)]
    curve = plots.coverage_curve(rundir.read_table(run.dir / rundir.COVERAGE), out / rundir.COVERAGE_FIGURE,
                                 label=run.cfg.method)
    return written + ([curve] if curve else [])


def frames_figures(run: Run, out: Path, most: int = 10) -> list[Path]:
    """``frames.png``: a strip of rendered frames for each of up to ``most`` skills of the first
    seed, from the run's checkpoint (a simulator the renderer can film, discrete skills); none
    where there is no checkpoint, no renderer (no EGL) or no such skills."""
    from discodance.eval.frames import skill_frames

    method = methods.get(run.cfg.method)
    if not ((run.env.sim is not None and run.env.sim.model is not None) and ckpt.find(run.dir) and method.discrete
            and method.one_policy_per_skill):  # (a MuJoCo simulator: the Ant mazes, DMC)
        return []
    state, _ = load_state(run)
    actor = jax.tree.map(lambda x: x[0], state.agent.actor)
    skills = np.flatnonzero(np.asarray(state.skills.active[0]))[:most]
    try:
        frames = skill_frames(run.env.sim, actor, skills, run.env.episode_length)
    except Exception as err:  # no GL context here: the figure is a nicety, the run's result is kept
        print(f"no frames figure: the renderer could not start ({type(err).__name__}: {err})", file=sys.stderr)
        return []
    return [plots.frames_figure(frames, [f"skill {k}" for k in skills], out / rundir.FRAMES_FIGURE,
                                suptitle=f"{run.cfg.method} on {run.cfg.env}, seed {run.seeds[0]}: each skill's "
                                         f"policy mean from a reset")]


def compare_figure(runs: list[Run], out: Path) -> Path:
    """Several runs' coverage curves on one axis (mean ± std over each run's seeds)."""
    names = [run_label(r.cfg.to_dict()) for r in runs]
    labels = [n if names.count(n) == 1 else f"{n} ({r.dir})" for n, r in zip(names, runs)]
    curves = {label: read_table(r.dir / COVERAGE) for label, r in zip(labels, runs)}
    return plots.compare_coverage(curves, Path(out) / COVERAGE_FIGURE,
                                  title=f"state coverage on {runs[0].cfg.env} (mean ± std over seeds)")


# -------------------------------------------------------------------------------------- a sweep
def sweep_figures(sweep_dir: Path, out: Path) -> list[Path]:
    """Per maze, every method's coverage curve on one axis, and every method's skills side by
    side (its lowest seed that can be drawn): on Bottleneck, the paper's Figure 4."""
    out.mkdir(parents=True, exist_ok=True)
    runs = sweep_runs(sweep_dir)
    written = []
    for env in dict.fromkeys(run["env"] for run in runs):
        name = env.replace("/", "-").replace(".", "_")
        here = [run for run in runs if run["env"] == env]
        labels, curves = {}, {}
        for run in here:
            try:  # a broken run is named and left out; the others are drawn
                labels[run["path"]] = _run_label(sweep_dir / run["path"], run["method"])
                rows = read_table(sweep_dir / run["path"] / COVERAGE)
            except (DiscoDanceError, KeyError, TypeError, ValueError) as err:
                skip_broken(sweep_dir / run["path"], err)
                continue
            curves.setdefault(labels[run["path"]], []).extend(rows)
        here = [run for run in here if run["path"] in labels]
        written.append(plots.compare_coverage(curves, out / f"coverage-{name}.png",
                                              title=f"state coverage on {env} (mean ± std over seeds)"))
        panels = []
        for group in panel_groups(here, lambda run: labels[run["path"]]):
            panel = _first_skills_panel(sweep_dir, group)
            if panel:
                panels.append(panel)
        if panels:
            written.append(plots.panels_figure(panels, out / f"skills-{name}.png",
                                               f"skills of every method on {env} (lowest seed drawn; guide in bold red)"))
    return written


def panel_groups(runs: list[dict], label) -> list[list[dict]]:
    """The candidate runs of each skills panel: one group per ``label(run)``, in sweep order,
    its runs by first seed. A panel draws its group's first drawable run, so a later run of
    another seed stands in for one made before rollouts were kept."""
    groups: dict[str, list[dict]] = {}
    for run in runs:
        groups.setdefault(label(run), []).append(run)
    return [sorted(group, key=lambda run: run["first_seed"]) for group in groups.values()]


def _run_label(run_dir: Path, method: str) -> str:
    """The run's name in a figure, as in the tables (``presets.run_label``); ``method`` until
    the run has written its configuration."""
    config = run_dir / CONFIG
    return run_label(rundir.read_json(config)) if config.exists() else method


def _first_skills_panel(sweep_dir: Path, group: list[dict]):
    """The panel of the group's lowest seed that can be drawn; if none can, say why of each."""
    reasons = []
    for run in group:
        try:
            panel = _skills_panel(sweep_dir / run["path"])
        except DiscoDanceError as err:
            reasons.append(err)
            continue
        if panel:
            return panel
    for reason in reasons:
        print(f"left out of the skills figure: {reason}", file=sys.stderr)
    return None


def _skills_panel(run_dir: Path):
    """(env, positions, active, guide, title) of a run's first seed, or None if it has not
    been evaluated; CheckpointError if it has neither rollouts nor a checkpoint to draw from."""
    if not (run_dir / EVAL).exists():
        return None
    opened = open_run(run_dir)
    rollouts = load_rollouts(opened)
    changed = describe_settings(settings_changed(opened.cfg.to_dict()))
    label = " ".join(filter(None, [NAMES.get(opened.cfg.method, opened.cfg.method),
                                   f"({opened.cfg.variant})" if opened.cfg.variant else "",
                                   f"({changed})" if changed else ""]))
    return (opened.env, rollouts["positions"][0], rollouts["active"][0], int(rollouts["guides"][0]),
            f"{label}, seed {opened.cfg.seed}: {rollouts['coverage'][0]:.1f}%")


# The coverage tables ``discodance table`` writes: (file name, maker, title).
TABLES = (("table1", tables.table1, "Table 1(a): state coverage on the 2D mazes"),
          ("table2", tables.table2, "Table 2: DISCO-DANCE's components on Bottleneck"),
          ("table1b", tables.table1b, "Table 1(b): state coverage on the Ant mazes"),
          ("table3", tables.table3, "Table 3: r_skill with and without the guide on Ant Π"),
          ("others", tables.others, "Runs neither paper table shows (variants, changed settings, other mazes)"))


def coverage_tables(cells: dict, mean_cells: dict, out: Path, at: int | None) -> tuple[list[str], list[str]]:
    """The coverage tables of ``cells`` (both protocols) as ``out``/<name>.md and .tex, and the
    cells more than one paper std off as gaps.md; a table with no cells has its stale files removed.
    Returns what to print (a title and the markdown of each) and the files written."""
    out.mkdir(parents=True, exist_ok=True)
    printed, written = [], []
    for name, make, title in TABLES:
        table = make(cells, mean_cells=mean_cells)
        if table is None:
            (out / f"{name}.md").unlink(missing_ok=True)  # a stale one from an earlier run
            (out / f"{name}.tex").unlink(missing_ok=True)
            continue
        markdown = table + "\n\n" + tables.note(at) + "\n"
        (out / f"{name}.md").write_text(markdown)
        (out / f"{name}.tex").write_text(make(cells, latex=True, mean_cells=mean_cells) + "\n")
        printed.append(f"{title}\n\n{markdown}")
        written += [f"{name}.md", f"{name}.tex"]
    gaps = tables.gaps_table(tables.paper_gaps(cells, mean_cells))
    (out / "gaps.md").unlink(missing_ok=True)
    if gaps:
        markdown = f"{gaps}\n\n{tables.GAPS_NOTE}\n"
        (out / "gaps.md").write_text(markdown)
        printed.append(f"Cells more than one of the paper's standard deviations from its mean\n\n{markdown}")
        written.append("gaps.md")
    return printed, written


# --------------------------------------------------------------------------------- finetuning
def finetune_figures(folder: Path, out: Path) -> list[Path] | None:
    """The finetuning figures of the runs under ``folder``: the aggregates and performance
    profiles of the DMC tasks, the goal-reaching curves of the Ant mazes; None if it has none."""
    cells = downstream.collect(folder)
    if not cells:
        return None
    out.mkdir(parents=True, exist_ok=True)
    written = []
    matrices = downstream.score_matrices(cells)
    if matrices:
        path = downstream.aggregate_figure(matrices, out / "finetune-profiles.png")
        written += [path, path.with_name(path.stem + "-aggregates.png")]
    curves = downstream.goal_curves(folder)
    if curves:
        written.append(downstream.goal_figure(curves, out / "goal-reaching.png"))
    return written


def finetune_tables(folder: Path) -> str | None:
    """The finetuning tables of the runs under ``folder`` as markdown, or None if it has none."""
    cells = downstream.collect(folder)
    if not cells:
        return None
    parts = []
    table = downstream.e2_table(cells)
    if table:
        parts += ["Appendix E.2: returns after finetuning (ours: mean ± std [seeds] of the policy mean's final "
                  "return; paper: 15 seeds, 100k frames after 2M of pretraining)", table]
        agg = downstream.aggregates_table(downstream.score_matrices(cells))
        if agg:
            parts += ["Aggregates over the tasks every row has (rliable, returns / 1,000, stratified-bootstrap 95% "
                      "intervals)", agg]
    goal = downstream.goal_table(downstream.goal_curves(folder))
    if goal:
        parts += ["Ant goal reaching: seeds whose evaluation came within success_radius of the goal", goal]
    return "\n\n".join(parts)
