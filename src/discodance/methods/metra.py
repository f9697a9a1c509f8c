"""METRA (Park, Rybkin & Levine, ICLR 2024): skills along a representation held to a temporal
distance (objectives/metra.py; docs/algorithms/metra.md). Continuous skills, unit vectors in R^d;
SAC's temperature tuned to a target entropy, as the release does."""

from dataclasses import dataclass

from discodance.methods.base import Method, fixed_skill_set, require
from discodance.objectives.metra import Metra


@dataclass
class Settings:
    skill_dim: int = 2
    """d, the dimension of phi and of the skills (the release: 2 on the Ant and its maze, 4 on DMC's quadruped;
    the preset: 4 on DMC, 2 elsewhere)."""
    dual_lambda: float = 30.0
    """lambda's initial value, the Lagrange multiplier of the temporal-distance constraint (the release: 30)."""
    dual_slack: float = 1e-3
    """eps, the slack of the constraint: phi gains nothing by steps shorter than sqrt(1 - eps) (the release: 1e-3)."""
    per_dimension_constraint: bool = False
    """Bound the squared distance averaged over phi's dimensions, as the release computes it, instead of the
    paper's ||phi(s) - phi(s')||^2 <= 1 (the same for d = 1; the release's bound on the sum is d)."""


# SAC as METRA's release runs it: the temperature tuned to -|A|/2 from 0.01 (its --alpha).
METRA_AGENT = {"entropy_tuning": True, "entropy_coef": 0.01, "target_entropy": -0.5}


def metra_skill_set(level: str) -> dict:
    """A fixed set of evaluation skills (the fixed baselines' count: each evaluation rolls out
    that many skills drawn once from the prior) and METRA's SAC."""
    return {**fixed_skill_set(level), **METRA_AGENT}


class MetraMethod(Method):
    name = "metra"
    title = "METRA"
    summary = ("continuous, unit vectors in R^d", "(phi(s') - phi(s))^T z, ||phi(s) - phi(s')|| <= 1", "none",
               "uniform on the sphere")
    objective_type = Metra
    Settings = Settings

    def preset(self, level):
        # d = 4 on DMC, as the release's quadruped; 2 elsewhere (its Ant and maze)
        return {**metra_skill_set(level), **({"metra": {"skill_dim": 4}} if level == "dmc" else {})}

    def objective(self, cfg, feature_dim, capacity, features):
        return Metra(feature_dim, cfg.own.skill_dim, cfg.hidden_dim, cfg.lr, features, cfg.own)

    def validate(self, cfg):
        super().validate(cfg)
        check_dual(self.name, cfg.own)


def check_dual(name: str, settings: Settings) -> None:
    require(settings.dual_lambda > 0 and 0 <= settings.dual_slack < 1,
            f"{name}.dual_lambda must be positive and {name}.dual_slack in [0, 1)")


METHOD = MetraMethod()
