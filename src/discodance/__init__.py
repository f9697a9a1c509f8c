"""discodance: unsupervised skill discovery in JAX, centred on DISCO-DANCE (NeurIPS 2023)."""

__version__ = "0.1.0"

from discodance import envs, eval  # noqa: E402,F401  (what ``import discodance`` offers: envs.make, eval.coverage)
