"""LSD with DISCO-DANCE's guidance (paper Table 3): LSD's objective, a DIAYN discriminator
beside it for the skill accuracies guidance needs, and DISCO-DANCE's guided skill set."""

from discodance.methods.base import Method, guided_skill_set
from discodance.methods.lsd import lsd_agent
from discodance.objectives.diayn import Diayn, WithDiscriminator
from discodance.objectives.lsd import Lsd


class LsdDisco(Method):
    name = "lsd-disco"
    summary = ("discrete, growing", "LSD (+ a discriminator for the apprentices)", "the guide's KL",
               "growth, guide, prioritised")
    objective_type = WithDiscriminator

    def preset(self, level):
        return {**guided_skill_set(level), **lsd_agent(level)}

    def objective(self, cfg, feature_dim, capacity, features):
        return WithDiscriminator(Lsd(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features),
                                 Diayn(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features))


METHOD = LsdDisco()
