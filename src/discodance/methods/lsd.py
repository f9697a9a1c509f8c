"""LSD (Park et al., 2022) with discrete skills: a 1-Lipschitz phi and (phi(s') - phi(s))^T z."""

from discodance.methods.base import Method, fixed_skill_set
from discodance.objectives.lsd import Lsd

# SAC's entropy coefficient for LSD's reward on the Ant mazes: the paper gives none, so LSD's
# release's (its README's Ant command with discrete skills, --alpha 0.003). At the paper's 0.6 for
# DISCO-DANCE the entropy bonus is ~10x LSD's reward per step (docs/algorithms/lsd.md).
ANT_ENTROPY_COEF = 0.003


def lsd_agent(level: str) -> dict:
    return {"entropy_coef": ANT_ENTROPY_COEF} if level == "ant" else {}


class LsdMethod(Method):
    name = "lsd"
    summary = ("discrete, fixed", "(phi(s') - phi(s))^T z, phi 1-Lipschitz", "none", "uniform")
    objective_type = Lsd

    def preset(self, level):
        return {**fixed_skill_set(level), **lsd_agent(level)}

    def objective(self, cfg, feature_dim, capacity, features):
        return Lsd(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)


METHOD = LsdMethod()
