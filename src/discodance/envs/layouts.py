"""Maze layouts as data: unit walls, cells, start, and the ASCII map parser.

Geometry (see docs/environments.md): cells are unit squares centred on integer
points (x, y) with y pointing up; walls are zero-thickness unit segments on
half-integer lines and block in both directions.

The five paper mazes are the EDL / DISCO-DANCE layouts, written here as runs of
unit walls: ``"y=-4.5:[-0.5,4.5]"`` is a horizontal wall along y = -4.5 from
x = -0.5 to x = 4.5, i.e. five unit walls.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from pathlib import Path

import numpy as np

from discodance.core.errors import ConfigError, MazeFileError

# ---------------------------------------------------------------------------
# The paper's five mazes: the wall data of the EDL / sibling-rivalry mazes the paper uses.
# ---------------------------------------------------------------------------

_PAPER_MAZES = {
    # name: (horizontal runs, vertical runs, cells x range, cells y range,
    #        action range, episode length, fixed start or None)
    "empty": (
        ["y=-4.5:[-0.5,4.5]", "y=0.5:[-0.5,4.5]"],
        ["x=-0.5:[-4.5,0.5]", "x=4.5:[-4.5,0.5]"],
        (0, 4), (-4, 0), 0.95, 30, (0.0, -1.0),
    ),
    "y": (
        ["y=-4.5:[-0.5,4.5]", "y=-3.5:[0.5,3.5]", "y=-2.5:[0.5,2.5]", "y=-1.5:[0.5,1.5]",
         "y=0.5:[-0.5,0.5]", "y=0.5:[1.5,2.5]", "y=0.5:[3.5,4.5]"],
        ["x=-0.5:[-4.5,0.5]", "x=0.5:[-3.5,-2.5]", "x=0.5:[-1.5,0.5]", "x=1.5:[-1.5,0.5]",
         "x=2.5:[-2.5,0.5]", "x=3.5:[-3.5,0.5]", "x=4.5:[-4.5,0.5]"],
        (0, 4), (-4, 0), 0.95, 30, None,
    ),
    "w": (
        ["y=-4.5:[-0.5,4.5]", "y=-3.5:[0.5,1.5]", "y=-3.5:[2.5,3.5]",
         "y=0.5:[-0.5,0.5]", "y=0.5:[1.5,2.5]", "y=0.5:[3.5,4.5]"],
        ["x=-0.5:[-4.5,0.5]", "x=0.5:[-3.5,0.5]", "x=1.5:[-3.5,0.5]", "x=2.5:[-3.5,0.5]",
         "x=3.5:[-3.5,0.5]", "x=4.5:[-4.5,0.5]"],
        (0, 4), (-4, 0), 0.95, 30, None,
    ),
    "s": (
        ["y=-4.5:[-0.5,2.5]", "y=-4.5:[3.5,4.5]", "y=-3.5:[0.5,1.5]", "y=-0.5:[2.5,3.5]",
         "y=0.5:[-0.5,0.5]", "y=0.5:[1.5,4.5]"],
        ["x=-0.5:[-4.5,0.5]", "x=0.5:[-3.5,0.5]", "x=1.5:[-3.5,0.5]", "x=2.5:[-4.5,-0.5]",
         "x=3.5:[-4.5,-0.5]", "x=4.5:[-4.5,0.5]"],
        (0, 4), (-4, 0), 0.95, 30, None,
    ),
    "bottleneck": (
        ["y=-0.5:[-0.5,9.5]", "y=0.5:[6.5,7.5]", "y=1.5:[4.5,6.5]", "y=1.5:[7.5,9.5]",
         "y=4.5:[-0.5,4.5]", "y=9.5:[-0.5,9.5]"],
        ["x=-0.5:[-0.5,9.5]", "x=4.5:[-0.5,0.5]", "x=4.5:[1.5,4.5]", "x=6.5:[3.5,9.5]",
         "x=7.5:[0.5,1.5]", "x=9.5:[-0.5,9.5]"],
        (0, 9), (0, 9), 1.0, 50, None,
    ),
}

PAPER_MAZES = tuple(_PAPER_MAZES)
"""Names of the built-in mazes: ``maze/<name>``."""


@dataclasses.dataclass(frozen=True)
class MazeLayout:
    """A 2D maze: its walls, its cells and how an episode starts.

    ``walls`` holds unit wall segments, shape (n, 2, 2): ``walls[i] = [[x0, y0], [x1, y1]]``.
    Cells have integer centres ``x in [x_cells[0], x_cells[1]]`` and likewise for y.
    The start is uniform in ``start_cell`` (away from its walls), unless
    ``fixed_start`` is given.
    """

    name: str
    walls: np.ndarray
    x_cells: tuple[int, int]
    y_cells: tuple[int, int]
    start_cell: tuple[int, int]
    action_range: float
    episode_length: int
    fixed_start: tuple[float, float] | None = None

    @property
    def extent(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((xmin, xmax), (ymin, ymax)) of the cell grid."""
        return ((self.x_cells[0] - 0.5, self.x_cells[1] + 0.5),
                (self.y_cells[0] - 0.5, self.y_cells[1] + 0.5))

    @property
    def shape(self) -> tuple[int, int]:
        """(number of cell columns, number of cell rows)."""
        return (self.x_cells[1] - self.x_cells[0] + 1, self.y_cells[1] - self.y_cells[0] + 1)

    def wall_sides(self) -> dict[str, np.ndarray]:
        """Boolean arrays over cells (ix, iy), indexed from the grid's lower-left cell:
        whether each cell has a wall on its right / left / up / down side."""
        nx, ny = self.shape
        right = np.zeros((nx, ny), bool)
        up = np.zeros((nx, ny), bool)
        left = np.zeros((nx, ny), bool)
        down = np.zeros((nx, ny), bool)
        x0, y0 = self.x_cells[0], self.y_cells[0]
        for (ax, ay), (bx, by) in self.walls:
            if ax == bx:  # vertical wall at x = ax, spanning the cell row centred at (ay+by)/2
                i_left, j = int(round(ax - 0.5)) - x0, int(round((ay + by) / 2)) - y0
                if 0 <= j < ny:
                    if 0 <= i_left < nx:
                        right[i_left, j] = True
                    if 0 <= i_left + 1 < nx:
                        left[i_left + 1, j] = True
            else:  # horizontal wall at y = ay
                i, j_below = int(round((ax + bx) / 2)) - x0, int(round(ay - 0.5)) - y0
                if 0 <= i < nx:
                    if 0 <= j_below < ny:
                        up[i, j_below] = True
                    if 0 <= j_below + 1 < ny:
                        down[i, j_below + 1] = True
        return {"right": right, "left": left, "up": up, "down": down}

    def reachable_buckets(self, bins: int) -> np.ndarray:
        """Boolean (bins, bins) indexed [ix, iy]: coverage buckets (``bins`` x ``bins`` over the
        extent) overlapping a reachable cell, the ones coverage counts (docs/coverage.md)."""
        (xmin, xmax), (ymin, ymax) = self.extent
        xs, ys = np.linspace(xmin, xmax, bins + 1), np.linspace(ymin, ymax, bins + 1)
        out = np.zeros((bins, bins), bool)
        for i, j in zip(*np.nonzero(self.reachable_cells())):
            cx, cy = i + self.x_cells[0], j + self.y_cells[0]
            # buckets whose open interior overlaps the cell [cx-0.5, cx+0.5] x [cy-0.5, cy+0.5]
            bx = (xs[1:] > cx - 0.5 + 1e-9) & (xs[:-1] < cx + 0.5 - 1e-9)
            by = (ys[1:] > cy - 0.5 + 1e-9) & (ys[:-1] < cy + 0.5 - 1e-9)
            out |= bx[:, None] & by[None, :]
        return out

    def reachable_cells(self) -> np.ndarray:
        """Boolean (nx, ny): cells reachable from the start cell (flood fill through open sides)."""
        sides = self.wall_sides()
        nx, ny = self.shape
        seen = np.zeros((nx, ny), bool)
        start = (self.start_cell[0] - self.x_cells[0], self.start_cell[1] - self.y_cells[0])
        seen[start] = True
        queue = deque([start])
        steps = {"right": (1, 0), "left": (-1, 0), "up": (0, 1), "down": (0, -1)}
        while queue:
            i, j = queue.popleft()
            for side, (di, dj) in steps.items():
                ni, nj = i + di, j + dj
                if sides[side][i, j] or not (0 <= ni < nx and 0 <= nj < ny) or seen[ni, nj]:
                    continue
                seen[ni, nj] = True
                queue.append((ni, nj))
        return seen

    def open_to_outside(self) -> tuple[int, int] | None:
        """A reachable cell (x, y) with an open side on the grid's border, or None."""
        sides = self.wall_sides()
        nx, ny = self.shape
        reach = self.reachable_cells()
        for i in range(nx):
            for j in range(ny):
                if not reach[i, j]:
                    continue
                if ((i == nx - 1 and not sides["right"][i, j]) or (i == 0 and not sides["left"][i, j])
                        or (j == ny - 1 and not sides["up"][i, j]) or (j == 0 and not sides["down"][i, j])):
                    return (i + self.x_cells[0], j + self.y_cells[0])
        return None


