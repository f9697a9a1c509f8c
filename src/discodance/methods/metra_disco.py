"""METRA with DISCO-DANCE's guidance, as LSD + r_guide is built (methods/lsd_disco.py): METRA's
discrete skills (a skill slot's centred one-hot, the release's discrete mode), a DIAYN
discriminator beside them for the accuracies q(z|s) that the apprentices, growth and the guide
search need, and DISCO-DANCE's guided skill set. Why discrete: guidance grows a finite set of
skills and tells converged ones from stuck ones per skill; continuous skills are neither
finite nor tracked one by one (docs/algorithms/metra.md, "METRA + r_guide")."""

from discodance.methods.base import guided_skill_set
from discodance.methods.metra import METRA_AGENT, MetraMethod
from discodance.objectives.diayn import Diayn, WithDiscriminator
from discodance.objectives.metra import MetraDiscrete


class MetraDisco(MetraMethod):  # (METRA's settings and their checks)
    name = "metra-disco"
    title = "METRA + guide"
    summary = ("discrete, growing", "METRA (+ a discriminator for the apprentices)", "the guide's KL",
               "growth, guide, prioritised")
    objective_type = WithDiscriminator

    def preset(self, level):
        return {**guided_skill_set(level), **METRA_AGENT}

    def objective(self, cfg, feature_dim, capacity, features):
        return WithDiscriminator(MetraDiscrete(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features, cfg.own),
                                 Diayn(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features))


METHOD = MetraDisco()
