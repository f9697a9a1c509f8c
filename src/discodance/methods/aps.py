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
    entropy_batch: int = 0
    """States the particle entropy seeks each transition's neighbours among: 0, the update's batch
    (batch_size, 64 on the mazes: the paper ports APS onto its SAC); more, the batch and
    entropy_batch - batch_size replay states beside it (URLB: k = 12 within 1,024)."""


class ApsMethod(Method):
    name = "aps"
    summary = ("continuous, on the unit sphere", "w^T phi(s') / norm(phi(s'))", "particle kNN entropy of phi(s')",
               "sampled afresh (evaluated on as many as the baselines have)")
    objective_type = Aps
    Settings = Settings
    zero_allowed = ("entropy_batch",)

    def preset(self, level):
        # the paper's Ant and DMC values (App. D.3)
        own = {"ant": {"aps": {"knn_k": 5}}, "dmc": {"aps": {"knn_k": 12, "skill_dim": 10}}}.get(level, {})
        return {**super().preset(level), **own}

    def validate(self, cfg):
        super().validate(cfg)
        among = cfg.own.entropy_batch or cfg.batch_size
        require(cfg.own.entropy_batch == 0 or cfg.own.entropy_batch >= cfg.batch_size,
                f"aps.entropy_batch={cfg.own.entropy_batch} is smaller than the batch it contains "
                f"(batch_size={cfg.batch_size}): set it to 0 (the batch) or at least {cfg.batch_size}")
        require(cfg.own.knn_k <= among, f"aps.knn_k={cfg.own.knn_k} exceeds the {among} states it searches among "
                                        f"(aps.entropy_batch, else batch_size)")

    def objective(self, cfg, feature_dim, capacity, features):
        more = cfg.own.entropy_batch - cfg.batch_size if cfg.own.entropy_batch else 0
        return Aps(feature_dim, cfg.own.skill_dim, cfg.hidden_dim, cfg.lr, features, cfg.own.knn_k,
                   reference_size=more)


METHOD = ApsMethod()
