"""The paper's experiments as named presets (Appendix D.3; docs/presets.md).

``resolve(env, method, overrides)`` layers: Config defaults -> the paper's settings for
this (method, environment) -> the user's overrides, and validates the result.
"""

from __future__ import annotations

import difflib

from discodance import methods
from discodance.compat import current_name, migrate
from discodance.config import GUIDE, Config, build, check_keys, defaults, flatten
from discodance.core.errors import ConfigError
from discodance.envs import group_of, maze_level
from discodance.methods.base import PAPER_RULE, RELEASE_RULE

def paper_preset(method: str, env: str) -> dict:
    """The settings the paper uses for ``method`` on ``env``, by command-line name: the shared
    ones, then the method's (its skill set and its own settings; their defaults are the
    paper's values for the 2D mazes, Appendix D.3)."""
    group = group_of(env)
    preset = {"env": env, "method": method, "steps": group.budget, **group.agent}
    return {**preset, **flatten(methods.get(method).preset(maze_level(env)))}



# The paper's ablations and variants as named presets (docs/presets.md): name -> settings.
VARIANTS = {
    "no-guide-coef": ({"guide.apprentice_weighting": False}, "Table 2: every skill an apprentice, weight 1"),
    "no-random-walk": ({"guide.walk_fraction": 0.0}, "Table 2: the guide among terminal states"),
    "scratch-init": ({"guide.new_skill_init": "scratch"}, "App. E.3 (a): new skills from their random init"),
    "kde": ({"guide.density": "kde"}, "App. E.3 (c): KDE density for the guide search"),
    "walk-0.1": ({"guide.walk_fraction": 0.1}, "App. E.3 (d): random walk of 0.1 T"),
    "walk-0.5": ({"guide.walk_fraction": 0.5}, "App. E.3 (d): random walk of 0.5 T"),
    "epsilon-0.3": ({"guide.epsilon": 0.3}, "App. E.3 (e): accuracy threshold 0.3"),
    "epsilon-0.7": ({"guide.epsilon": 0.7}, "App. E.3 (e): accuracy threshold 0.7"),
    "efficient-walk": ({"guide.efficient_walk": True}, "App. B: the efficient random walk"),
    "cells": ({"guide.density": "cells"}, "App. C: cell-count density"),
    "curriculum": ({"guide.grow": True, "skills": 30, "max_skills": 100}, "App. E.4: a growing skill set (DIAYN, DISDAIN)"),
    "release": ({"discount": 0.9801, "priority": "softmax", "guide.kl_clamp": True, "skills": 10, "episode_length": 50,
                 **RELEASE_RULE},
                "the authors' release's settings"),
    "release-rule": ({**RELEASE_RULE, "skills": 30}, "the release's growth rule, every piece of it, from the "
                     "paper's 30 initial skills"),
    "release-rule-10": ({**RELEASE_RULE, "skills": 10}, "the release's growth rule from its 10 initial skills (the "
                        "2D mazes' default)"),
    "paper-rule": ({**PAPER_RULE, "skills": 30}, "the growth rule as the paper's text reads, from 30 skills"),
    "cpu": ({"hidden_dim": 128, "batch_size": 128, "replay_size": 300_000, "steps": 300_000, "eval_every": 50_000,
             "checkpoint_every": 50_000},
            "a CPU-sized Ant or DMC run: width 128, batch 128, 300k env steps (the paper's: 1,024, 512 or "
            "1,024, 5M or 2M)"),
}


# Config fields that say how long a run is and how it is kept, not what it learns: left out
# when a run is compared with its preset (a cell of a table holds runs of every budget).
BOOKKEEPING = ("env", "method", "variant", "seed", "seeds", "steps", "eval_every", "checkpoint_every", "maze_sha256",
               "wandb")
# Settings that say how a run is evaluated, not what it learns: a table shows them as columns
# (docs/coverage.md), not as settings of a row.
def protocol_settings() -> tuple[str, ...]:
    return ("eval_deterministic",) + tuple(f"{name}.{setting}" for name, method in methods.REGISTRY.items()
                                           for setting in method.protocol_settings)


def _preset_name(config: dict) -> str:
    return config["method"] + (f"+{config['variant']}" if config.get("variant") else "")


def settings_changed(config: dict) -> dict:
    """The settings of a run (its config.json, of any version) that differ from its preset, the
    method and variant on its environment: e.g. {"skills": 10} for a run made with ``--set
    skills=10``. Settings the run does not record count as the preset's, except those it predates
    whose old behaviour differs from today's preset (``compat.BEFORE_ADDED``: the growth rule's
    pieces, which were the paper's text)."""
    config = migrate(flatten(config))
    preset = resolve(config["env"], _preset_name(config)).to_flat()
    return {key: value for key, value in config.items()
            if key in preset and key not in BOOKKEEPING + protocol_settings() and value != preset[key]}


