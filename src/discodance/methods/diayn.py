"""DIAYN (Eysenbach et al., 2019): discrete skills, a fixed uniform set, no exploration term."""

from discodance.methods.base import Method
from discodance.objectives.diayn import Diayn


class DiaynMethod(Method):
    name = "diayn"
    summary = ("discrete, fixed", "log q(z|s') - log p(z)", "none", "uniform")
    objective_type = Diayn

    def objective(self, cfg, feature_dim, capacity, features):
        return Diayn(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)


METHOD = DiaynMethod()
