"""Reading run directories written by earlier versions of discodance, in one place.

Everything else reads the current format only: an old ``config.json`` passes through ``migrate``
and an old checkpoint's arrays through ``stored_names`` before anything uses them. The
generations (``tests/test_compat.py`` reads one of each):

config.json
  1. no ``format``; every method's own settings flat, for every run (``disdain_members``).
  2. ``format`` 2: a method's own settings nested under its name (``{"disdain": {"members": 40}}``);
     the guidance settings flat (``guide``, ``grow``, ``guide_coef``, ``epsilon``, ...).
  3. ``format`` 3 (current): the guidance settings nested under ``guide``
     (``{"guide": {"reward": true, "epsilon": 0.5, ...}}``; ``--set guide.epsilon=0.3``).
  Settings added later whose default differs from what older runs did: ``BEFORE_ADDED``.

eval.json
  1. the run's own protocol alone (``coverage``, ``deterministic``), no ``seeds``;
  2. with ``seeds``; 3. (current) with ``horizon`` and ``protocols``, the coverage under sampled
  actions and under the policy mean. ``eval_summary`` reads each as the current one.

checkpoint.npz
  Arrays moved within the state (``MOVED``), arrays added later (``ADDED_LATER``, which older runs
  had at zero); format 1 metadata records no writer (``training/trainer.py: check_writer`` takes it
  as the config's), format 2's records its settings by the names of their day (``current_name``).

Old setting names keep working on the command line and in the Python API too (``current_name``).
"""

from __future__ import annotations

import dataclasses

from discodance import methods
from discodance.core.types import actions_name
from discodance.methods.guidance import GuideSettings

# ---------------------------------------------------------------------------- config.json

# The guidance settings, flat before format 3 (the three whose names changed, then the rest).
_GUIDE_RENAMED = {"guide": "guide.reward", "grow": "guide.grow", "guide_coef": "guide.coef"}
_GUIDE_RENAMED.update({f.name: f"guide.{f.name}" for f in dataclasses.fields(GuideSettings)
                       if f"guide.{f.name}" not in _GUIDE_RENAMED.values()})
# A method's own settings, named <method>_<field> before format 2.
_METHOD_RENAMED = {f"{m.name}_{f.name}": f"{m.name}.{f.name}" for m in methods.REGISTRY.values() if m.Settings
                   for f in dataclasses.fields(m.Settings)}
RENAMED = {**_GUIDE_RENAMED, **_METHOD_RENAMED}

# Settings added after runs were made whose behaviour differs from the new default: such a run's
# config.json lacks them and loads with the value it was made with.
BEFORE_ADDED = {"upside.eval_horizon": "execution",  # UPSIDE was evaluated over its whole executions
                # the growth rule was the paper's text, without the release's fallback (these are
                # also the defaults of GuideSettings)
                "guide.growth_compare": "<", "guide.convergence_test": "mean", "guide.growth_count": "live",
                "guide.stall_steps": 0}


def current_name(key: str) -> str:
    """A setting's name today: ``epsilon`` -> ``guide.epsilon``, ``disdain_members`` -> ``disdain.members``."""
    return RENAMED.get(key, key)


def migrate(values: dict) -> dict:
    """Settings by command-line name (``config.flatten`` of a config.json of any format) in this
    version's names: renamed settings take their new names (``RENAMED``); the method settings of
    other methods than the run's, which format 1 wrote for every run, are dropped; settings the
    file lacks take the value it ran with (``BEFORE_ADDED``)."""
    values = dict(values)
    values.pop("format", None)  # (config.json's version, not a setting)
    method = values.get("method", "disco-dance")
    out = {key: value for key, value in BEFORE_ADDED.items() if key.partition(".")[0] in ("guide", method)}
    for key, value in values.items():
        if key in _METHOD_RENAMED and not _METHOD_RENAMED[key].startswith(method + "."):
            continue
        out[current_name(key)] = value
    return out


# ---------------------------------------------------------------------------- eval.json

def eval_summary(summary: dict, first_seed: int, horizon: str) -> dict:
    """An eval.json of any generation with what the current one holds: ``seeds`` (from the run's
    first seed where it lacks them), ``horizon`` (``horizon``, the run's, where it does not say)
    and in ``protocols`` the run's own evaluation, the top level's coverage under its actions
    (``deterministic``), where it is not there already."""
    out = dict(summary)
    if not out.get("seeds"):
        out["seeds"] = list(range(first_seed, first_seed + len(summary["coverage"])))
    out.setdefault("horizon", horizon)
    own = {actions_name(summary.get("deterministic")): {"coverage": summary["coverage"]}}
    out["protocols"] = {**own, **summary.get("protocols", {})}
    return out


# ---------------------------------------------------------------------------- checkpoint.npz

# State added after the first release of the format: a checkpoint without it resumes with the
# initial value (zeros), which is what those runs had. (The budget is set from the config.)
ADDED_LATER = (".skills.last_growth", ".skills.threshold_raise", ".skills.retired", ".budget")
# Where earlier versions kept what now lives elsewhere in the state (new prefix -> old prefix):
# the objective and the guide policy sat in the agent, the walk queue and UPSIDE's tree at the top.
# (Before that, the discriminator was the agent's ``disc`` and ``disc_opt``.)
MOVED = ((".objective['params']", ".agent.disc"), (".objective['opt']", ".agent.disc_opt"),
         (".objective", ".agent.objective"), (".guide.actor", ".agent.guide_actor"), (".guide.queue", ".queue"),
         (".method_state.parent", ".skills.parent"), (".method_state", ".tree"))


def stored_name(key: str, stored) -> str:
    """The name under which a checkpoint holding the arrays ``stored`` keeps the state's array
    ``key``: its own, or where an earlier version kept it (``key`` itself if neither is there)."""
    older = [old + key[len(new):] for new, old in MOVED if key.startswith(new)]
    return next((k for k in [key] + older if k in stored), key)