def describe_settings(changed: dict) -> str:
    """``{"skills": 10, "guide.epsilon": 0.3}`` -> ``"guide.epsilon=0.3, skills=10"``."""
    return ", ".join(f"{key}={value}" for key, value in sorted(changed.items()))


# The growth-rule variants (docs/presets.md, "The growth rule"). A run under the default preset's
# rule is named by its method alone, whether made with ``+release-rule-10`` or not; a run under
# another rule carries it in brackets, e.g. ``disco-dance+no-guide-coef [paper-rule]`` (those made
# before the default rule became the release's), so tables keep every rule's runs apart.
RULE_VARIANTS = ("paper-rule", "release-rule", "release-rule-10")


class Label(str):
    """A run's name in tables and figures, ``method[+variant] [rule] (settings)``, that carries its
    parts too, so that a table picks its rows by them rather than by reading the text. ``rule``: a
    growth-rule variant other than the default's; ``changed``: the settings changed from the
    preset, as ``describe_settings`` writes them; ``horizon``: "execution" for an UPSIDE run
    evaluated over whole executions (" [whole executions]")."""
    method: str
    variant: str
    rule: str
    changed: str
    horizon: str

    def __new__(cls, method: str, variant: str = "", rule: str = "", changed: str = "", horizon: str = "episode"):
        text = (method + (f"+{variant}" if variant else "") + (f" [{rule}]" if rule else "") +
                (f" ({changed})" if changed else "") + (" [whole executions]" if horizon == "execution" else ""))
        label = super().__new__(cls, text)
        label.method, label.variant, label.rule, label.changed, label.horizon = method, variant, rule, changed, horizon
        return label

    @property
    def preset(self) -> str:
        """``method[+variant]``."""
        return self.method + (f"+{self.variant}" if self.variant else "")


def run_label(config: dict, horizon: str = "episode") -> Label:
    """A run's name in tables and figures: ``method[+variant]``, its growth rule in brackets
    where it is not the default's, then any settings it changed, e.g. ``disco-dance
    (guide.epsilon=0.3)``, so that such runs are never mixed into the preset's; ``horizon`` as
    ``Label``'s."""
    variant = config.get("variant") or ""
    if variant in RULE_VARIANTS:  # name the rule against the method's own preset
        config, variant = {**config, "variant": ""}, ""
    changed = settings_changed(config)
    preset = resolve(config["env"], _preset_name(config)).to_flat()
    rule = ""
    for name in RULE_VARIANTS:
        target = {k: v for k, v in VARIANTS[name][0].items() if v != preset[k]}
        if target and target.items() <= changed.items():
            rule, changed = name, {k: v for k, v in changed.items() if k not in target}
            break
    return Label(config["method"], variant, rule, describe_settings(changed) if changed else "", horizon)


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


def sources(env: str, method: str, overrides: dict | None = None) -> dict[str, str]:
    """Where each setting of ``resolve(env, method, overrides)`` comes from, by command-line name:
    'default', 'preset' (the paper's for the method on the environment), 'variant' (the named
    preset after a '+'), or 'set' (the caller's)."""
    method_name, variant = split_method(method)
    cfg = resolve(env, method, overrides)
    preset, named = flatten(paper_preset(method_name, env)), variant_settings(variant)
    asked = {current_name(key) for key in flatten(overrides or {})}
    out = {}
    for key in cfg.to_flat():
        out[key] = ("set" if key in asked else "variant" if key in named else "preset" if key in preset
                    else "default")
    return out


def resolve(env: str, method: str, overrides: dict | None = None) -> Config:
    """The run's configuration: paper preset for (method, env), then the variant named after
    a '+' in ``method`` (if any), then ``overrides``."""
    method, variant = split_method(method)
    methods.get(method)  # an unknown method is named before anything else
    overrides = {current_name(k): v for k, v in {**variant_settings(variant), "variant": variant or "",
                                                 **flatten(overrides or {})}.items()}
    check_keys(overrides)
    values = {name: value for name, value in defaults().items()
              if "." not in name or name.partition(".")[0] in (GUIDE, method)}
    preset = paper_preset(method, env)
    values.update(preset)
    values.update(overrides)
    fixed = not values["guide.grow"] and preset.get("skills") == preset.get("max_skills")
    if "max_skills" not in overrides and (values["skills"] > values["max_skills"] or fixed):
        values["max_skills"] = values["skills"]  # (a fixed skill set of another size stays a fixed set)
    return build(values).validated()
