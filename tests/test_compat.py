"""Run directories of every earlier generation open (``compat.py``): config.json formats 1, 2 and
3, checkpoints whose arrays sat elsewhere, runs without provenance or a checkpoint writer; and the
settings' old names keep working on the command line and in the API."""

import dataclasses
import json

import numpy as np
import pytest

import discodance
from discodance import compat, methods
from discodance.cli import main
from discodance.config import CONFIG_FORMAT, Config, apply_overrides
from discodance.core import rundir
from discodance.presets import resolve, run_label

OLD_GUIDE_NAMES = {"reward": "guide", "grow": "grow", "coef": "guide_coef"}


def as_written_by(cfg: Config, generation: int) -> dict:
    """``cfg``'s config.json as the version writing format ``generation`` wrote it."""
    values = cfg.to_dict()
    if generation == 3:
        return {"format": 3, **values}
    guide = {OLD_GUIDE_NAMES.get(k, k): v for k, v in values.pop("guide").items()}
    values.update(guide)  # format 1 and 2: the guidance settings flat, by their old names
    if generation == 2:
        return {"format": 2, **values}
    own = values.pop(cfg.method, None) or {}
    # format 1: every method's own settings flat, for every run; the run's method's as set
    for method in methods.REGISTRY.values():
        if method.Settings:
            values.update({f"{method.name}_{k}": v for k, v in dataclasses.asdict(method.Settings()).items()})
    values.update({f"{cfg.method}_{k}": v for k, v in own.items()})
    return values


def test_the_current_format_is_the_last_generation():
    assert CONFIG_FORMAT == 3 and json.loads(resolve("maze/y", "diayn").to_json())["format"] == 3


@pytest.mark.parametrize("generation", [1, 2, 3])
@pytest.mark.parametrize("method,settings", [
    ("disdain", {"disdain.members": 7, "guide.epsilon": 0.3, "skills": 12}),
    ("disco-dance", {"guide.walk_fraction": 0.0, "guide.density": "kde", "guide.coef": 1e-3}),
    ("diayn", {"guide.grow": True, "skills": 30, "max_skills": 100}),
])
def test_each_generation_of_config_json_reads_as_the_config_it_recorded(generation, method, settings):
    cfg = resolve("maze/y", method, settings)
    old = as_written_by(cfg, generation)
    assert Config.from_dict(old) == cfg
    assert run_label(old) == run_label(cfg.to_dict())


def test_settings_a_generation_lacks_take_the_value_it_ran_with():
    """Before the growth rule's pieces were settings, runs grew by the paper's text (``BEFORE_ADDED``),
    which is not today's default preset: such a run says so in its label."""
    old = as_written_by(resolve("maze/y", "disco-dance", {"skills": 30}), 2)  # (the paper-rule variant: 30)
    for name in ("growth_compare", "convergence_test", "growth_count", "stall_steps"):
        del old[name]
    cfg = Config.from_dict(old)
    assert (cfg.guide.growth_compare, cfg.guide.convergence_test, cfg.guide.growth_count,
            cfg.guide.stall_steps) == ("<", "mean", "live", 0)
    assert run_label(old) == "disco-dance [paper-rule]"


def test_old_setting_names_work_on_the_command_line_and_in_the_api():
    asked = apply_overrides({}, ["epsilon=0.3", "guide=false", "grow=false", "guide_coef=0.01", "disdain_members=7"])
    assert asked == {"guide.epsilon": 0.3, "guide.reward": False, "guide.grow": False, "guide.coef": 0.01,
                     "disdain.members": 7}
    cfg = resolve("maze/y", "disdain", asked)
    assert (cfg.guide.epsilon, cfg.guide.reward, cfg.own.members) == (0.3, False, 7)
    assert resolve("maze/y", "disco-dance", {"walk_fraction": 0.1}).guide == resolve("maze/y", "disco-dance+walk-0.1").guide
    # nested as config.json holds them, too
    assert resolve("maze/y", "disco-dance", {"guide": {"epsilon": 0.3}}).guide.epsilon == 0.3


def test_every_renamed_setting_names_a_current_one():
    current = set(resolve("maze/y", "disco-dance").to_flat()) | {
        f"{m.name}.{f.name}" for m in methods.REGISTRY.values() if m.Settings for f in dataclasses.fields(m.Settings)}
    assert set(compat.RENAMED.values()) <= current and not set(compat.RENAMED) & current
    assert set(compat.BEFORE_ADDED) <= current


