"""Figures: the paper's skill plot and the coverage-over-training curve."""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from discodance.eval.summary import evaluations_of  # noqa: E402

GUIDE_COLOR = "#d62728"


def draw_walls(ax, env) -> None:
    for (x0, y0), (x1, y1) in env.walls:  # (a Gymnasium environment's plane has none)
        ax.plot([x0, x1], [y0, y1], color="black", lw=2.0, solid_capstyle="round", zorder=3)
    (xmin, xmax), (ymin, ymax) = env.extent
    ax.set_xlim(xmin - 0.1, xmax + 0.1)
    ax.set_ylim(ymin - 0.1, ymax + 0.1)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _save(fig, path: Path, suptitle: str = "", dpi: int = 130) -> Path:
    """Title, lay out, write and close a figure."""
    if suptitle:
        fig.suptitle(suptitle, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return Path(path)


def skill_colors(n: int):
    cmap = plt.get_cmap("hsv")
    return [cmap(i / max(n, 1)) for i in range(n)]


def draw_skills(ax, env, positions, active, guide: int | None, title: str = "", start: int = 0,
                node_ends: int | None = None) -> None:
    """Every active skill's rollouts (K, E, T+1, 2) in its own colour, the guide bold red.

    For a skill tree (UPSIDE) each node's own part starts at index ``start`` (after its
    ancestors') and its directed part ends ``node_ends`` steps later, marked by a dot.
    """
    draw_walls(ax, env)
    skills = np.nonzero(active)[0]
    colors = skill_colors(len(skills))
    for color, k in zip(colors, skills):
        if guide is not None and k == guide:
            continue
        for path in positions[k]:
            ax.plot(path[start:, 0], path[start:, 1], color=color, lw=0.8, alpha=0.8, zorder=1)
            if node_ends is not None:
                ax.plot(*path[start + node_ends], marker="o", color=color, ms=3, zorder=2)
    if guide is not None and guide >= 0 and active[guide]:
        for path in positions[guide]:
            ax.plot(path[:, 0], path[:, 1], color=GUIDE_COLOR, lw=2.6, zorder=2)
    start = positions[skills[0], 0, 0] if len(skills) else None
    if start is not None:
        ax.plot(*start, marker="o", color="black", ms=4, zorder=4)
    ax.set_title(title, fontsize=9)


def projected_skills_figure(positions, active, titles, path: Path, suptitle: str = "") -> Path:
    """One panel per seed: every active skill's rollouts (S, K, E, T+1, d) projected onto the two
    principal axes of all its points (for discriminator spaces of more than two dimensions)."""
    n = len(positions)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.6), squeeze=False)
    for ax, seed_positions, seed_active, title in zip(axes[0], positions, active, titles):
        skills = np.nonzero(seed_active)[0]
        points = np.asarray(seed_positions[skills], np.float64)
        flat = points.reshape(-1, points.shape[-1])
        mean = flat.mean(0)
        axes_2d = np.linalg.svd(flat - mean, full_matrices=False)[2][:2].T  # (d, 2)
        for color, k in zip(skill_colors(len(skills)), range(len(skills))):
            for path_ in points[k]:
                xy = (path_ - mean) @ axes_2d
                ax.plot(xy[:, 0], xy[:, 1], color=color, lw=0.6, alpha=0.7)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("first principal axis", fontsize=8)
        ax.set_ylabel("second principal axis", fontsize=8)
    return _save(fig, path, suptitle, dpi=110)


def frames_figure(frames, labels, path: Path, suptitle: str = "") -> Path:
    """A strip of frames per skill, one row each: frames (K, F, H, W, 3), labels (K,)."""
    k, f = frames.shape[:2]
    fig, axes = plt.subplots(k, 1, figsize=(1.3 * f, 1.05 * k + 0.4), squeeze=False)
    for ax, strip, label in zip(axes[:, 0], frames, labels):
        ax.imshow(np.concatenate(list(strip), axis=1))
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_ylabel(label, fontsize=7, rotation=0, ha="right", va="center")
    return _save(fig, path, suptitle, dpi=110)


def skills_figure(env, positions, active, guides, titles, path: Path, suptitle: str = "", **tree) -> Path:
    """One panel per seed: positions (S, K, E, T+1, 2), active (S, K), guides (S,);
    ``tree`` passes ``start`` and ``node_ends`` for a skill tree (see ``draw_skills``)."""
    n = len(positions)
    cols = min(n, 5)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(max(3.2 * cols, 4.5), 3.3 * rows + 0.6), squeeze=False)
    for i, ax in enumerate(axes.flat):
        if i < n:
            draw_skills(ax, env, positions[i], active[i], guides[i], titles[i], **tree)
        else:
            ax.axis("off")
    return _save(fig, path, textwrap.fill(suptitle, width=int(14 * max(3.2 * cols, 4.5))), dpi=130)


def coverage_curve(rows: list[dict], path: Path, label: str = "", ax=None, color=None) -> Path | None:
    """Mean coverage over seeds against env steps, shaded one sample std either side.

    ``rows`` are coverage.csv rows (seed, env_steps, coverage), of one run or several. A point is
    every seed's n-th evaluation, at their mean env steps: the seeds of two runs line up even
    where their evaluations fall in different chunks (DISCO-DANCE's random walks add env steps).
    """
    if not rows:
        return None
    evals = list(evaluations_of(rows).values())
    points = [[e[i] for e in evals if i < len(e)] for i in range(max(map(len, evals)))]
    steps = np.array([np.mean([s for s, _ in point]) for point in points])
    cov = [np.array([c for _, c in point], float) for point in points]
    mean = np.array([c.mean() for c in cov])
    std = np.array([c.std(ddof=1) if len(c) > 1 else 0.0 for c in cov])
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(5, 3.4))
    n_seeds = len(evals)
    # markers at the evaluations: a curve of a single evaluation is still seen
    seeds = f"{n_seeds} seed" + ("s" if n_seeds != 1 else "")
    line, = ax.plot(steps, mean, color=color, marker="o", ms=3, label=f"{label} ({seeds})" if label else seeds)
    ax.fill_between(steps, mean - std, mean + std, color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("state coverage (%)")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    if own:
        ax.set_title("coverage during training (mean ± std over seeds)", fontsize=9)
        fig.tight_layout()
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return Path(path)


def compare_coverage(curves: dict[str, list[dict]], path: Path, title: str = "") -> Path:
    """Several runs' coverage curves on one axis; ``curves`` maps a label to coverage.csv rows."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for label, rows in curves.items():  # a run's label lists the settings it changed: wrap it
        coverage_curve(rows, path, label=textwrap.fill(label, 40, subsequent_indent="  "), ax=ax)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)


def panels_figure(panels, path: Path, suptitle: str = "") -> Path:
    """One panel per (env, positions (K, E, T+1, 2), active (K,), guide, title)."""
    n = len(panels)
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.3 * rows + 0.5), squeeze=False)
    for ax, panel in zip(axes.flat, panels):
        env, positions, active, guide, title = panel
        draw_skills(ax, env, positions, active, guide if guide >= 0 else None, title)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    return _save(fig, path, suptitle, dpi=130)
