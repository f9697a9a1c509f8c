"""Every method trains end to end on every maze in a tiny run, and is drawn."""

import json
import re

import pytest

from discodance.cli import main
from discodance.envs.layouts import PAPER_MAZES
from discodance.methods import METHODS

pytestmark = pytest.mark.slow

TINY_RUN = {"hidden_dim": 32, "batch_size": 32, "replay_size": 2000, "check_every": 500, "seed_steps": 0,
            "eval_episodes": 1, "eval_every": 1500, "checkpoint_every": 1500, "walk_repeats": 1}
SKILLS = {"disco-dance": {"skills": 4, "max_skills": 8, "growth_threshold": 4},
          "lsd-disco": {"skills": 4, "max_skills": 8, "growth_threshold": 4},
          "disdain": {"skills": 4, "max_skills": 4, "disdain.members": 3},
          "upside": {"max_skills": 8, "upside.n_max": 3, "upside.phase": 500}}


@pytest.mark.parametrize("maze", PAPER_MAZES)
@pytest.mark.parametrize("method", METHODS)
def test_method_trains_on_maze(tmp_path, method, maze, capsys):
    settings = {**TINY_RUN, **SKILLS.get(method, {"skills": 4, "max_skills": 4})}
    run = tmp_path / "run"
    args = ["train", "--env", f"maze/{maze}", "--method", method, "--steps", "1500", "--out", str(run),
            "--no-progress"] + [x for k, v in settings.items() for x in ("--set", f"{k}={v}")]
    assert main(args) == 0, capsys.readouterr().err
    summary = json.loads((run / "eval.json").read_text())
    assert 0 < summary["coverage"][0] <= 100, (method, maze)
    assert summary["env_steps"][0] >= 1500
    assert (run / "skills.png").stat().st_size > 5000
    if maze == "bottleneck":  # the plot command too, once per method
        assert main(["plot", str(run)]) == 0


@pytest.mark.parametrize("method", METHODS)
def test_train_help_names_every_method(method, capsys):
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())  # argparse wraps at hyphens and spaces
    named = re.findall(r"[\w-]+", help_text.replace("- ", "-").rpartition("--method METHOD")[2].partition("--seeds")[0])
    assert method in named
