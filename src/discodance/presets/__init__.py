"""The paper's experiments as named presets (Appendix D.3; docs/presets.md).

``resolve(env, method, overrides)`` layers: Config defaults -> the paper's settings for
this (method, environment) -> the user's overrides, and validates the result.
"""

from __future__ import annotations

import difflib

from discodance.envs import maze_level
from discodance.errors import ConfigError
from discodance.methods import GUIDED, METHODS
from discodance.train.config import Config, check_keys

# Pretraining budget per maze level (Appendix D.3): 2M frames easy/normal, 5M hard.
BUDGET = {"easy": 2_000_000, "hard": 5_000_000, "custom": 2_000_000}
# Fixed skill counts of the discrete baselines (Appendix D.3): 50 easy/normal, 70 hard.
BASELINE_SKILLS = {"easy": 50, "hard": 70, "custom": 50}


def paper_preset(method: str, env: str) -> dict:
    """The settings the paper uses for ``method`` on ``env`` (2D mazes)."""
    level = maze_level(env)
    preset = {"env": env, "method": method, "steps": BUDGET[level],
              "hidden_dim": 128, "batch_size": 64, "entropy_coef": 0.2, "lr": 3e-4, "discount": 0.99}
    if method in GUIDED:
        preset.update(skills=30, max_skills=100, guide=True, grow=True, priority="proportional")
    elif method == "upside":  # a tree of up to 100 nodes (the skills setting is unused)
        preset.update(skills=2, max_skills=100, guide=False, grow=False, priority="uniform",
                      upside_T=5, upside_H=5, upside_eta=0.5, upside_n_start=2, upside_n_max=8)
    else:  # the baselines: a fixed set of skills, sampled uniformly (APS: as many sampled w to evaluate)
        preset.update(skills=BASELINE_SKILLS[level], max_skills=BASELINE_SKILLS[level],
                      guide=False, grow=False, priority="uniform")
    # the baselines' settings for the 2D mazes (paper Appendix D.3)
    preset.update(disdain_members=40, disdain_coef=100.0, smm_state_coef=0.1, aps_skill_dim=5, aps_knn_k=10)
    return preset


# The paper's ablations and variants as named presets (docs/presets.md): name -> settings.
VARIANTS = {
    "no-guide-coef": ({"apprentice_weighting": False}, "Table 2: every skill an apprentice, weight 1"),
    "no-random-walk": ({"walk_fraction": 0.0}, "Table 2: the guide among terminal states"),
    "scratch-init": ({"new_skill_init": "scratch"}, "App. E.3 (a): new skills from their random init"),
    "kde": ({"density": "kde"}, "App. E.3 (c): KDE density for the guide search"),
    "walk-0.1": ({"walk_fraction": 0.1}, "App. E.3 (d): random walk of 0.1 T"),
    "walk-0.5": ({"walk_fraction": 0.5}, "App. E.3 (d): random walk of 0.5 T"),
    "epsilon-0.3": ({"epsilon": 0.3}, "App. E.3 (e): accuracy threshold 0.3"),
    "epsilon-0.7": ({"epsilon": 0.7}, "App. E.3 (e): accuracy threshold 0.7"),
    "efficient-walk": ({"efficient_walk": True}, "App. B: the efficient random walk"),
    "cells": ({"density": "cells"}, "App. C: cell-count density"),
    "curriculum": ({"grow": True, "skills": 30, "max_skills": 100}, "App. E.4: a growing skill set (DIAYN, DISDAIN)"),
    "release": ({"discount": 0.9801, "priority": "softmax", "kl_clamp": True, "skills": 10, "episode_length": 50,
                 "stall_steps": 250_000},
                "the authors' release's settings"),
}


# Config fields that say how long a run is and how it is kept, not what it learns: left out
# when a run is compared with its preset (a cell of a table holds runs of every budget).
BOOKKEEPING = ("env", "method", "variant", "seed", "seeds", "steps", "eval_every", "checkpoint_every")


def _preset_name(config: dict) -> str:
    return config["method"] + (f"+{config['variant']}" if config.get("variant") else "")


def settings_changed(config: dict) -> dict:
    """The settings of a run (its config.json) that differ from its preset, the method and
    variant on its environment: e.g. {"skills": 10} for a run made with ``--set skills=10``.
    Fields the run does not record (it predates them) count as the preset's."""
    preset = resolve(config["env"], _preset_name(config)).to_dict()
    return {key: value for key, value in config.items()
            if key in preset and key not in BOOKKEEPING and value != preset[key]}


def describe_settings(changed: dict) -> str:
    """``{"skills": 10, "epsilon": 0.3}`` -> ``"epsilon=0.3, skills=10"``."""
    return ", ".join(f"{key}={value}" for key, value in sorted(changed.items()))


def run_label(config: dict) -> str:
    """A run's name in tables and figures: ``method[+variant]``, then any settings it changed,
    e.g. ``disco-dance (skills=10)``, so that such runs are never mixed into the preset's."""
    changed = settings_changed(config)
    return _preset_name(config) + (f" ({describe_settings(changed)})" if changed else "")


def split_method(name: str) -> tuple[str, str | None]:
    """``disco-dance+no-random-walk`` -> ("disco-dance", "no-random-walk")."""
    method, _, variant = name.partition("+")
    return method, variant or None


def variant_settings(variant: str | None) -> dict:
    if variant is None:
        return {}
    if variant not in VARIANTS:
        close = difflib.get_close_matches(variant, VARIANTS, n=2)
        hint = f" Did you mean {' or '.join(close)}?" if close else ""
        raise ConfigError(f"unknown variant {variant!r}.{hint} Known: {', '.join(VARIANTS)}")
    return dict(VARIANTS[variant][0])


def resolve(env: str, method: str, overrides: dict | None = None) -> Config:
    """The run's configuration: paper preset for (method, env), then the variant named after
    a '+' in ``method`` (if any), then ``overrides``."""
    method, variant = split_method(method)
    overrides = {**variant_settings(variant), "variant": variant or "", **(overrides or {})}
    if method not in METHODS:
        close = difflib.get_close_matches(method, METHODS, n=2)
        hint = f" Did you mean {' or '.join(close)}?" if close else ""
        raise ConfigError(f"unknown method {method!r}.{hint} Known: {', '.join(METHODS)}")
    overrides = dict(overrides or {})
    check_keys(overrides)
    values = Config().to_dict()
    values.update(paper_preset(method, env))
    values.update(overrides)
    cfg = Config(**values)
    if "max_skills" not in overrides and cfg.skills > cfg.max_skills:
        cfg = cfg.replace(max_skills=cfg.skills)
    return cfg.validated()