@pytest.mark.slow
@pytest.mark.xdist_group("trained-run")
def test_checkpoints_of_earlier_layouts_still_load(copy, capsys):
    with np.load(copy / "checkpoint.npz") as data:
        arrays = dict(data)
    # before the stall fallback: those arrays start at zero
    for key in compat.ADDED_LATER:
        del arrays[key]
    # before the restructuring: the objective and the guide policy sat in the agent, the queue at the top
    for key in [k for k in arrays if k.startswith((".objective", ".guide"))]:
        old = key.replace(".objective", ".agent.objective", 1).replace(".guide.actor", ".agent.guide_actor", 1)
        arrays[old.replace(".guide.queue", ".queue", 1)] = arrays.pop(key)
    np.savez(copy / "checkpoint.npz", **arrays)
    (copy / "checkpoint.prev.npz").unlink(missing_ok=True)
    assert main(["eval", str(copy)]) == 0
    del arrays[".skills.growths"]
    np.savez(copy / "checkpoint.npz", **arrays)
    capsys.readouterr()
    assert main(["eval", str(copy)]) == 2
    assert "has no array .skills.growths" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.xdist_group("trained-run")
def test_a_run_directory_of_the_first_generation_loads_evaluates_and_resumes(copy, capsys):
    """config.json of format 1 (flat, every method's settings, no format), no provenance.json, a
    checkpoint that does not record its writer."""
    cfg = Config.from_dict(json.loads((copy / rundir.CONFIG).read_text()))
    (copy / rundir.CONFIG).write_text(json.dumps(as_written_by(cfg, 1)))
    (copy / rundir.PROVENANCE).unlink()
    path = copy / rundir.CHECKPOINT
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(bytes(arrays["__meta__"]).decode())
    del meta["writer"]
    arrays["__meta__"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    np.savez(path, **arrays)
    assert discodance.load(copy).skills
    assert main(["eval", str(copy)]) == 0
    assert main(["train", "--resume", str(copy), "--steps", "3500", "--no-progress"]) == 0
    assert json.loads((copy / rundir.PROVENANCE).read_text())["created"] is None
    assert json.loads((copy / rundir.CONFIG).read_text())["format"] == CONFIG_FORMAT  # resumed: rewritten as today's


def test_each_generation_of_eval_json_reads_as_the_current_one():
    from discodance.eval.tables import protocol_coverage
    first = {"coverage": [50.0, 60.0], "env_steps": [1000, 1000], "deterministic": True}  # the run's own protocol
    second = {**first, "seeds": [4, 5]}
    third = {**second, "horizon": "execution",
             "protocols": {"sampled": {"coverage": [70.0, 80.0]}, "policy-mean": {"coverage": [50.0, 60.0]}}}
    read = [compat.eval_summary(s, first_seed=4, horizon="episode") for s in (first, second, third)]
    assert [r["seeds"] for r in read] == [[4, 5]] * 3
    assert [protocol_coverage(r, "policy-mean") for r in read] == [([50.0, 60.0], "episode")] * 2 + \
        [([50.0, 60.0], "execution")]
    assert [protocol_coverage(r, "sampled") for r in read] == [(None, "episode")] * 2 + [([70.0, 80.0], "execution")]
    assert "protocols" not in first and "seeds" not in first  # (read, not changed)


@pytest.mark.slow
@pytest.mark.xdist_group("trained-run")
def test_a_checkpoint_whose_writer_recorded_old_names_is_checked_by_them(copy, capsys):
    path = copy / rundir.CHECKPOINT
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(bytes(arrays["__meta__"]).decode())
    settings = meta["writer"]["settings"]
    settings["epsilon"] = 0.9  # as format 2 recorded it, and not what config.json says
    del settings["guide.epsilon"]
    arrays["__meta__"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    np.savez(path, **arrays)
    (copy / rundir.PREVIOUS).unlink(missing_ok=True)
    assert main(["eval", str(copy)]) == 2
    assert "guide.epsilon=0.9 in the checkpoint, 0.5 in config.json" in capsys.readouterr().err
