"""DISCO-DANCE (Kim et al., NeurIPS 2023): DIAYN's objective with guidance.

Its parts are settings of the run config (``guide``, ``grow`` and the guidance settings,
docs/algorithms/disco-dance.md): the guide term is an exploration term
(``objectives/guide.py``), growth and the guide search run in the skill set's loop
(``training/engine.py: SkillSetLoop``), so the same parts guide any objective with an accuracy.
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
