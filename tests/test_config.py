"""The run configuration: the methods' own settings, old config.json files, and the rules that
refuse settings a method cannot train with."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from discodance import methods
from discodance.cli import main
from discodance.config import Config, apply_overrides, defaults, field_docs
from discodance.core.errors import ConfigError
from discodance.presets import resolve

ROOT = Path(__file__).parents[1]


def test_a_methods_own_settings_are_nested_under_its_name():
    cfg = resolve("maze/y", "disdain", apply_overrides({}, ["disdain.members=7", "disdain.coef=3"]))
    assert (cfg.own.members, cfg.own.coef) == (7, 3.0)
    saved = cfg.to_dict()
    assert saved["disdain"] == {"members": 7, "coef": 3.0} and "disdain.members" not in saved
    assert Config.from_dict(json.loads(cfg.to_json())) == cfg
    assert resolve("maze/y", "diayn").own is None and "diayn" not in resolve("maze/y", "diayn").to_dict()


@pytest.mark.parametrize("pairs,message", [
    (["disdain.members=7"], "disdain.members is a setting of disdain, and this run's method is diayn"),
    (["disdain.memebrs=7"], "Did you mean disdain.members"),
    (["disdain_members=7"], "disdain.members is a setting of disdain, and this run's method is diayn"),  # (old name)
    (["smm.vae_lr=fast"], "expected float"),
])
def test_method_settings_are_refused_with_a_way_out(pairs, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        resolve("maze/y", "diayn", apply_overrides({}, pairs))


def test_list_settings_names_every_setting_with_its_default_and_meaning(capsys):
    assert main(["train", "--list-settings"]) == 0
    out = capsys.readouterr().out
    for name in ("guide.coef", "guide.epsilon", "disdain.members", "smm.vae_lr", "aps.knn_k", "upside.phase"):
        assert re.search(rf"^{re.escape(name)} = ", out, re.M), name
    assert set(field_docs()) == set(defaults())


def test_every_registered_method_has_a_doc_page_and_a_summary():
    for name, method in methods.REGISTRY.items():
        assert method.name == name and len(method.summary) == 4 and all(method.summary)
        page = "disco-dance" if name == "disco-dance" else name.replace("lsd-disco", "lsd").replace("metra-disco", "metra")
        assert (ROOT / "docs" / "algorithms" / f"{page}.md").exists(), name


# --- settings a method cannot train with (each passed validation before) ----------------------

def test_guidance_needs_an_objective_with_a_skill_accuracy():
    """LSD alone has no q(z|s): its guide weights and growth count never moved, and with the
    efficient walk the engine failed on an unbound accuracy. Now refused, naming lsd-disco."""
    for overrides in ({"guide": True, "efficient_walk": True}, {"guide": True}, {"grow": True}):
        with pytest.raises(ConfigError, match="lsd has no skill accuracy .* use lsd-disco"):
            resolve("maze/y", "lsd", overrides)
    assert resolve("maze/y", "lsd-disco", {"efficient_walk": True}).guide.efficient_walk


def test_upside_refuses_an_update_interval_its_nodes_never_reach():
    """A node's own part is upside.T + upside.H = 10 steps on the 2D mazes: update_every=20 once
    passed (it is under the maze's 30) and then never updated."""
    with pytest.raises(ConfigError, match="update_every=20 exceeds a node's 10 own steps"):
        resolve("maze/y", "upside", {"update_every": 20})
    assert resolve("maze/y", "upside", {"update_every": 10}).update_every == 10


def test_continuous_skills_refuse_guidance():
    with pytest.raises(ConfigError, match="aps has continuous skills"):
        resolve("maze/y", "aps", {"guide": True})
    with pytest.raises(ConfigError, match="aps.knn_k=100 exceeds the 64 states it searches among"):
        resolve("maze/y", "aps", {"aps.knn_k": 100})


def test_readme_python_example_runs_after_import_discodance_alone():
    """The README's Python snippet, in a fresh interpreter: ``import discodance`` must bring
    ``discodance.eval`` (it once did not)."""
    readme = (ROOT / "README.md").read_text().partition("The environments follow Brax's functional convention")[2]
    snippet = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    assert snippet.startswith("import jax, discodance\n") and "discodance.eval.coverage" in snippet
    result = subprocess.run([sys.executable, "-c", snippet + "\nprint(coverage)"], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert 0 < float(result.stdout.split()[-1]) <= 100
