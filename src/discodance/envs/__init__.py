"""Environments: ``discodance.envs.make(name)``.

Names: ``maze/empty``, ``maze/y``, ``maze/w``, ``maze/s``, ``maze/bottleneck`` (the paper's
2D mazes) or ``maze/<path to a map file>`` (a maze you drew; see docs/environments.md), in pure
JAX; ``numpy-maze/<the same>``: the same mazes stepped on the host in NumPy (``envs/host.py``);
``ant/empty``, ``ant/u``, ``ant/pi``: the paper's Ant mazes in MuJoCo, on the host (``envs/ant.py``);
``dmc/<task>``: DeepMind Control's cheetah and quadruped for URLB's eight tasks (``envs/dmc.py``);
``gym/<id>``: any Gymnasium environment with a Box action space (``envs/gym.py``; from Python,
``from_gymnasium``).
"""

from __future__ import annotations

import difflib
from pathlib import Path

from discodance.core.types import Env, EnvState
from discodance.envs.dmc import TASKS as DMC_TASKS  # (dm_control itself is imported when one is made)
from discodance.envs.gym import from_gymnasium  # (and Gymnasium)
from discodance.envs.layouts import PAPER_MAZES, MazeLayout, load_maze_file, paper_layout
from discodance.envs.maze2d import Maze2D
from discodance.core.errors import ConfigError

__all__ = ["Env", "EnvState", "Maze2D", "MazeLayout", "make", "known_envs", "maze_level", "from_gymnasium", "check_name"]


FAMILIES = ("maze", "numpy-maze")
ANT_MAZES = ("empty", "u", "pi")


def known_envs() -> list[str]:
    return ([f"{family}/{m}" for family in FAMILIES for m in PAPER_MAZES] + [f"ant/{m}" for m in ANT_MAZES]
            + [f"dmc/{t}" for t in DMC_TASKS])


# The downstream tasks (docs/finetuning.md): a DMC environment's own task, the Ant mazes' goal.
ANT_TASKS = ("goal",)


def tasks_of(name: str) -> tuple[str, ...]:
    """The downstream tasks that ``name``'s pretraining serves: a DMC domain's four tasks, the
    Ant mazes' goal reaching; none for the 2D mazes and Gymnasium environments."""
    family, _, rest = name.partition("/")
    if family == "dmc" and rest in DMC_TASKS:
        return tuple(t for t in DMC_TASKS if t.partition("_")[0] == rest.partition("_")[0])
    return ANT_TASKS if family == "ant" else ()