# ---------------------------------------------------------------------------
# Wall runs -> unit segments
# ---------------------------------------------------------------------------

def _unit_walls_from_runs(h_runs: list[str], v_runs: list[str]) -> np.ndarray:
    segments = []
    for run, horizontal in [(r, True) for r in h_runs] + [(r, False) for r in v_runs]:
        line, span = run.split(":")
        c = float(line.split("=")[1])
        lo, hi = (float(v) for v in span.strip("[]").split(","))
        for k in range(int(round(hi - lo))):
            a, b = lo + k, lo + k + 1
            segments.append([[a, c], [b, c]] if horizontal else [[c, a], [c, b]])
    return np.unique(np.asarray(segments, np.float32).reshape(-1, 4), axis=0).reshape(-1, 2, 2)


def paper_layout(name: str) -> MazeLayout:
    """One of the five mazes of the paper: empty, y, w, s, bottleneck."""
    h, v, xc, yc, r, length, fixed = _PAPER_MAZES[name]
    return MazeLayout(name=name, walls=_unit_walls_from_runs(h, v), x_cells=xc, y_cells=yc,
                      start_cell=(0, 0), action_range=r, episode_length=length, fixed_start=fixed)


# ---------------------------------------------------------------------------
# ASCII maps drawn by users
# ---------------------------------------------------------------------------

