"""LSD (Park et al., 2022) with discrete skills: a 1-Lipschitz phi and (phi(s') - phi(s))^T z."""

from discodance.methods.base import Method
from discodance.objectives.lsd import Lsd


class LsdMethod(Method):
    name = "lsd"
    summary = ("discrete, fixed", "(phi(s') - phi(s))^T z, phi 1-Lipschitz", "none", "uniform")
    objective_type = Lsd

    def objective(self, cfg, feature_dim, capacity, features):
        return Lsd(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)


METHOD = LsdMethod()
