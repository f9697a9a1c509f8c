"""The optional parts of discodance and the ``pip install`` extra that brings each: the 2D mazes
need only the core; a missing extra is named in one line with the command that installs it."""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

from discodance.core.errors import ConfigError

# module -> (the extra that installs it, what needs it)
EXTRAS = {
    "mujoco": ("mujoco", "the Ant mazes, DMC and rendering"),
    "dm_control": ("mujoco", "DMC's cheetah and quadruped"),
    "rliable": ("aggregates", "the finetuning aggregates (rliable's IQM and performance profiles)"),
    "gymnasium": ("gym", "gym/ environments"),
    "ray": ("ray", "--backend ray"),
    "tensorboardX": ("tensorboard", "TensorBoard logs"),
    "wandb": ("wandb", "logging to Weights & Biases"),
}


def install_hint(module: str) -> str:
    extra, what = EXTRAS[module]
    return f"{what} need {module}, which is not installed: pip install 'discodance[{extra}]'"


def need(module: str) -> ModuleType:
    """``module`` imported, or a ConfigError naming the extra that installs it."""
    try:
        return importlib.import_module(module)
    except ImportError as err:
        if err.name and err.name.split(".")[0] != module.split(".")[0]:
            raise  # (installed, but one of its own imports failed: its message says which)
        raise ConfigError(install_hint(module.split(".")[0])) from None


def available(module: str) -> bool:
    return importlib.util.find_spec(module) is not None