_BLOCK_CHARS = {"#": "wall", ".": "open", "S": "start", "G": "open"}
_WALL_CELL_CHARS = {" ": "open", ".": "open", "S": "start", "G": "open", "#": "outside"}
DEFAULT_USER_ACTION_RANGE = 1.0
DEFAULT_USER_EPISODE_LENGTH = 50


# The largest drawn maze: every step checks the agent against every wall, and coverage's buckets
# and the figures grow with it (the paper's largest maze, Bottleneck, is 10 x 10 cells).
MAX_MAZE_SIDE = 64
MAX_MAZE_BYTES = 1 << 20


def load_maze_file(path: str | Path, name: str | None = None) -> MazeLayout:
    """Read a maze drawn as text.

    Two formats, told apart by the first map line:

    * **block map**: one character per cell, ``#`` wall, ``.`` open, ``S`` start
      (exactly one), ``G`` open (a goal marker). Walls are placed between open and
      ``#`` cells and around the map.
    * **wall map** (starts with ``+``): the format the docs draw the paper mazes in:
      ``+---+`` rows for horizontal walls, ``|`` for vertical walls, one cell per
      four columns, ``S`` start, ``.`` or space open, ``#`` a cell outside the maze.

    Lines starting with ``;`` are comments. Coordinates: column c, row r (top row
    first) is the cell centred on (c, rows - 1 - r). ``name``: the layout's (default: the file's stem).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"maze file {str(path)!r} does not exist; give a path to a text map "
                          f"or one of maze/{', maze/'.join(PAPER_MAZES)}")
    if path.stat().st_size > MAX_MAZE_BYTES:
        raise MazeFileError(f"{path}: {path.stat().st_size:,} bytes is no maze map (at most {MAX_MAZE_BYTES:,}: "
                            f"{MAX_MAZE_SIDE} x {MAX_MAZE_SIDE} cells)")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as err:
        raise MazeFileError(f"{path}: byte {err.start + 1} is not UTF-8 text ({err.reason}); a map is plain text "
                            f"of '#', '.', 'S' (docs/environments.md)") from None
    lines = [(i + 1, line.rstrip("\n\r")) for i, line in enumerate(text.splitlines())]
    lines = [(n, line) for n, line in lines if not line.lstrip().startswith(";")]
    while lines and not lines[-1][1].strip():
        lines.pop()
    while lines and not lines[0][1].strip():
        lines.pop(0)
    if not lines:
        raise MazeFileError(f"{path}: the file holds no map")
    name = name or path.stem
    walled = lines[0][1].lstrip().startswith("+")
    # a wall map draws a cell in 4 columns and 2 lines, a block map in one character
    rows = (len(lines) - 1) // 2 if walled else len(lines)
    width = max((len(line.rstrip()) - 1) // 4 if walled else len(line) for _, line in lines)
    if max(rows, width) > MAX_MAZE_SIDE:
        raise MazeFileError(f"{path}: the map is {width} x {rows} cells, more than {MAX_MAZE_SIDE} a side: every "
                            f"step checks the agent against every wall; draw it coarser")
    layout = (_parse_wall_map if walled else _parse_block_map)(path, name, lines)
    _check_enclosed(path, layout)
    return layout


def _find_single_start(path, starts):
    if not starts:
        raise MazeFileError(f"{path}: no start cell; mark exactly one cell with 'S'")
    if len(starts) > 1:
        (l1, c1), (l2, c2) = starts[0][:2], starts[1][:2]
        raise MazeFileError(f"{path}: more than one start cell (line {l1} column {c1} and "
                            f"line {l2} column {c2}); keep exactly one 'S'")
    return starts[0]


def _parse_block_map(path, name, lines) -> MazeLayout:
    width = len(lines[0][1])
    for n, line in lines:
        if len(line) != width:
            col = min(len(line), width) + 1
            raise MazeFileError(f"{path}: line {n} column {col}: ragged row, {len(line)} cells where "
                                f"line {lines[0][0]} has {width}; every row needs the same length")
        for c, ch in enumerate(line):
            if ch not in _BLOCK_CHARS:
                raise MazeFileError(f"{path}: line {n} column {c + 1}: unknown character {ch!r}; "
                                    f"use '#' wall, '.' open, 'S' start, 'G' goal")
    rows = len(lines)
    open_cell = np.zeros((width, rows), bool)  # indexed (x, y) with y up
    starts = []
    for r, (n, line) in enumerate(lines):
        for c, ch in enumerate(line):
            y = rows - 1 - r
            open_cell[c, y] = ch != "#"
            if ch == "S":
                starts.append((n, c + 1, (c, y)))
    line_no, col, start = _find_single_start(path, starts)
    segments = []
    for x in range(width):
        for y in range(rows):
            if not open_cell[x, y]:
                continue
            if x == width - 1 or not open_cell[x + 1, y]:
                segments.append([[x + 0.5, y - 0.5], [x + 0.5, y + 0.5]])
            if x == 0 or not open_cell[x - 1, y]:
                segments.append([[x - 0.5, y - 0.5], [x - 0.5, y + 0.5]])
            if y == rows - 1 or not open_cell[x, y + 1]:
                segments.append([[x - 0.5, y + 0.5], [x + 0.5, y + 0.5]])
            if y == 0 or not open_cell[x, y - 1]:
                segments.append([[x - 0.5, y - 0.5], [x + 0.5, y - 0.5]])
    walls = np.unique(np.asarray(segments, np.float32).reshape(-1, 4), axis=0).reshape(-1, 2, 2)
    layout = MazeLayout(name=name, walls=walls, x_cells=(0, width - 1), y_cells=(0, rows - 1),
                        start_cell=start, action_range=DEFAULT_USER_ACTION_RANGE,
                        episode_length=DEFAULT_USER_EPISODE_LENGTH)
    _check_start_not_walled_in(path, layout, line_no, col)
    return layout


def _parse_wall_map(path, name, lines) -> MazeLayout:
    top_n, top = lines[0]
    top = top.rstrip()
    if (len(top) - 1) % 4 or len(top) < 5:
        raise MazeFileError(f"{path}: line {top_n}: the top border must be '+---+---+...' with one "
                            f"'+' every four columns (its length is {len(top)})")
    width = (len(top) - 1) // 4
    if len(lines) % 2 == 0:
        raise MazeFileError(f"{path}: line {lines[-1][0]}: a wall map ends with a '+---+' border line; "
                            f"rows of cells and rows of walls must alternate")
    rows = len(lines) // 2
    segments, starts, outside = [], [], []
    for k, (n, raw) in enumerate(lines):
        line = raw.rstrip()
        if len(line) > len(top):
            raise MazeFileError(f"{path}: line {n} column {len(top) + 1}: ragged row, longer than the "
                                f"top border ({len(top)} columns)")
        line = line.ljust(len(top))
        if k % 2 == 0:  # a border line: y = rows - k/2 - 0.5
            y = rows - k // 2 - 0.5
            for i in range(width + 1):
                if line[4 * i] != "+":
                    raise MazeFileError(f"{path}: line {n} column {4 * i + 1}: expected '+', found "
                                        f"{line[4 * i]!r}")
                if i < width:
                    piece = line[4 * i + 1:4 * i + 4]
                    if piece == "---":
                        segments.append([[i - 0.5, y], [i + 0.5, y]])
                    elif piece != "   ":
                        bad = next((j for j, ch in enumerate(piece) if ch not in "- "), 0)
                        raise MazeFileError(f"{path}: line {n} column {4 * i + 2 + bad}: a wall segment "
                                            f"is '---' or three spaces, found {piece!r}")
        else:  # a cell line: cells centred on y = rows - 1 - (k-1)/2
            y = rows - 1 - (k - 1) // 2
            for i in range(width + 1):
                ch = line[4 * i]
                if ch == "|":
                    segments.append([[i - 0.5, y - 0.5], [i - 0.5, y + 0.5]])
                elif ch != " ":
                    raise MazeFileError(f"{path}: line {n} column {4 * i + 1}: unknown character {ch!r}; "
                                        f"a vertical wall is '|' or a space")
                if i == width:
                    break
                for off in (1, 3):
                    if line[4 * i + off] != " ":
                        raise MazeFileError(f"{path}: line {n} column {4 * i + off + 1}: unexpected "
                                            f"{line[4 * i + off]!r}; cells are ' X ' between walls")
                cell = line[4 * i + 2]
                if cell not in _WALL_CELL_CHARS:
                    raise MazeFileError(f"{path}: line {n} column {4 * i + 3}: unknown character {cell!r}; "
                                        f"use ' ' or '.' open, 'S' start, 'G' goal, '#' outside the maze")
                if cell == "S":
                    starts.append((n, 4 * i + 3, (i, y)))
                elif cell == "#":
                    outside.append((n, 4 * i + 3, (i, y)))
    line_no, col, start = _find_single_start(path, starts)
    walls = np.unique(np.asarray(segments, np.float32).reshape(-1, 4), axis=0).reshape(-1, 2, 2)
    layout = MazeLayout(name=name, walls=walls, x_cells=(0, width - 1), y_cells=(0, rows - 1),
                        start_cell=start, action_range=DEFAULT_USER_ACTION_RANGE,
                        episode_length=DEFAULT_USER_EPISODE_LENGTH)
    _check_start_not_walled_in(path, layout, line_no, col)
    reach = layout.reachable_cells()
    for n, c, (x, y) in outside:
        if reach[x, y]:
            raise MazeFileError(f"{path}: line {n} column {c}: the cell marked '#' (outside the maze) "
                                f"can be reached from the start; close it with walls or mark it '.'")
    return layout


def _check_start_not_walled_in(path, layout: MazeLayout, line_no: int, col: int) -> None:
    sides = layout.wall_sides()
    i, j = layout.start_cell[0] - layout.x_cells[0], layout.start_cell[1] - layout.y_cells[0]
    if all(sides[s][i, j] for s in ("right", "left", "up", "down")):
        raise MazeFileError(f"{path}: line {line_no} column {col}: the start cell is walled in on all "
                            f"four sides; open at least one side")


def _check_enclosed(path, layout: MazeLayout) -> None:
    leak = layout.open_to_outside()
    if leak is not None:
        raise MazeFileError(f"{path}: the maze is open to the outside at cell {leak} (x, y); close "
                            f"the outer border with walls")


def wall_runs(layout: MazeLayout) -> tuple[list[str], list[str]]:
    """The layout's walls merged into maximal runs, in the notation of this module."""
    h, v = {}, {}
    for (ax, ay), (bx, by) in layout.walls:
        if ay == by:
            h.setdefault(float(ay), []).append(min(ax, bx))
        else:
            v.setdefault(float(ax), []).append(min(ay, by))

    def merge(starts):
        starts = sorted(starts)
        runs, lo, hi = [], starts[0], starts[0] + 1
        for s in starts[1:]:
            if s == hi:
                hi += 1
            else:
                runs.append((lo, hi))
                lo, hi = s, s + 1
        runs.append((lo, hi))
        return runs

    fmt = lambda v: f"{v:g}"
    hs = [f"y={fmt(c)}:[{fmt(a)},{fmt(b)}]" for c in sorted(h) for a, b in merge(h[c])]
    vs = [f"x={fmt(c)}:[{fmt(a)},{fmt(b)}]" for c in sorted(v) for a, b in merge(v[c])]
    return hs, vs
