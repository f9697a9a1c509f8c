"""The command line's manners: settings listed as a run would use them, the resolved config
printed, a note before a run of hours, no traceback on a closed pipe, help on every flag."""

import argparse
import json
import subprocess
import sys

from discodance import __version__
from discodance.cli import build_parser, long_run_note, main
from discodance.config import CONFIG_FORMAT, Config
from discodance.presets import resolve


def test_list_settings_shows_what_the_run_would_use_and_where_it_comes_from(capsys):
    assert main(["train", "--list-settings", "--env", "maze/bottleneck", "--method", "disco-dance+kde",
                 "--set", "lr=0.001"]) == 0
    out = capsys.readouterr().out
    assert "skills = 10  [preset]" in out and "growth_compare = '<='  [preset]" in out  # not the base 30 and '<'
    assert "density = 'kde'  [variant]" in out and "lr = 0.001  [set]" in out and "tau = 0.005  [default]" in out
    assert main(["train", "--list-settings", "--method", "disdain"]) == 0
    assert "disdain.members = " in capsys.readouterr().out


def test_print_config_prints_the_config_json_the_run_would_write(capsys, tmp_path):
    assert main(["train", "--print-config", "--env", "ant/u", "--method", "diayn+cpu", "--set", "skills=7"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["format"] == CONFIG_FORMAT and printed["skills"] == 7 and printed["hidden_dim"] == 128
    assert Config.from_dict(printed) == resolve("ant/u", "diayn+cpu", {"skills": 7})
    assert not list(tmp_path.iterdir())


def test_a_run_of_hours_on_a_cpu_says_so_and_names_the_cpu_preset():
    note = long_run_note(resolve("ant/u", "disco-dance"))
    assert note.startswith("note: on this CPU this run will take roughly") and "days" in note and "`+cpu`" in note
    assert "hours" in long_run_note(resolve("maze/bottleneck", "disco-dance"))  # the paper's 5M steps
    assert long_run_note(resolve("maze/bottleneck", "disco-dance", {"steps": 200_000})) is None  # the quick start


def test_a_closed_pipe_ends_quietly():
    done = subprocess.run(f"{sys.executable} -m discodance.cli train --list-settings --method diayn | head -1",
                          shell=True, capture_output=True, text=True, timeout=120)
    assert done.stdout.startswith("the settings of") and "Traceback" not in done.stderr and not done.stderr.strip()


def test_every_flag_has_help_and_env_names_every_family(capsys):
    parser = build_parser()
    parsers = [parser] + [a.choices[name] for a in parser._actions if isinstance(a, argparse._SubParsersAction)
                          for name in a.choices]
    for p in parsers:
        for action in p._actions:
            if not isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                assert action.help, f"{p.prog} {action.option_strings or action.dest} has no help"
    env_help = next(a.help for a in parsers[1]._actions if "--env" in a.option_strings)
    assert all(family in env_help for family in ("maze/", "numpy-maze/", "ant/", "dmc/", "gym/"))
    assert main(["--version"]) == 0 and capsys.readouterr().out.strip() == f"discodance {__version__}"
