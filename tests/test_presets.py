"""The paper's settings as presets (Appendix D.3) and the named variants."""

import pytest

from discodance.core.errors import ConfigError
from discodance.presets import VARIANTS, resolve


@pytest.mark.parametrize("env,steps,skills", [("maze/y", 2_000_000, 50), ("maze/empty", 2_000_000, 50),
                                              ("maze/bottleneck", 5_000_000, 70)])
def test_budgets_and_skill_counts(env, steps, skills):
    dd = resolve(env, "disco-dance")
    assert (dd.steps, dd.skills, dd.guide.reward, dd.guide.grow, dd.priority) == (steps, 10, True, True, "proportional")
    for baseline in ("diayn", "disdain", "smm", "lsd"):
        cfg = resolve(env, baseline)
        assert (cfg.steps, cfg.skills, cfg.max_skills, cfg.guide.reward, cfg.guide.grow) == (steps, skills, skills, False, False)


def test_paper_hyperparameters():
    cfg = resolve("maze/bottleneck", "disco-dance")
    assert (cfg.hidden_dim, cfg.batch_size, cfg.lr, cfg.discount, cfg.entropy_coef) == (128, 64, 3e-4, 0.99, 0.2)
    assert (cfg.guide.coef, cfg.guide.epsilon, cfg.guide.growth_threshold, cfg.guide.walk_fraction) == (1e-4, 0.5, 5, 0.2)
    assert (resolve("maze/y", "disdain").own.members, resolve("maze/y", "disdain").own.coef) == (40, 100)
    assert resolve("maze/y", "smm").own.state_coef == 0.1
    aps = resolve("maze/y", "aps").own
    assert (aps.skill_dim, aps.knn_k) == (5, 10)
    up = resolve("maze/y", "upside").own
    assert (up.T, up.H, up.eta, up.n_start, up.n_max) == (5, 5, 0.5, 2, 8)


def test_variants_apply_and_are_recorded():
    cfg = resolve("maze/bottleneck", "disco-dance+no-guide-coef")
    assert cfg.method == "disco-dance" and cfg.variant == "no-guide-coef" and not cfg.guide.apprentice_weighting
    assert resolve("maze/bottleneck", "disco-dance+no-random-walk").guide.walk_fraction == 0.0
    # --set wins over the variant
    assert resolve("maze/bottleneck", "disco-dance+walk-0.5", {"walk_fraction": 0.3}).guide.walk_fraction == 0.3
    for name in VARIANTS:
        base = "diayn" if name == "curriculum" else "disco-dance"
        assert resolve("maze/y", f"{base}+{name}").variant == name
    with pytest.raises(ConfigError, match="Did you mean no-random-walk"):
        resolve("maze/y", "disco-dance+no-walk")


def test_the_default_growth_rule_is_the_releases_and_the_papers_text_is_a_variant():
    dd = resolve("maze/w", "disco-dance")
    assert (dd.guide.growth_compare, dd.guide.convergence_test, dd.guide.growth_count, dd.guide.stall_steps, dd.skills) == \
        ("<=", "any", "frozen", 250_000, 10)
    paper = resolve("maze/w", "disco-dance+paper-rule")
    assert (paper.guide.growth_compare, paper.guide.convergence_test, paper.guide.growth_count, paper.guide.stall_steps, paper.skills) == \
        ("<", "mean", "live", 0, 30)
    assert resolve("ant/pi", "disco-dance").skills == 30 and resolve("ant/pi", "disco-dance").guide.growth_compare == "<="


def test_the_ant_presets_and_their_cpu_scale():
    paper, cpu = resolve("ant/pi", "disco-dance"), resolve("ant/pi", "disco-dance+cpu")
    assert (paper.hidden_dim, paper.batch_size, paper.steps, paper.entropy_coef) == (1024, 512, 5_000_000, 0.6)
    assert (cpu.hidden_dim, cpu.batch_size, cpu.steps, cpu.entropy_coef, cpu.skills) == (128, 128, 300_000, 0.6, 30)
    # LSD's reward is far below the entropy bonus at 0.6 on the Ant: its release's coefficient
    for method in ("lsd", "lsd-disco+cpu"):
        assert resolve("ant/u", method).entropy_coef == 0.003
    assert resolve("maze/w", "lsd").entropy_coef == resolve("maze/w", "diayn").entropy_coef == 0.2
    assert resolve("ant/u", "diayn").entropy_coef == 0.6


def test_runs_are_named_by_their_growth_rule():
    from discodance.presets import run_label
    default = resolve("maze/w", "disco-dance").to_flat()
    assert run_label(default) == "disco-dance"
    assert run_label(resolve("maze/w", "disco-dance+release-rule-10").to_dict()) == "disco-dance"
    assert run_label(resolve("maze/w", "disco-dance+release-rule").to_dict()) == "disco-dance [release-rule]"
    # a run made before the growth settings existed ran the paper's rule from 30 skills, and one
    # made before the fallback existed (no stall_steps in its config) ran without it
    older = {k: v for k, v in default.items()
             if k not in ("guide.growth_compare", "guide.convergence_test", "guide.growth_count")}
    assert run_label({**older, "skills": 30, "guide.stall_steps": 0}) == "disco-dance [paper-rule]"
    oldest = {k: v for k, v in older.items() if k != "guide.stall_steps"}
    assert run_label({**oldest, "skills": 30}) == "disco-dance [paper-rule]"
    ablation = resolve("maze/bottleneck", "disco-dance+no-guide-coef",
                       {"growth_compare": "<", "convergence_test": "mean", "growth_count": "live", "stall_steps": 0,
                        "skills": 30, "epsilon": 0.3}).to_dict()
    assert run_label(ablation) == "disco-dance+no-guide-coef [paper-rule] (guide.epsilon=0.3)"
    # the label carries its parts, which the tables choose rows by
    label = run_label(ablation)
    assert (label.method, label.variant, label.rule, label.changed, label.horizon, label.preset) == \
        ("disco-dance", "no-guide-coef", "paper-rule", "guide.epsilon=0.3", "episode", "disco-dance+no-guide-coef")
    upside = run_label(resolve("maze/y", "upside").to_dict(), horizon="execution")
    assert upside == "upside [whole executions]" and upside.method == "upside" and not upside.variant
