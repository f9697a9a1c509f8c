"""DISCO-DANCE (Kim et al., NeurIPS 2023): DIAYN's objective with guidance.

Its guidance is one module, ``methods/guidance.py``: the growth rule, the guide search by random
walks and a density, the frozen guide policy, apprentices and new skills initialised from the
guide; the guide reward is an exploration term of the update (``objectives/guide.py``). Its
settings are the run config's guidance section (``guide.*``, ``methods/guidance.py: GuideSettings``;
docs/algorithms/disco-dance.md), so the same parts guide any objective with an accuracy.
"""

from discodance.methods.base import Method, guided_skill_set
from discodance.objectives.diayn import Diayn


class DiscoDance(Method):
    name = "disco-dance"
    summary = ("discrete, growing", "DIAYN", "the guide's KL, apprentices only", "growth, guide, prioritised")
    objective_type = Diayn

    def preset(self, level):
        return guided_skill_set(level)

    def objective(self, cfg, feature_dim, capacity, features):
        return Diayn(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)


METHOD = DiscoDance()
