"""Environment families: one record per name prefix (``maze/``, ``ant/``, ``dmc/``, ...).

A family says which names it claims, how one is made, the preset group each belongs to (the
paper's pretraining budget, SAC settings and the baselines' skill count, Appendix D.3), the
downstream tasks a pretraining on it serves, and the settings only it takes. Adding a family is
one record here (docs/architecture.md, "Adding an environment family"); a name no family claims
is refused with close matches.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

from discodance.core.errors import ConfigError
from discodance.envs.dmc import TASKS as DMC_TASKS  # (dm_control itself is imported when one is made)
from discodance.envs.layouts import PAPER_MAZES, load_maze_file, paper_layout


@dataclass(frozen=True)
class Group:
    """The environments one row of the paper's settings serves (Appendix D.3)."""

    budget: int                   # pretraining env steps per seed
    fixed_skills: int             # the discrete baselines' skill count
    agent: Mapping[str, object]   # the SAC settings (run config fields)


# The SAC settings: the 2D mazes'; the Ant mazes' (width 1,024, batch 512, a 1M replay, entropy
# coefficient 0.6 as the paper gives for DISCO-DANCE there; the baselines share the agent's
# settings); DMC's (width 1,024, batch 1,024, a 1M replay, entropy coefficient 0.2); any Gymnasium
# environment (not in the paper): a mid-sized SAC, as common for MuJoCo tasks.
_AGENT_2D = {"hidden_dim": 128, "batch_size": 64, "entropy_coef": 0.2, "lr": 3e-4, "discount": 0.99}
_BIG = {"lr": 3e-4, "discount": 0.99, "replay_size": 1_000_000}
# Budgets: 2M frames on the easy/normal 2D mazes and DMC, 5M on the hard one and the Ant mazes;
# skills: 50 easy/normal, 70 hard, 100 on the Ant mazes and DMC.
GROUPS = {
    "easy": Group(2_000_000, 50, _AGENT_2D),
    "hard": Group(5_000_000, 70, _AGENT_2D),
    "custom": Group(2_000_000, 50, _AGENT_2D),  # a maze a user drew: the 5x5 mazes' settings
    "ant": Group(5_000_000, 100, {"hidden_dim": 1024, "batch_size": 512, "entropy_coef": 0.6, **_BIG}),
    # no coverage to follow on DMC: one evaluation at the end (its rollouts, for the figure)
    "dmc": Group(2_000_000, 100, {"hidden_dim": 1024, "batch_size": 1024, "entropy_coef": 0.2, **_BIG,
                                  "eval_every": 2_000_000, "eval_episodes": 1}),
    "gym": Group(1_000_000, 50, {"hidden_dim": 256, "batch_size": 256, "entropy_coef": 0.2, **_BIG}),
}
MAZE_GROUPS = ("easy", "hard", "custom")


@dataclass(frozen=True)
class Family:
    """What the package asks of an environment family. ``make(rest, name, episode_length=,
    action_range=, task=, **takes)`` builds one (``rest``: the name after the prefix)."""

    prefix: str
    names: tuple[str, ...]                # its named environments, after the prefix
    make: Callable
    group: Callable[[str], str]           # rest -> its preset group (GROUPS)
    pattern: str = ""                     # what else it takes after the prefix, for listings and messages
    takes: tuple[str, ...] = ()           # make()'s further keyword arguments
    owns: tuple[str, ...] = ()            # run settings only this family takes (empty elsewhere)
    own_tasks: Callable[[str], tuple[str, ...]] = lambda rest: ()  # tasks a made one can reward
    tasks: Callable[[str], tuple[str, ...]] = lambda rest: ()      # downstream tasks its pretraining serves
    task_env: Callable[[str, str], str] = lambda name, task: name  # the environment a task runs in
    finetune_steps: int = 0               # the paper's finetuning budget (env steps per seed)

    def claims(self, rest: str) -> bool:
        """Whether ``rest`` names one of this family's environments (without building it)."""
        return rest in self.names

    def drawn(self, rest: str) -> Path | None:
        """The map file ``rest`` draws its environment from (a maze a user drew), or None."""
        return None

    def refusal(self, name: str, rest: str, known: list[str]) -> ConfigError:
        """The error for a name with this family's prefix that it does not claim."""
        return unknown(name, known)

    def known(self) -> list[str]:
        return [f"{self.prefix}/{n}" for n in self.names]


def patterns() -> list[str]:
    """What the families take beyond their named environments (``maze/<path to a map file>``)."""
    return [f"{f.prefix}/{f.pattern}" for f in FAMILIES.values() if f.pattern]


def unknown(name: str, known: list[str]) -> ConfigError:
    close = difflib.get_close_matches(name, known, n=3)
    hint = f" Did you mean {' or '.join(close)}?" if close else ""
    return ConfigError(f"unknown environment {name!r}.{hint} Known: {', '.join(known)}, or {', '.join(patterns())}.")


