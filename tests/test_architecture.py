"""docs/architecture.md's walk-through: a family and a method defined outside the package join
through the public registries and train, evaluate and reopen end to end like the built-in ones."""

import dataclasses

import pytest

import discodance
from conftest import RUN
from discodance import envs, methods
from discodance.core.errors import ConfigError
from discodance.envs.layouts import load_maze_file
from discodance.envs.maze2d import Maze2D
from discodance.objectives.diayn import Diayn

CORRIDOR = """\
+---+---+---+
| S         |
+---+---+---+
"""


@dataclasses.dataclass(frozen=True)
class TinySettings:
    members: int = 1
    """How many discriminators (this toy's only setting, to show ``--set tiny.members``)."""


class Tiny(methods.Method):
    """DIAYN's objective under a name of its own, with one setting of its own."""

    name = "tiny"
    summary = ("discrete, fixed", "log q(z|s') - log p(z)", "none", "uniform")
    objective_type = Diayn
    Settings = TinySettings

    def objective(self, cfg, feature_dim, capacity, features):
        return Diayn(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)


@pytest.fixture
def registered(tmp_path, monkeypatch):
    path = tmp_path / "corridor.txt"
    path.write_text(CORRIDOR)

    def make(rest, name, episode_length=None, action_range=None, task=""):
        return Maze2D(load_maze_file(path, name=rest), name, episode_length=episode_length, action_range=action_range)

    monkeypatch.setattr(methods, "REGISTRY", dict(methods.REGISTRY))  # (each test leaves the registries as it found them)
    monkeypatch.setattr(methods, "METHODS", methods.METHODS)
    monkeypatch.setattr(envs.families, "FAMILIES", dict(envs.families.FAMILIES))
    monkeypatch.setattr(envs, "FAMILIES", envs.families.FAMILIES)
    family = envs.register(envs.Family("corridor", ("short",), make, group=lambda rest: "easy"))
    method = methods.register(Tiny())
    return family, method


@pytest.mark.slow
def test_a_new_family_and_a_new_method_train_evaluate_and_reopen(tmp_path, registered):
    assert "corridor/short" in envs.known_envs() and "tiny" in methods.METHODS
    cfg = discodance.configure("corridor/short", "tiny", **{"tiny.members": 2})
    assert (cfg.own.members, cfg.skills, cfg.steps) == (2, 50, 2_000_000)  # the easy group's preset
    settings = {k: v for k, v in RUN.items() if k not in ("eval_every", "checkpoint_every")}
    run = discodance.train("corridor/short", "tiny", steps=600, out=tmp_path / "run", skills=3, max_skills=3,
                           **settings)
    assert run.config.env == "corridor/short" and run.config.method == "tiny" and 0 < run.summary["mean"] <= 100
    skills = discodance.load(tmp_path / "run")  # (config.json names the family and the method: both resolve)
    assert skills.skills == [0, 1, 2]
    positions = skills.rollout(skill=2)["positions"][0]  # (T+1, 2), inside the corridor's one row of cells
    (x0, x1), (y0, y1) = skills.env.extent
    assert positions.shape == (skills.env.episode_length + 1, 2) and (x1 - x0, y1 - y0) == (3, 1)
    assert ((positions >= [x0, y0]) & (positions <= [x1, y1])).all()


def test_registering_a_taken_name_or_an_unclaimed_one_is_refused(registered):
    with pytest.raises(ConfigError, match="a prefix of its own"):
        envs.register(envs.Family("maze", (), lambda *a, **k: None, group=lambda rest: "easy"))
    with pytest.raises(ConfigError, match="a name of its own"):
        methods.register(Tiny())
    with pytest.raises(ConfigError, match="unknown environment 'corridor/long'. Did you mean corridor/short"):
        envs.check_name("corridor/long")
