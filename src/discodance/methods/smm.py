"""SMM (Lee et al., 2019) as realised in URLB: a VAE density and a skill predictor."""

from dataclasses import dataclass

from discodance.methods.base import Method
from discodance.objectives.smm import Smm


@dataclass
class Settings:
    state_coef: float = 0.1
    """c_s, the weight of the density (state entropy) term, r_explore (paper: 0.1 on the 2D mazes)."""
    latent_coef: float = 1.0
    """c_z, the weight of the latent entropy log n."""
    predictor_coef: float = 1.0
    """c_zs, the weight of the skill predictor's term."""
    urlb_sign: bool = False
    """Add the predictor's cross-entropy as URLB does (its issue #29) instead of SMM's +log q(z|s)."""
    vae_lr: float = 1e-2
    """The VAE's learning rate (URLB)."""
    predictor_lr: float = 1e-3
    """The skill predictor's learning rate (URLB)."""
    vae_hidden: int = 150
    """Width of the VAE's layers (URLB)."""
    vae_code: int = 128
    """The VAE's code size (URLB)."""
    vae_beta: float = 0.5
    """The VAE's KL weight beta (URLB)."""


class SmmMethod(Method):
    name = "smm"
    summary = ("discrete, fixed", "c_z log n + c_zs log q(z|s)", "c_s x VAE density", "uniform")
    objective_type = Smm
    Settings = Settings

    def preset(self, level):
        own = {"smm": {"state_coef": 0.01}} if level == "dmc" else {}  # the paper's DMC value (App. D.3)
        return {**super().preset(level), **own}

    def objective(self, cfg, feature_dim, capacity, features):
        return Smm(feature_dim, capacity, cfg.hidden_dim, features, cfg.own)


METHOD = SmmMethod()