def _maze_group(rest: str) -> str:
    return "hard" if rest == "bottleneck" else "easy" if rest in PAPER_MAZES else "custom"


def _layout(rest: str, maze_file):
    if rest in PAPER_MAZES:
        return paper_layout(rest)
    if maze_file is not None:  # the run's own copy of a drawn maze
        return load_maze_file(maze_file, name=Path(rest).stem)
    return load_maze_file(rest)


def _make_maze(rest, name, episode_length=None, action_range=None, task="", maze_file=None):
    from discodance.envs.maze2d import Maze2D
    return Maze2D(_layout(rest, maze_file), name, episode_length=episode_length, action_range=action_range)


def _make_numpy_maze(rest, name, episode_length=None, action_range=None, task="", maze_file=None):
    from discodance.envs.host import HostEnv
    from discodance.envs.numpy_maze import NumpyMaze
    return HostEnv(NumpyMaze(_layout(rest, maze_file), name, episode_length=episode_length, action_range=action_range))


def _make_ant(rest, name, episode_length=None, action_range=None, task="", ant_gear=None):
    if action_range not in (None, 1.0):
        raise ConfigError(f"{name}'s actions are motor controls in [-1, 1]: leave action_range at 0 "
                          f"and set ant_gear to scale their torque")
    from discodance.envs.ant import AntMaze
    from discodance.envs.host import HostEnv
    return HostEnv(AntMaze(rest, name, episode_length=episode_length, gear=ant_gear, goal=task == "goal"))


def _make_dmc(rest, name, episode_length=None, action_range=None, task=""):
    from discodance.envs.dmc import DmcSim
    from discodance.envs.host import HostEnv
    return HostEnv(DmcSim(rest, name, episode_length=episode_length, rewarded=bool(task)))


def _make_gym(rest, name, episode_length=None, action_range=None, task="", env_kwargs="", position="",
              coverage_range="", trusted=True):
    if action_range not in (None, 1.0):
        raise ConfigError(f"{name}'s actions are rescaled from [-1, 1] to its action space's bounds: "
                          f"leave action_range at 0")
    from discodance.envs import gym
    return gym.from_gymnasium(rest, position=gym.parse_position(position),
                              coverage_range=gym.parse_range(coverage_range), episode_length=episode_length,
                              env_kwargs=gym.parse_kwargs(env_kwargs), trusted=trusted)


class _Mazes(Family):
    def claims(self, rest):  # a paper maze, or a map file a user drew
        return rest in PAPER_MAZES or Path(rest).is_file()

    def drawn(self, rest):
        return None if rest in PAPER_MAZES else Path(rest)

    def refusal(self, name, rest, known):
        if Path(rest).suffix or "/" in rest:  # meant as a file
            return ConfigError(f"maze file {rest!r} does not exist; give a path to a text map or one of "
                               f"{self.prefix}/{f', {self.prefix}/'.join(PAPER_MAZES)}")
        return unknown(name, known)


class _AnyId(Family):
    def claims(self, rest):  # whether Gymnasium registers the id is known only when it is made
        return bool(rest)


def _dmc_tasks(rest: str) -> tuple[str, ...]:
    """A DMC domain's four tasks, whichever of them the pretraining was named after."""
    return tuple(t for t in DMC_TASKS if t.partition("_")[0] == rest.partition("_")[0])


def register(family: Family) -> Family:
    """Add ``family`` to the registry under its prefix: names with that prefix are then made,
    preset and listed as the built-in families' are."""
    if not family.prefix or "/" in family.prefix or family.prefix in FAMILIES:
        raise ConfigError(f"a family needs a prefix of its own without '/' (got {family.prefix!r}; taken: "
                          f"{', '.join(FAMILIES)})")
    FAMILIES[family.prefix] = family
    return family


_MAP = "<path to a map file>"
FAMILIES: dict[str, Family] = {f.prefix: f for f in (
    _Mazes("maze", PAPER_MAZES, _make_maze, _maze_group, pattern=_MAP, takes=("maze_file",)),
    _Mazes("numpy-maze", PAPER_MAZES, _make_numpy_maze, _maze_group, pattern=_MAP, takes=("maze_file",)),
    Family("ant", ("empty", "u", "pi"), _make_ant, lambda rest: "ant", takes=("ant_gear",), owns=("ant_gear",),
           own_tasks=lambda rest: ("goal",), tasks=lambda rest: ("goal",), finetune_steps=1_000_000),
    Family("dmc", DMC_TASKS, _make_dmc, lambda rest: "dmc", own_tasks=lambda rest: (rest,), tasks=_dmc_tasks,
           task_env=lambda name, task: f"dmc/{task}", finetune_steps=100_000),
    _AnyId("gym", (), _make_gym, lambda rest: "gym", pattern="<any Gymnasium id, or module:id>",
           takes=("env_kwargs", "position", "coverage_range", "trusted"),
           owns=("env_kwargs", "position", "coverage_range")),
)}
