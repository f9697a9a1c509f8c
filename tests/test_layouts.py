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


def test_every_name_belongs_to_one_family_and_its_group_is_the_papers():
    """Appendix D.3's rows, read off the family records: budget and the baselines' skill count."""
    from discodance import envs
    expected = {"maze/y": ("easy", 2_000_000, 50), "numpy-maze/s": ("easy", 2_000_000, 50),
                "maze/bottleneck": ("hard", 5_000_000, 70), "ant/pi": ("ant", 5_000_000, 100),
                "dmc/quadruped_walk": ("dmc", 2_000_000, 100), "gym/Pendulum-v1": ("gym", 1_000_000, 50)}
    for name, (level, budget, skills) in expected.items():
        group = envs.group_of(name)
        assert (envs.maze_level(name), group.budget, group.fixed_skills) == (level, budget, skills), name
    assert envs.group_of("ant/u").agent["hidden_dim"] == 1024 and envs.group_of("maze/w").agent["hidden_dim"] == 128
    prefixes = [name.partition("/")[0] for name in envs.known_envs()]
    assert set(prefixes) == set(envs.FAMILIES) - {"gym"}  # (Gymnasium's ids are open-ended)
    assert envs.tasks_of("dmc/cheetah_run") == ("cheetah_run", "cheetah_run_backward", "cheetah_flip",
                                                "cheetah_flip_backward")
    assert envs.tasks_of("ant/u") == ("goal",) and envs.tasks_of("maze/y") == ()
    assert envs.task_env("dmc/cheetah_run", "cheetah_flip") == "dmc/cheetah_flip"
    assert envs.task_env("ant/pi", "goal") == "ant/pi"
    assert envs.family_of("dmc/cheetah_run")[0].finetune_steps == 100_000
    assert envs.family_of("ant/u")[0].finetune_steps == 1_000_000


def test_a_name_no_family_claims_is_refused_not_given_another_familys_presets():
    from discodance.presets import resolve
    with pytest.raises(ConfigError, match="unknown environment 'mze/y'. Did you mean maze/y"):
        resolve("mze/y", "diayn", {})
    with pytest.raises(ConfigError, match="unknown environment 'ant/uu'. Did you mean ant/u"):
        discodance.envs.check_name("ant/uu")
    with pytest.raises(ConfigError, match="ant_gear is a setting of ant/<id> environments; maze/y has its own"):
        discodance.envs.make("maze/y", ant_gear=30.0)


def test_optional_capabilities_are_declared_with_their_defaults():
    """A capability an environment does not have reads as the declared default, not a missing attribute."""
    maze = discodance.envs.make("maze/y")
    assert (maze.can_terminate, maze.rewarded, maze.sim) == (False, False, None) and len(maze.walls) > 0
    host = discodance.envs.make("numpy-maze/y")
    assert (host.can_terminate, host.rewarded, host.sim.model, host.sim.goal_distance) == (False, False, None, None)
    assert host.walls is host.sim.walls and np.array_equal(np.asarray(host.walls), np.asarray(maze.walls))