def make(name: str, episode_length: int | None = None, action_range: float | None = None,
         ant_gear: float | None = None, env_kwargs: str = "", position: str = "", coverage_range: str = "",
         task: str = "", trusted: bool = True, maze_file: str | Path | None = None) -> Env:
    """Build an environment by name; ``episode_length`` and ``action_range`` override its
    defaults (the Ant mazes' actions are in [-1, 1], scaled by ``ant_gear``). A ``gym/<id>``
    takes ``env_kwargs`` (JSON), ``position`` (observation indices, "0,1") and
    ``coverage_range`` ("xmin,xmax,ymin,ymax") as their command-line texts. ``task``: the
    downstream task whose reward each step carries (``dmc/<task>``: its own task; ``ant/*``:
    ``goal``); empty for pretraining, which ignores rewards. ``trusted=False``: the name was read
    from a run directory, which may name no module to import (``gym.maker``). ``maze_file``: the
    map a drawn maze (``maze/<path>``) is read from, instead of the name's path (a run's copy)."""
    family, _, rest = name.partition("/")
    if task and not (task == "goal" and family == "ant" or family == "dmc" and task == rest):
        own = {"dmc": f"its own task, {rest}", "ant": "goal"}.get(family)
        raise ConfigError(f"task {task!r} is not a task of {name}" + (f": it has {own}" if own else
                                                                      ": only the Ant mazes and DMC have tasks"))
    if episode_length is not None and episode_length < 1:
        raise ConfigError(f"episode_length must be a positive number of steps, got {episode_length}")
    if action_range is not None and not action_range > 0:
        raise ConfigError(f"action_range must be positive, got {action_range}")
    if family == "gym" and rest:
        if action_range not in (None, 1.0):
            raise ConfigError(f"{name}'s actions are rescaled from [-1, 1] to its action space's bounds: "
                              f"leave action_range at 0")
        from discodance.envs import gym
        return gym.from_gymnasium(rest, position=gym.parse_position(position),
                                  coverage_range=gym.parse_range(coverage_range), episode_length=episode_length,
                                  env_kwargs=gym.parse_kwargs(env_kwargs), trusted=trusted)
    if env_kwargs or position or coverage_range:
        raise ConfigError(f"env_kwargs, position and coverage_range are settings of gym/<id> environments; "
                          f"{name} has its own: leave them empty")
    if family == "dmc" and rest in DMC_TASKS:
        from discodance.envs.dmc import DmcSim
        from discodance.envs.host import HostEnv
        return HostEnv(DmcSim(rest, name, episode_length=episode_length, rewarded=bool(task)))
    if family == "ant" and rest in ANT_MAZES:
        if action_range not in (None, 1.0):
            raise ConfigError(f"{name}'s actions are motor controls in [-1, 1]: leave action_range at 0 "
                              f"and set ant_gear to scale their torque")
        from discodance.envs.ant import AntMaze
        from discodance.envs.host import HostEnv
        return HostEnv(AntMaze(rest, name, episode_length=episode_length, gear=ant_gear, goal=task == "goal"))
    if family in FAMILIES and rest:
        if rest in PAPER_MAZES:
            layout = paper_layout(rest)
        elif maze_file is not None:
            layout = load_maze_file(maze_file, name=Path(rest).stem)
        elif Path(rest).suffix or "/" in rest or Path(rest).exists():
            layout = load_maze_file(rest)
        else:
            raise _unknown(name)
        if family == "numpy-maze":
            from discodance.envs.host import HostEnv
            from discodance.envs.numpy_maze import NumpyMaze
            return HostEnv(NumpyMaze(layout, name, episode_length=episode_length, action_range=action_range))
        return Maze2D(layout, name, episode_length=episode_length, action_range=action_range)
    raise _unknown(name)


def check_name(name: str) -> None:
    """Refuse (ConfigError, with close matches) a name no family knows, without building the
    environment: a sweep names every run's folder after its environment before any runs."""
    family, _, rest = name.partition("/")
    if family == "gym" and rest:
        return  # (whether Gymnasium registers the id is known only when it is made)
    if family in FAMILIES and rest and rest not in PAPER_MAZES:
        if not Path(rest).is_file():
            raise ConfigError(f"maze file {rest!r} does not exist; give a path to a text map or one of "
                              f"maze/{', maze/'.join(PAPER_MAZES)}")
        return
    if name not in known_envs():
        raise _unknown(name)


def drawn_maze(name: str) -> Path | None:
    """The map file a name draws its maze from (``maze/path/to/map.txt``), or None (a paper maze,
    another family)."""
    family, _, rest = name.partition("/")
    return Path(rest) if family in FAMILIES and rest and rest not in PAPER_MAZES else None


def maze_level(name: str) -> str:
    """The paper's setting group of an environment name: 'easy' (5x5 mazes), 'hard'
    (Bottleneck), 'custom' (a user map), 'ant' (the Ant mazes), 'dmc', or 'gym' (any
    Gymnasium environment: no paper setting, discodance's own)."""
    family, _, maze = name.partition("/")
    if family in ("ant", "dmc", "gym"):
        return family
    if maze == "bottleneck":
        return "hard"
    return "easy" if maze in PAPER_MAZES else "custom"


def _unknown(name: str) -> ConfigError:
    close = difflib.get_close_matches(name, known_envs(), n=3)
    hint = f" Did you mean {' or '.join(close)}?" if close else ""
    return ConfigError(f"unknown environment {name!r}.{hint} Known: {', '.join(known_envs())}, "
                       f"maze/<path to a map file>, or gym/<a Gymnasium id>.")
