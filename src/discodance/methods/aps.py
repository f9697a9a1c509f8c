"""APS (Liu & Abbeel, 2021): continuous skills on a sphere, successor features, particle entropy."""

from dataclasses import dataclass

from discodance.methods.base import Method, require
from discodance.objectives.aps import Aps


@dataclass
class Settings:
    skill_dim: int = 5
    """Dimension of the skills w and the features phi (paper: 5 on the 2D mazes)."""
    knn_k: int = 10
    """Neighbours of the particle entropy, the point itself included (paper: 10 on the 2D mazes)."""


class ApsMethod(Method):
    name = "aps"
    summary = ("continuous, on the unit sphere", "w^T phi(s') / norm(phi(s'))", "particle kNN entropy of phi(s')",
               "sampled afresh (evaluated on as many as the baselines have)")
    objective_type = Aps
    Settings = Settings

    def validate(self, cfg):
        super().validate(cfg)
        require(cfg.own.knn_k <= cfg.batch_size, f"aps.knn_k={cfg.own.knn_k} exceeds the batch size {cfg.batch_size}")

    def objective(self, cfg, feature_dim, capacity, features):
        return Aps(feature_dim, cfg.own.skill_dim, cfg.hidden_dim, cfg.lr, features, cfg.own.knn_k)


METHOD = ApsMethod()
