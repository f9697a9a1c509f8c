"""The paper's tables from a sweep: Table 1(a) (every method on every 2D maze) and Table 2
(DISCO-DANCE's components on Bottleneck), next to the paper's numbers, as Markdown and LaTeX.

A cell is the mean +- sample std of the final coverage over every seed of the cell's runs.
The best mean of a column is bold (ties: all of them). A cell is marked when it has no runs
(-), when its runs stopped short of the paper's budget (dagger, with their env steps), and with
its seed count. Runs with settings other than their preset's, or evaluated under another
protocol, are cells of their own. ``collect(..., at=N)`` reads every run at one budget N from
its coverage.csv. ``paper_gaps`` lists the cells more than one of the paper's standard
deviations from the paper's mean (gaps.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from discodance.core.errors import DiscoDanceError
from discodance.core.rundir import CONFIG, COVERAGE, EVAL, read_json
from discodance.core.types import actions_name
from discodance.eval import paper, stats
from discodance.eval.summary import at_budget, evaluations, mean_std, skip_broken
from discodance import methods
from discodance.compat import eval_summary, migrate
from discodance.config import build, flatten
from discodance.presets import Label, run_label, split_method


@dataclass
class Cell:
    by_seed: dict[int, tuple[int, float]]  # {seed: (env steps, coverage)}
    budget: int         # the paper's budget for the cell
    reach: dict[int, int] = field(default_factory=dict)  # {seed: env steps its counted run trained}

    @property
    def coverage(self) -> list[float]:
        return [coverage for _, coverage in self.by_seed.values()]

    @property
    def env_steps(self) -> int:
        """The fewest env steps any of its seeds trained."""
        return min(steps for steps, _ in self.by_seed.values())

    @property
    def most_env_steps(self) -> int:
        """The most env steps any of its seeds trained (a cell whose seeds are still being
        brought to the budget one by one mixes both)."""
        return max(steps for steps, _ in self.by_seed.values())

    def add(self, seed: int, steps: int, coverage: float, reach: int | None = None) -> None:
        """Count a seed once: a seed found in two run directories (a run trained again, longer,
        in a new ``--out``, say) counts from the run that trained furthest (``reach``, its last
        evaluation; ``steps`` by default), at every budget the table is read at."""
        reach = steps if reach is None else reach
        if seed not in self.reach or reach > self.reach[seed]:
            self.by_seed[seed], self.reach[seed] = (steps, coverage), reach

    @property
    def short(self) -> bool:
        return self.env_steps < self.budget

    @property
    def stats(self) -> tuple[float, float]:
        return mean_std(self.coverage)


def collect(sweep_dir: Path, at: int | None = None, actions: str = "sampled") -> dict[tuple[str, str], Cell]:
    """Every run under ``sweep_dir`` evaluated with ``actions`` ("sampled" or "policy-mean",
    docs/coverage.md): {(maze, label): Cell}, the label ``method[+variant]`` followed by any
    settings the run changed from that preset (``presets.run_label``), and "[whole executions]"
    for UPSIDE runs evaluated past the episode length.

    By default a run counts once finished (its eval.json, whose ``protocols`` hold each
    protocol; an eval.json written before them holds only its run's own). With ``at``, every
    run counts at its evaluation for a budget of ``at`` env steps (``summary.at_budget``, from
    coverage.csv, which holds the run's own protocol), finished or not: one budget for runs
    trained to different lengths.
    """
    cells: dict[tuple[str, str], Cell] = {}
    marker = COVERAGE if at is not None else EVAL
    for path in sorted(Path(sweep_dir).rglob(marker)):
        if not (path.parent / CONFIG).exists():
            continue
        try:
            _collect_run(cells, path, at, actions)
        except (DiscoDanceError, KeyError, TypeError, ValueError, AttributeError) as err:
            skip_broken(path.parent, err)
    return cells


def _collect_run(cells: dict, path: Path, at: int | None, actions: str) -> None:
    """Add one run (``path``, its eval.json or coverage.csv) to ``cells``."""
    config = read_json(path.parent / CONFIG)
    if config.get("task"):  # a finetuning run: its tables are eval/downstream.py's
        return
    if at is None:
        summary = read_json(path)
        config = {**config, **_protocol(summary)}
        summary = eval_summary(summary, config.get("seed", 0), horizon_of(config))
        coverage, horizon = protocol_coverage(summary, actions)
        if coverage is None or all(c is None for c in coverage):  # (no 2-D position, as on DMC)
            return
        chosen = {seed: (steps, cov, steps) for seed, steps, cov in zip(summary["seeds"], summary["env_steps"], coverage)}
    else:
        if own_actions(config) != actions:
            return
        horizon = horizon_of(config)
        chosen = {seed: (*at_budget(evals, at), evals[-1][0]) for seed, evals in evaluations(path.parent).items()}
    if not chosen:
        return
    maze = config["env"].partition("/")[2] if config["env"].startswith("maze/") else config["env"]
    label = run_label(config, horizon)
    cell = cells.setdefault((maze, label), Cell({}, paper.BUDGET.get(maze, config["steps"])))
    for seed, (steps, coverage, reach) in chosen.items():
        cell.add(seed, steps, coverage, reach)


def own_actions(config: dict) -> str:
    """The protocol of a run's own evaluations (its coverage.csv, its eval.json's top level)."""
    flat = migrate(flatten(config))
    return actions_name(flat.get("eval_deterministic"))


def horizon_of(config: dict) -> str:
    """How far a run's evaluation rollouts went, as its method says (``Method.eval_horizon``):
    "episode", or UPSIDE's "execution"."""
    cfg = build(migrate(flatten(config)))  # (not validated: a table reads runs of every version as they were made)
    return methods.get(cfg.method).eval_horizon(cfg)


def protocol_coverage(summary: dict, actions: str) -> tuple[list[float] | None, str]:
    """An eval.json's coverage per seed under ``actions`` (None where it was not evaluated so),
    and the horizon it was evaluated at."""
    entry = summary["protocols"].get(actions)
    return (None, summary["horizon"]) if entry is None else (entry["coverage"], entry.get("horizon", summary["horizon"]))


def _protocol(summary: dict) -> dict:
    """How an eval.json was evaluated, as settings: a run re-evaluated in place with another
    number of rollouts gets its own row, as any changed setting; its actions are a column."""
    keys = {"deterministic": "eval_deterministic", "eval_episodes": "eval_episodes"}
    return {setting: summary[key] for key, setting in keys.items() if key in summary}


def best_means(cells: dict, rows, columns) -> set[tuple[str, str]]:
    """The (column, row) keys holding the best mean of each column."""
    best = set()
    for col in columns:
        means = {row: cells[(col, row)].stats[0] for row in rows if (col, row) in cells}
        if means:
            top = max(means.values())
            best |= {(col, row) for row, m in means.items() if abs(m - top) < 1e-9}
    return best


def _fmt(mean: float, std: float) -> str:
    return f"{mean:.1f} ± {std:.1f}"


def _cell_text(cells, key, best, latex: bool) -> str:
    return "–" if key not in cells else _one_cell_text(cells[key], key in best, latex)


def _one_cell_text(cell: Cell, bold: bool, latex: bool) -> str:
    """``mean ± std`` (bold if asked), the dagger and budget of a short cell, its seed count. A
    cell of one seed shows its value alone: it has no spread to give."""
    mean, std = cell.stats
    text = _fmt(mean, std) if len(cell.coverage) > 1 else f"{mean:.1f}"
    if bold:
        text = f"\\textbf{{{text}}}" if latex else f"**{text}**"
    marks = ("$^\\dagger$" if latex else "†") if cell.short else ""
    budget = f", {_steps_span(cell)}" if cell.short else ""
    return f"{text}{marks} [{len(cell.coverage)}{budget}]"


def _steps(n: int) -> str:
    """Three significant figures: 1500000 -> '1.5M', 300000 -> '300k', 213500 -> '214k'
    (a DISCO-DANCE run's random-walk steps make its counts uneven)."""
    return f"{n / 1e6:.3g}M" if n >= 1_000_000 else f"{n / 1e3:.3g}k"


def _steps_span(cell: Cell) -> str:
    """A cell's env steps per seed: '100k', or '100k–2M' where its seeds trained for different
    lengths, so that a mean over a mix is not read as a mean at the fewest."""
    fewest, most = _steps(cell.env_steps), _steps(cell.most_env_steps)
    return fewest if fewest == most else f"{fewest}–{most}"


def render(cells, rows: dict[str, str], columns: dict[str, str], paper_numbers, latex: bool,
           mean_cells: dict | None = None) -> str:
    """A table: one row per method; for each column our cell (sampled actions), our cell with
    the policy mean where ``mean_cells`` is given, and the paper's (where ``paper_numbers``),
    side by side. Bold is the best sampled mean of a column."""
    best = best_means(cells, rows, columns)
    parts = ["ours"] + (["ours, policy mean"] if mean_cells is not None else []) + \
        (["paper"] if paper_numbers is not None else [])
    header = ["method"] + ([f"{name} ({part})" for name in columns.values() for part in parts]
                           if len(parts) > 1 else list(columns.values()))
    lines = []
    for row, label in rows.items():
        line = [latex_text(label) if latex else label]
        for col in columns:
            line.append(_cell_text(cells, (col, row), best, latex))
            if mean_cells is not None:
                line.append(_cell_text(mean_cells, (col, row), set(), latex))
            if paper_numbers is not None:
                reported = paper_numbers(row, col)
                line.append("–" if reported is None else _fmt(*reported))
        lines.append(line)
    if latex:
        spec = "l" + "r" * (len(header) - 1)
        body = " \\\\\n".join(" & ".join(line).replace("±", "$\\pm$").replace("–", "--") for line in lines)
        head = " & ".join(latex_text(h) for h in header)
        return f"\\begin{{tabular}}{{{spec}}}\n\\toprule\n{head} \\\\\n\\midrule\n{body} \\\\\n\\bottomrule\n\\end{{tabular}}"
    sep = "|" + "|".join("---" for _ in header) + "|"
    return "\n".join(["| " + " | ".join(header) + " |", sep] + ["| " + " | ".join(line) + " |" for line in lines])


_LATEX_SPECIAL = {"\\": r"\textbackslash{}", "_": r"\_", "&": r"\&", "%": r"\%", "#": r"\#", "$": r"\$",
                  "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}


def latex_text(text: str) -> str:
    """Plain text (a run's label, e.g. ``disco-dance (guide.stall_steps=250000)``) as LaTeX source."""
    return "".join(_LATEX_SPECIAL.get(c, c) for c in text)


def note(at: int | None = None) -> str:
    """The legend under a table."""
    what = "the final state coverage" if at is None else \
        f"the state coverage at each seed's first evaluation at or after {at:,} env steps (its last if it stopped earlier)"
    return NOTE.replace("the final state coverage", what)


NOTE = ("Mean ± sample std over seeds of the final state coverage (%), every skill rolled out for the "
        "environment's episode length from a fresh reset, its actions sampled (ours) or the policy's mean "
        "(ours, policy mean); [n] seeds (one seed: its value alone); bold: best sampled mean of the column; † fewer env steps than the paper's budget (2M on the 5x5 mazes, 5M on Bottleneck and the Ant mazes), the "
        "cell's env steps per seed given after its seed count (fewest–most where its seeds differ); – no runs. "
        "The paper reports 10 seeds.")


def _maze_name(maze: str) -> str:
    """The paper's name of a maze (Y, Bottleneck); a user's map by its own name."""
    if maze not in paper.TABLE1_MAZES:
        return maze
    return maze.upper() if len(maze) == 1 else maze.capitalize()


# The growth rule DISCO-DANCE's rows are also shown under: the paper's text, the default's before
# it became the release's (docs/presets.md, "The growth rule"); each row beside the paper's number.
OLD_RULE = "paper-rule"


def _title(method: str) -> str:
    return paper.NAMES.get(method) or methods.get(method).title or method


def _beyond(cells, listed, columns, variants=("",)) -> list[str]:
    """The methods other than ``listed`` (and the random floor) with runs on ``columns`` at
    their preset (or one of ``variants``): METRA on the 2D mazes, a user's own method. Their rows
    are marked as beyond the paper's table, its cells empty."""
    found = set()
    for col, label in cells:
        method = split_method(label.split(" ")[0])[0]  # (a caller's key may be a plain str)
        if col in columns and method not in listed and method != "random" and any(
                label == Label(method, v) for v in variants):
            found.add(method)
    return sorted(found)


BEYOND = " (not in the paper's table)"


def _table1_spec(cells, mean_cells):
    if not any(maze in paper.TABLE1_MAZES for maze, _ in set(cells) | set(mean_cells or {})):
        return None
    rows = {Label(m): paper.NAMES[m] for m in paper.TABLE1_METHODS}
    rows[Label("disco-dance", rule=OLD_RULE)] = paper.NAMES["disco-dance"] + " (the paper's text of the growth rule)"
    rows.update({Label(m): _title(m) + BEYOND for m in _beyond(cells, paper.TABLE1_METHODS, paper.TABLE1_MAZES)})
    cols = {m: _maze_name(m) for m in paper.TABLE1_MAZES}
    return rows, cols, lambda r, c: paper.TABLE1.get(r.method, {}).get(c)


def table1(cells, latex: bool = False, mean_cells: dict | None = None) -> str | None:
    """Table 1(a), the 2D mazes; None without runs on them."""
    return _rendered(_table1_spec(cells, mean_cells), cells, latex, mean_cells)


def _table2_spec(cells, mean_cells):
    if not any(maze == "bottleneck" for maze, _ in set(cells) | set(mean_cells or {})):
        return None
    rows = {Label(*split_method(k)): v for k, v in paper.TABLE2_ROWS.items()}
    rows.update({Label(*split_method(k), rule=OLD_RULE): v + " (the paper's growth rule)"
                 for k, v in paper.TABLE2_ROWS.items() if k != "diayn"})
    return rows, {"bottleneck": "Bottleneck"}, lambda r, c: paper.TABLE2.get(r.preset)


def table2(cells, latex: bool = False, mean_cells: dict | None = None) -> str | None:
    """Table 2, DISCO-DANCE's components on Bottleneck; None without runs there."""
    return _rendered(_table2_spec(cells, mean_cells), cells, latex, mean_cells)


def _rendered(spec, cells, latex, mean_cells) -> str | None:
    return None if spec is None else render(cells, *spec, latex, mean_cells)


# The CPU-sized presets of the Ant and DMC runs (presets.VARIANTS): their rows are named as such.
CPU_VARIANTS = {"cpu": "cpu preset"}


def _ant_rows(cells, listed, names, mazes, beyond_all_but=None) -> dict:
    """Each method's row at the paper's preset, and at each CPU preset where it has runs on
    ``mazes``; with ``beyond_all_but``, rows of the methods neither in it nor ``listed`` where
    they have runs, marked as not in the paper's table; uniform random actions' row at each preset
    where it has runs (the floor)."""
    labels = {label for maze, label in cells if maze in mazes}
    beyond = [] if beyond_all_but is None else _beyond(cells, (*listed, *beyond_all_but), mazes, ("", *CPU_VARIANTS))
    rows = {}
    for m in (*listed, *beyond):
        name, mark = (names[m], "") if m in listed else (_title(m), BEYOND)
        if m in listed or Label(m) in labels:
            rows[Label(m)] = name + mark
        for variant, what in CPU_VARIANTS.items():
            if Label(m, variant) in labels:
                rows[Label(m, variant)] = f"{name} ({what}){mark}"
    for variant, what in {"": "", **CPU_VARIANTS}.items():
        if Label("random", variant) in labels:
            rows[Label("random", variant)] = "uniform random actions" + (f" ({what})" if what else "")
    return rows


def _table1b_spec(cells, mean_cells):
    if not any(maze in paper.ANT_MAZES for maze, _ in cells):
        return None
    # (Table 3's methods, LSD and LSD + guide, are that table's rows, not rows beyond this one's)
    rows = _ant_rows(cells, paper.TABLE1_METHODS, paper.NAMES, paper.ANT_MAZES, beyond_all_but=paper.TABLE3_ROWS)
    cols = {m: "Ant " + m.partition("/")[2].capitalize().replace("Pi", "Π") for m in paper.ANT_MAZES}
    return rows, cols, lambda r, c: paper.TABLE1B.get(r.method, {}).get(c)


def table1b(cells, latex: bool = False, mean_cells: dict | None = None) -> str | None:
    """Table 1(b), the Ant mazes: the paper's preset's rows and the cpu preset's, each beside the
    paper's number; None without Ant runs."""
    return _rendered(_table1b_spec(cells, mean_cells), cells, latex, mean_cells)


def _table3_spec(cells, mean_cells):
    rows = _ant_rows(cells, paper.TABLE3_ROWS, paper.TABLE3_ROWS, ("ant/pi",))
    if not any(("ant/pi", row) in cells for row in rows if row.method in paper.TABLE3):
        return None
    return rows, {"ant/pi": "Ant Π"}, lambda r, c: paper.TABLE3.get(r.method)


def table3(cells, latex: bool = False, mean_cells: dict | None = None) -> str | None:
    """Table 3: DIAYN and LSD with and without the guide reward on Ant Π; None without its runs."""
    return _rendered(_table3_spec(cells, mean_cells), cells, latex, mean_cells)


def _shown_in_paper_tables(cells, mean_cells=None) -> set:
    """The (maze, label) keys of ``cells`` that a paper table shows."""
    shown = set()
    for _, make_spec in PAPER_TABLES:
        spec = make_spec(cells, mean_cells)
        if spec is not None:
            rows, columns, _ = spec
            shown |= {(col, row) for col in columns for row in rows}
    return shown & set(cells)


def others(cells, latex: bool = False, mean_cells: dict | None = None) -> str | None:
    """Every cell neither paper table shows (other variants, changed settings, user mazes),
    ours only; None when there is none."""
    shown = _shown_in_paper_tables(cells, mean_cells)
    keys = [key for key in cells if key not in shown]
    if not keys:
        return None
    rows = {label: label for label in sorted({label for _, label in keys})}
    mazes = [m for m in paper.TABLE1_MAZES if any(maze == m for maze, _ in keys)]
    mazes += sorted({maze for maze, _ in keys} - set(mazes))
    mean = None if mean_cells is None else {key: cell for key, cell in mean_cells.items() if key in keys}
    return render({key: cells[key] for key in keys}, rows, {m: _maze_name(m) for m in mazes}, None, latex, mean)


# ---- cells off the paper's ----------------------------------------------------------------
PAPER_TABLES = (("Table 1(a)", _table1_spec), ("Table 2", _table2_spec), ("Table 1(b)", _table1b_spec),
                ("Table 3", _table3_spec))


class Gap(NamedTuple):
    table: str
    row: str
    column: str
    actions: str                 # "sampled" or "policy-mean"
    cell: Cell
    reported: tuple[float, float]  # the paper's mean and std (over paper.SEEDS)

    @property
    def in_paper_stds(self) -> float:
        """Our mean's distance from the paper's in its standard deviations (inf where it has none)."""
        difference = self.cell.stats[0] - self.reported[0]
        return difference / self.reported[1] if self.reported[1] > 0 else math.copysign(math.inf, difference)

    @property
    def test(self) -> stats.Welch | None:
        """Welch's test against the paper's cell; None for a single seed."""
        n = len(self.cell.coverage)
        return stats.welch(*self.cell.stats, n, *self.reported, paper.SEEDS) if n > 1 else None


def paper_gaps(cells, mean_cells: dict | None = None) -> list[Gap]:
    """Every cell of the paper's tables whose mean differs from the paper's by more than one of
    the paper's standard deviations, under each protocol: the criterion a reproduction is read
    by. A paper cell without spread (100.0 +- 0.0) counts any difference."""
    gaps = []
    protocols = [("sampled", cells)] + ([("policy-mean", mean_cells)] if mean_cells is not None else [])
    for table, make_spec in PAPER_TABLES:
        spec = make_spec(cells, mean_cells)
        if spec is None:
            continue
        rows, columns, paper_numbers = spec
        for actions, source in protocols:
            for col, col_name in columns.items():
                for row, row_name in rows.items():
                    reported = paper_numbers(row, col)
                    if reported is not None and (col, row) in source and \
                            abs(source[(col, row)].stats[0] - reported[0]) > reported[1] + 1e-9:
                        gaps.append(Gap(table, row_name, col_name, actions, source[(col, row)], reported))
    return gaps


GAPS_NOTE = ("Every cell of the paper's tables whose mean is more than one of the paper's standard deviations "
             "from the paper's mean (any difference where the paper's has no spread), under each protocol, "
             "marked as in the tables; Welch's two-sided t-test from both cells' summary statistics, the "
             "paper's over its 10 seeds. With 3 seeds a non-significant test is no evidence of agreement "
             "(docs/reproduction.md, \"What 3 seeds can show\").")


def gaps_table(gaps: list[Gap]) -> str | None:
    """The gaps as a Markdown table; None without any."""
    if not gaps:
        return None
    lines = ["| table | cell | actions | ours | paper | off by (paper stds) | Welch's test |",
             "|---|---|---|---|---|---|---|"]
    for g in gaps:
        off = g.in_paper_stds
        off_text = f"{off:+.1f}" if math.isfinite(off) else ("+∞" if off > 0 else "-∞")
        test = "one seed: no test" if g.test is None else stats.statistic(g.test)
        lines.append(f"| {g.table} | {g.column}, {g.row} | {g.actions} | {_one_cell_text(g.cell, False, False)} | "
                     f"{_fmt(*g.reported)} | {off_text} | {test} |")
    return "\n".join(lines)
