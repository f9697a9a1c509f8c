"""discodance: unsupervised skill discovery in JAX, centred on DISCO-DANCE (NeurIPS 2023).

``discodance.train``, ``load``, ``evaluate`` (``discodance/api.py``); ``discodance.envs.make``;
``discodance.eval.coverage``."""

__version__ = "0.2.0"

from discodance import envs, eval  # noqa: E402,F401
from discodance.api import Skills, TrainedRun, configure, evaluate, load, resume, train  # noqa: E402,F401

__all__ = ["train", "resume", "load", "evaluate", "configure", "Skills", "TrainedRun", "envs", "eval", "__version__"]
