"""Welch's test from summary statistics, against values worked by hand."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from scipy import stats as scipy_stats

from discodance.eval.stats import describe, summary, welch


def test_welch_by_hand():
    # se^2 = 4/3 + 1/3 = 5/3; t = 4 / sqrt(5/3); df = (5/3)^2 / ((4/3)^2 / 2 + (1/3)^2 / 2) = 50/17
    result = welch(10.0, 2.0, 3, 6.0, 1.0, 3)
    assert result.difference == 4.0
    assert result.t == pytest.approx(4 / math.sqrt(5 / 3))
    assert result.df == pytest.approx(50 / 17)
    assert result.p == pytest.approx(2 * scipy_stats.t.sf(4 / math.sqrt(5 / 3), 50 / 17))
    assert 0.05 < result.p < 0.06  # t = 3.10 on 2.94 df: not significant at 5%, though 4 points apart
    assert "df 2.9" in describe(result) and "p = 0.05" in describe(result)


def test_welch_against_a_published_cell_and_without_spread():
    # ours 87.7 +- 12.5 (3 seeds) against the paper's 98.3 +- 2.6 (10 seeds)
    ours = welch(87.7, 12.5, 3, 98.3, 2.6, 10)
    assert ours.t < 0 and ours.p > 0.2   # 3 seeds of that spread cannot tell 10 points apart
    flat = welch(100.0, 0.0, 3, 100.0, 0.0, 10)
    assert math.isnan(flat.t) and "no test" in describe(flat)
    with pytest.raises(ValueError, match="at least 2"):
        welch(1.0, 0.0, 1, 2.0, 1.0, 3)


def test_summary_is_mean_and_sample_std():
    assert summary([1.0, 2.0, 3.0]) == (2.0, 1.0, 3)
    assert summary([5.0]) == (5.0, 0.0, 1)


def test_welch_script_names_a_bad_side_and_exits_non_zero(tmp_path):
    script = Path(__file__).parents[1] / "scripts" / "welch.py"
    run = tmp_path / "seeds-0-2"
    run.mkdir()
    (run / "eval.json").write_text(json.dumps({"coverage": [60.0, 70.0, 80.0]}))

    def call(*args):
        return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True)

    ok = call(str(run), "--", "paper:70.0,10.0,10")
    assert ok.returncode == 0 and "70.00 ± 10.00 [3] vs 70.00 ± 10.00 [10]" in ok.stdout
    log = tmp_path / "seeds-0-2.log"  # what a shell glob like seeds-* also picks up
    log.write_text("")
    bad = call(str(run), str(log), "--", "paper:70.0,10.0,10")
    assert bad.returncode != 0 and "seeds-0-2.log: not a run directory" in bad.stderr and "Traceback" not in bad.stderr
    spec = call(str(run), "--", "paper:70.0,10.0")
    assert spec.returncode != 0 and "paper:MEAN,STD,N" in spec.stderr and "Traceback" not in spec.stderr
