"""Maze wall data and the ASCII map parser."""

from pathlib import Path

import numpy as np
import pytest

import discodance
from discodance.envs.layouts import load_maze_file, paper_layout, wall_runs
from discodance.core.errors import ConfigError, MazeFileError

DATA = Path(__file__).parent / "data"


def segment_set(walls, dx=0.0, dy=0.0):
    out = set()
    for (ax, ay), (bx, by) in np.asarray(walls, float):
        a, b = (ax + dx, ay + dy), (bx + dx, by + dy)
        out.add(tuple(sorted([a, b])))
    return out


@pytest.mark.parametrize("name,walls,cells", [
    ("empty", 20, 25), ("y", 36, 17), ("w", 36, 17), ("s", 36, 17), ("bottleneck", 61, 100)])
def test_paper_maze_counts(name, walls, cells):
    layout = paper_layout(name)
    assert len(layout.walls) == walls
    assert layout.reachable_cells().sum() == cells
    assert layout.open_to_outside() is None


@pytest.mark.parametrize("name", ["empty", "y", "w", "s", "bottleneck"])
def test_wall_data_matches_the_reference_ascii_map(name):
    """The wall runs in code and the maps in the reference describe the same walls."""
    builtin = paper_layout(name)
    drawn = load_maze_file(DATA / f"{name}.txt")
    # drawn maps number rows from y = 0 at the bottom; the 5x5 mazes grow down from y = 0
    shift = builtin.y_cells[0] - drawn.y_cells[0]
    assert segment_set(drawn.walls, dy=shift) == segment_set(builtin.walls)
    assert drawn.reachable_cells().sum() == builtin.reachable_cells().sum()
    assert (drawn.start_cell[0], drawn.start_cell[1] + shift) == builtin.start_cell or name == "empty"


def test_reachable_cells_of_y_maze():
    reach = paper_layout("y").reachable_cells()  # indexed [x, y + 4]
    cells = {(i, j - 4) for i, j in zip(*np.nonzero(reach))}
    expected = {(0, y) for y in range(-4, 1)} | {(x, -4) for x in range(5)} | {(4, y) for y in range(-4, 1)}
    expected |= {(1, -2), (2, -2), (2, -1), (2, 0)}
    assert cells == expected


def test_bottleneck_door_and_rooms():
    sides = paper_layout("bottleneck").wall_sides()
    assert not sides["right"][4, 1]          # the door from the start room, (4,1) -> (5,1)
    assert sides["right"][4, 0] and sides["right"][4, 2]
    assert all(sides["up"][x, 4] for x in range(5))  # the start room's ceiling y = 4.5
    assert not sides["up"][7, 1]             # the only way up from the bottom corridor


def test_wall_runs_roundtrip():
    h, v = wall_runs(paper_layout("bottleneck"))
    assert "y=4.5:[-0.5,4.5]" in h and "x=6.5:[3.5,9.5]" in v


def test_block_map(tmp_path):
    path = tmp_path / "rooms.txt"
    path.write_text("; comment\n#####\n#S..#\n##.##\n#...#\n#####\n")
    layout = load_maze_file(path)
    assert layout.shape == (5, 5)
    assert layout.start_cell == (1, 3)
    assert layout.reachable_cells().sum() == 7
    env = discodance.envs.make(f"maze/{path}")
    assert env.episode_length == 50 and env.action_range == 1.0
    assert env.extent == ((-0.5, 4.5), (-0.5, 4.5))


def test_example_maps_load():
    root = Path(__file__).parent.parent / "examples" / "mazes"
    for path in root.glob("*.txt"):
        assert load_maze_file(path).reachable_cells().sum() > 1


BLOCK_MAP_ERRORS = [
    ("####\n#S.#\n#..\n####\n", "line 3 column 4", "ragged row"),
    ("####\n#..#\n####\n", "no start", "'S'"),
    ("#####\n#S#.#\n#####\n", "line 2 column 2", "walled in"),
    ("####\n#Sx#\n####\n", "line 2 column 3", "unknown character 'x'"),
    ("####\n#SS#\n####\n", "line 2 column 2", "more than one start"),
]
WALL_MAP_ERRORS = [
    ("+---+---+\n| S   . |\n+---+---+-\n", "line 3 column 10", "ragged row"),
    ("+---+---+\n| S | . |\n+---+---+\n| .   . |\n", "line 4", "ends with a '+---+' border"),
    ("+---+---+\n| S x . |\n+---+---+\n", "line 2 column 5", "unknown character 'x'"),
    ("+---+---+\n| S | . |\n+---+---+\n", "line 2 column 3", "walled in"),
    ("+---+---+\n| S   . \n+---+---+\n", "open to the outside", "close the outer border"),
    ("+---+---+\n| S   # |\n+---+---+\n", "line 2 column 7", "can be reached"),
    ("+---+-*-+\n| S   . |\n+---+---+\n", "line 1 column 7", "wall segment"),
]


@pytest.mark.parametrize("text,where,what", BLOCK_MAP_ERRORS + WALL_MAP_ERRORS)
def test_malformed_maps_are_refused_with_line_and_column(tmp_path, text, where, what):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(MazeFileError) as err:
        load_maze_file(path)
    assert where in str(err.value) and what in str(err.value)


def test_unknown_env_names():
    with pytest.raises(ConfigError, match="maze/bottleneck"):
        discodance.envs.make("maze/botleneck")
    with pytest.raises(ConfigError, match="unknown environment"):
        discodance.envs.make("cartpole")
    with pytest.raises(ConfigError, match="does not exist"):
        discodance.envs.make("maze/no/such/map.txt")
