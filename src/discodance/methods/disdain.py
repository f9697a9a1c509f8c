"""DISDAIN (Strouse et al., 2022): DIAYN with an ensemble whose disagreement is r_explore."""

from dataclasses import dataclass

from discodance.methods.base import Method
from discodance.objectives.disdain import Disdain


@dataclass
class Settings:
    members: int = 40
    """Discriminators in the ensemble (paper: 40 on the 2D mazes)."""
    coef: float = 100.0
    """lambda, the weight of the ensemble disagreement (paper: 100 on the 2D mazes)."""


class DisdainMethod(Method):
    name = "disdain"
    summary = ("discrete, fixed", "DIAYN (ensemble mean)", "lambda x ensemble disagreement", "uniform")
    objective_type = Disdain
    Settings = Settings

    def preset(self, level):
        # the paper's Ant and DMC values (App. D.3)
        own = {"ant": {"disdain": {"members": 20}}, "dmc": {"disdain": {"members": 2, "coef": 10.0}}}.get(level, {})
        return {**super().preset(level), **own}

    def objective(self, cfg, feature_dim, capacity, features):
        return Disdain(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features, cfg.own.members, cfg.own.coef)


METHOD = DisdainMethod()
