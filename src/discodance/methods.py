"""The methods: each a skill objective, with or without DISCO-DANCE's guidance, on one SAC core.

    reward = r_skill (the objective) + r_guide (guided methods only)          (paper Eq. 4)

| method      | skills                | objective (r_skill)                         | skill set                   |
|-------------|-----------------------|---------------------------------------------|-----------------------------|
| disco-dance | discrete, growing     | DIAYN                                       | growth, guide, prioritised  |
| diayn       | discrete, fixed       | DIAYN                                       | uniform                     |
| disdain     | discrete, fixed       | DIAYN + ensemble disagreement               | uniform                     |
| smm         | discrete, fixed       | VAE density + skill predictor               | uniform                     |
| aps         | continuous, sphere    | particle entropy + successor features       | -                           |
| lsd         | discrete, fixed       | (phi(s') - phi(s))^T z, phi 1-Lipschitz     | uniform                     |
| lsd-disco   | discrete, growing     | LSD (+ a discriminator for the apprentices) | growth, guide, prioritised  |
| upside      | discrete, a tree      | discriminator among siblings, diffusing part| tree growth (train/upside)  |
"""

from __future__ import annotations

from discodance.agents import objectives as obj

METHODS = ("disco-dance", "diayn", "disdain", "smm", "aps", "lsd", "lsd-disco", "upside")
GUIDED = ("disco-dance", "lsd-disco")
CONTINUOUS = ("aps",)


def build_objective(cfg, feature_dim: int, capacity: int, features):
    """The skill objective of ``cfg.method``; ``features`` maps observations to the
    objective's input (the (x, y) position in the mazes)."""
    method = cfg.method
    diayn = obj.Diayn(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)
    if method in ("disco-dance", "diayn"):
        return diayn
    if method == "disdain":
        return obj.Disdain(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features, cfg.disdain_members,
                           cfg.disdain_coef)
    if method == "smm":
        return obj.Smm(feature_dim, capacity, cfg.hidden_dim, features, cfg.smm_state_coef, cfg.smm_latent_coef,
                       cfg.smm_predictor_coef, cfg.smm_urlb_sign, cfg.smm_vae_lr, cfg.smm_predictor_lr,
                       cfg.smm_vae_hidden, cfg.smm_vae_code, cfg.smm_vae_beta)
    if method == "aps":
        return obj.Aps(feature_dim, cfg.aps_skill_dim, cfg.hidden_dim, cfg.lr, features, cfg.aps_knn_k)
    lsd = obj.Lsd(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)
    if method == "lsd":
        return lsd
    if method == "lsd-disco":
        return obj.WithDiscriminator(lsd, diayn)
    if method == "upside":
        return obj.Upside(feature_dim, capacity, cfg.hidden_dim, cfg.lr, features)
    raise ValueError(f"unknown method {method!r}")
