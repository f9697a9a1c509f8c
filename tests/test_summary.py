"""Numbers read back from run directories."""

import pytest

from discodance.eval.summary import at_budget, evaluations, mean_std


def evaluations_at(run_dir, steps):
    return {seed: at_budget(evals, steps) for seed, evals in evaluations(run_dir).items()}


def coverage_at(run_dir, steps):
    return {seed: cov for seed, (_, cov) in evaluations_at(run_dir, steps).items()}


def test_evaluations_at_a_budget(tmp_path):
    (tmp_path / "coverage.csv").write_text(
        "chunk,seed,env_steps,coverage,buckets,reachable\n"
        "1,0,100000,40.0,40,100\n1,1,100000,42.0,42,100\n"
        "2,0,200000,50.0,50,100\n2,1,201500,55.0,55,100\n")
    assert coverage_at(tmp_path, 100_000) == {0: 40.0, 1: 42.0}
    assert coverage_at(tmp_path, 150_000) == {0: 50.0, 1: 55.0}  # the evaluation that ends such a run
    assert coverage_at(tmp_path, 200_000) == {0: 50.0, 1: 55.0}
    assert coverage_at(tmp_path, 10**9) == {0: 50.0, 1: 55.0}    # never got there: the last one
    assert evaluations_at(tmp_path, 200_000) == {0: (200_000, 50.0), 1: (201_500, 55.0)}


def test_a_seed_evaluated_again_at_the_same_steps_counts_at_its_last_evaluation(tmp_path):
    """Seed 0 reached its budget at 200k and was evaluated there twice more while seed 1 went on
    (UPSIDE's seeds advance by phases): its cell is its last evaluation, as in eval.json, not the
    lowest of the three."""
    (tmp_path / "coverage.csv").write_text(
        "chunk,seed,env_steps,coverage,buckets,reachable\n"
        "1,0,200000,98.0,98,100\n1,1,150000,50.0,50,100\n"
        "2,0,200000,95.0,95,100\n2,1,180000,55.0,55,100\n"
        "3,0,200000,97.0,97,100\n3,1,210000,60.0,60,100\n")
    assert evaluations_at(tmp_path, 200_000) == {0: (200_000, 97.0), 1: (210_000, 60.0)}
    assert evaluations_at(tmp_path, 10**9) == {0: (200_000, 97.0), 1: (210_000, 60.0)}


def test_mean_and_sample_std():
    mean, std = mean_std([86.0, 70.0, 100.0])
    assert mean == pytest.approx(85.333, abs=1e-3) and std == pytest.approx(15.011, abs=1e-3)
    assert mean_std([52.0]) == (52.0, 0.0)


def test_coverage_curve_is_the_mean_shaded_one_std_either_side_and_counts_its_seeds(tmp_path):
    from discodance.eval.plots import coverage_curve, plt  # plots selects the Agg backend

    # two runs of one method: seed 0 evaluated at chunks 10 and 20, seed 1 (another run, its
    # random walks longer) at chunks 9 and 19; each seed's n-th evaluation is the n-th point
    rows = [{"chunk": c, "seed": s, "env_steps": steps, "coverage": cov}
            for c, s, steps, cov in [(10, 0, 1000, 40.0), (20, 0, 2000, 70.0), (9, 1, 1100, 60.0), (19, 1, 2100, 90.0)]]
    _, ax = plt.subplots()
    coverage_curve(rows, tmp_path / "unused.png", label="disco-dance", ax=ax)
    coverage_curve(rows[:1], tmp_path / "unused.png", label="smm", ax=ax)
    two, _ = ax.get_lines()
    assert list(two.get_ydata()) == [50.0, 80.0] and list(two.get_xdata()) == [1050.0, 2050.0]
    band = ax.collections[0].get_paths()[0].vertices[:, 1]  # sample std of (40, 60) and (70, 90): 14.14
    assert band.min() == pytest.approx(50.0 - 14.142, abs=1e-3) and band.max() == pytest.approx(80.0 + 14.142, abs=1e-3)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["disco-dance (2 seeds)", "smm (1 seed)"]
    plt.close("all")
