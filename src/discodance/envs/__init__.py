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

from pathlib import Path

from discodance.core.errors import ConfigError
from discodance.core.types import Env, EnvState
from discodance.envs.families import FAMILIES, GROUPS, Family, Group, patterns, register, unknown
from discodance.envs.gym import from_gymnasium  # (and Gymnasium)
from discodance.envs.layouts import MazeLayout
from discodance.envs.maze2d import Maze2D

__all__ = ["Env", "EnvState", "Maze2D", "MazeLayout", "make", "known_envs", "maze_level", "from_gymnasium", "check_name",
           "family_of", "group_of", "patterns", "register", "Family", "Group", "FAMILIES"]


def known_envs() -> list[str]:
    """Every named environment of every family."""
    return [name for family in FAMILIES.values() for name in family.known()]


def family_of(name: str) -> tuple[Family, str]:
    """The family a name's prefix picks and the rest of the name; ConfigError, with close
    matches, for a prefix no family has."""
    prefix, _, rest = name.partition("/")
    if prefix not in FAMILIES or not rest:
        raise unknown(name, known_envs())
    return FAMILIES[prefix], rest


def check_name(name: str) -> None:
    """Refuse (ConfigError, with close matches) a name no family claims, without building the
    environment: a sweep names every run's folder after its environment before any runs."""
    family, rest = family_of(name)
    if not family.claims(rest):
        raise family.refusal(name, rest, known_envs())


def group_of(name: str) -> Group:
    """The preset group of an environment: its pretraining budget, SAC settings, fixed skill count."""
    return GROUPS[maze_level(name)]


def maze_level(name: str) -> str:
    """The paper's setting group of an environment name: 'easy' (5x5 mazes), 'hard'
    (Bottleneck), 'custom' (a user map), 'ant' (the Ant mazes), 'dmc', or 'gym' (any
    Gymnasium environment: no paper setting, discodance's own)."""
    family, rest = family_of(name)
    return family.group(rest)


def tasks_of(name: str) -> tuple[str, ...]:
    """The downstream tasks that ``name``'s pretraining serves: a DMC domain's four tasks, the
    Ant mazes' goal reaching; none for the 2D mazes and Gymnasium environments."""
    family, rest = family_of(name)
    return family.tasks(rest) if family.claims(rest) else ()


def task_env(name: str, task: str) -> str:
    """The environment a downstream ``task`` of a pretraining on ``name`` runs in."""
    return family_of(name)[0].task_env(name, task)


def drawn_maze(name: str) -> Path | None:
    """The map file a name draws its maze from (``maze/path/to/map.txt``), or None (a paper maze,
    another family)."""
    prefix, _, rest = name.partition("/")
    return FAMILIES[prefix].drawn(rest) if prefix in FAMILIES and rest else None


def make(name: str, episode_length: int | None = None, action_range: float | None = None, task: str = "",
         trusted: bool = True, maze_file: str | Path | None = None, **settings) -> Env:
    """Build an environment by name; ``episode_length`` and ``action_range`` override its
    defaults. ``settings``: those one family owns, as their command-line texts (the Ant mazes'
    ``ant_gear``; a ``gym/<id>``'s ``env_kwargs`` (JSON), ``position`` (observation indices,
    "0,1") and ``coverage_range`` ("xmin,xmax,ymin,ymax")); empty for any other family. ``task``:
    the downstream task whose reward each step carries (``dmc/<task>``: its own task; ``ant/*``:
    ``goal``); empty for pretraining, which ignores rewards. ``trusted=False``: the name was read
    from a run directory, which may name no module to import (``gym.maker``). ``maze_file``: the
    map a drawn maze (``maze/<path>``) is read from, instead of the name's path (a run's copy)."""
    family, rest = family_of(name)
    if unknown_settings := set(settings) - {s for f in FAMILIES.values() for s in f.owns}:
        raise TypeError(f"make() got unexpected settings {sorted(unknown_settings)}")
    own = family.own_tasks(rest)
    if task and task not in own:
        raise ConfigError(f"task {task!r} is not a task of {name}" + (f": it has its own task, {', '.join(own)}" if own else
                                                                      ": only the Ant mazes and DMC have tasks"))
    if episode_length is not None and episode_length < 1:
        raise ConfigError(f"episode_length must be a positive number of steps, got {episode_length}")
    if action_range is not None and not action_range > 0:
        raise ConfigError(f"action_range must be positive, got {action_range}")
    if given := [k for k, v in settings.items() if v and k not in family.owns]:
        owners = sorted({f"{f.prefix}/<id>" for f in FAMILIES.values() for k in given if k in f.owns})
        many = len(given) > 1
        raise ConfigError(f"{', '.join(given)} {'are settings' if many else 'is a setting'} of {' and '.join(owners)} "
                          f"environments; {name} has its own: leave {'them' if many else 'it'} empty")
    if maze_file is None and not family.claims(rest):
        raise family.refusal(name, rest, known_envs())
    context = {"maze_file": maze_file, "trusted": trusted}
    takes = {k: v for k, v in {**context, **settings}.items() if k in family.takes}
    return family.make(rest, name, episode_length=episode_length, action_range=action_range, task=task, **takes)
