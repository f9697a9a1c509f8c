"""The skill set (prioritised sampling, growth rule, apprentices) and the guide choice (Eq. 3)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from discodance.agents import networks as nets
from discodance.agents.sac import copy_skill_rows
from discodance.skills import skillset as sk
from discodance.skills.guide_selection import cell_scores, kde_scores, knn_scores, select_guide


def skillset_with(accuracies, capacity=6, guide=None):
    n = len(accuracies)
    s = sk.init_skillset(capacity, n, fifo_length=2)
    fifo = jnp.zeros((capacity, 2)).at[:n].set(jnp.asarray(accuracies, jnp.float32)[:, None])
    s = s._replace(accuracy_fifo=fifo)
    if guide is not None:
        s = s._replace(guide=jnp.int32(guide), has_guide=jnp.asarray(True))
    return s


# ---- prioritised skill sampling (Appendix A) -------------------------------------------------
def test_proportional_priorities_by_hand():
    s = skillset_with([0.9, 0.5, 0.0], capacity=5)
    probs = jax.nn.softmax(sk.sampling_logits(s, "proportional", 0.1))
    # errors 0.1, 0.5, 1.0 plus floor 0.1 -> 0.2 : 0.6 : 1.1, inactive slots 0
    np.testing.assert_allclose(probs, [0.2 / 1.9, 0.6 / 1.9, 1.1 / 1.9, 0, 0], atol=1e-6)


def test_softmax_priorities_are_the_release_rule():
    s = skillset_with([0.9, 0.5, 0.0], capacity=4)
    probs = np.asarray(jax.nn.softmax(sk.sampling_logits(s, "softmax", 0.1)))
    w = np.exp([0.0, 0.5, 1.0])
    np.testing.assert_allclose(probs, list(w / w.sum()) + [0], atol=1e-6)


def test_uniform_and_empirical_frequencies():
    s = skillset_with([0.9, 0.5, 0.0], capacity=4)
    probs = jax.nn.softmax(sk.sampling_logits(s, "uniform", 0.1))
    np.testing.assert_allclose(probs, [1 / 3, 1 / 3, 1 / 3, 0], atol=1e-6)
    draws = jax.vmap(lambda k: sk.sample_skill(k, s, "proportional", 0.1))(jax.random.split(jax.random.PRNGKey(0), 20000))
    freq = np.bincount(np.asarray(draws), minlength=4) / 20000
    np.testing.assert_allclose(freq, [0.2 / 1.9, 0.6 / 1.9, 1.1 / 1.9, 0], atol=0.015)


def test_fifo_records_terminal_accuracy_and_wraps():
    s = sk.init_skillset(3, 2, fifo_length=2)
    for q in (0.2, 0.4, 0.9):
        s = sk.record_episode(s, 1, q)
    np.testing.assert_allclose(s.accuracy_fifo[1], [0.9, 0.4])  # 0.2 was pushed out
    assert float(sk.skill_accuracy(s)[1]) == pytest.approx(0.65)
    assert int(s.episodes[1]) == 3 and int(s.episodes[0]) == 0


# ---- the growth rule (Appendix A: fewer than rho unconverged -> add rho) ----------------------
PAPER = sk.GrowthRule(5)                                   # <, mean, live, no fallback
RELEASE = sk.GrowthRule(5, 0.5, "<=", "any", "frozen", 250_000)


def played(histories, capacity=40, fifo_length=5, guide=None):
    """A skill set whose skill i ended its episodes with the accuracies ``histories[i]``, in order."""
    s = sk.init_skillset(capacity, len(histories), fifo_length)
    for i, qs in enumerate(histories):
        for q in qs:
            s = sk.record_episode(s, i, q)
    return s if guide is None else s._replace(guide=jnp.int32(guide), has_guide=jnp.asarray(True))


def test_growth_rule():
    four_unconverged = skillset_with([0.9] * 26 + [0.1] * 4, capacity=100)
    five_unconverged = skillset_with([0.9] * 25 + [0.1] * 5, capacity=100)
    assert bool(sk.should_grow(four_unconverged, PAPER))
    assert not bool(sk.should_grow(five_unconverged, PAPER))
    full = skillset_with([0.9] * 30, capacity=30)
    assert not bool(sk.should_grow(full, PAPER))  # no room left: the cap guard


def test_growth_comparison_fewer_than_or_at_most_rho():
    five = skillset_with([0.9] * 25 + [0.1] * 5, capacity=100)
    six = skillset_with([0.9] * 24 + [0.1] * 6, capacity=100)
    at_most = PAPER._replace(compare="<=")
    assert not bool(sk.should_grow(five, PAPER)) and bool(sk.should_grow(five, at_most))  # 5 < 5 no, 5 <= 5 yes
    assert not bool(sk.should_grow(six, at_most))


def test_convergence_test_mean_or_any_of_the_last_five():
    s = played([[0.9, 0.9, 0.9, 0.9, 0.3],     # mean 0.78: converged; one episode <= 0.5: not for "any"
                [0.6, 0.6, 0.6, 0.1, 0.1],     # mean 0.40: unconverged for both
                [0.6, 0.6, 0.6, 0.6, 0.6],     # converged for both
                [0.1, 0.9, 0.9, 0.9, 0.9, 0.9]])  # its 0.1 was pushed out of the FIFO of 5
    np.testing.assert_array_equal(sk.unconverged(s, 0.5, "mean")[:4], [False, True, False, False])
    np.testing.assert_array_equal(sk.unconverged(s, 0.5, "any")[:4], [True, True, False, False])
    assert int(sk.growth_count(s, PAPER)) == 1 and int(sk.growth_count(s, PAPER._replace(test="any"))) == 2


def test_growth_count_live_or_frozen_at_each_growth():
    # 10 skills: 0-5 converged, 6-9 not, when the set grows by 5 (10-14, unconverged).
    s = played([[0.9] * 5] * 6 + [[0.2] * 5] * 4, guide=0)
    frozen = PAPER._replace(count="frozen")
    grown, _ = sk.add_skills(s, 5, guide=0, unconverged_now=sk.unconverged(s, 0.5))
    np.testing.assert_array_equal(grown.retired[:15], [True] * 6 + [False] * 9)
    assert int(sk.growth_count(grown, PAPER)) == int(sk.growth_count(grown, frozen)) == 9
    # the guide, crowded by its five copies, falls back to 0.3: the live count has it again
    crowded = sk.record_episode(sk.record_episode(grown, 0, 0.3), 0, 0.3)   # mean 0.66 -> "any" only
    for _ in range(5):
        crowded = sk.record_episode(crowded, 0, 0.3)                          # mean 0.3
    assert int(sk.growth_count(crowded, PAPER)) == 10
    assert int(sk.growth_count(crowded, frozen)) == 9                         # retired for good
    # 6 of the 9 still counted converge: live 4 (<= 5 grows at "<" too), frozen 3
    done = crowded
    for i in range(6, 12):
        for _ in range(5):
            done = sk.record_episode(done, i, 0.9)
    assert int(sk.growth_count(done, PAPER)) == 4 and int(sk.growth_count(done, frozen)) == 3
    # a second growth retires only skills converged now: skill 0 (unconverged now) was retired already
    again, _ = sk.add_skills(done, 5, guide=7, unconverged_now=sk.unconverged(done, 0.5))
    np.testing.assert_array_equal(again.retired[:20], [True] * 12 + [False] * 8)
    # without the rule's mask nothing new retires
    assert bool((sk.add_skills(done, 5, guide=7)[0].retired == done.retired).all())


def test_stall_fallback_is_the_release_branch_b():
    # 6 of 30 unconverged: the paper's rule (fewer than rho = 5) does not fire.
    six = skillset_with([0.9] * 24 + [0.1] * 6, capacity=100, guide=3)
    fallback = PAPER._replace(stall_steps=250_000)
    stalled = lambda s, steps, rule=fallback: bool(sk.growth_stalled(s, rule, steps))
    assert not bool(sk.should_grow(six, fallback))
    assert not stalled(six, 250_000) and stalled(six, 250_001)  # more than 250k since the last growth
    assert not stalled(six, 10**6, PAPER)  # off: the paper
    assert not stalled(six._replace(has_guide=jnp.asarray(False)), 10**6)  # needs a guide
    # the release's threshold: at most rho + 5 = 10 counted (the old "< 2 rho" left 10 out)
    assert stalled(skillset_with([0.9] * 20 + [0.1] * 10, capacity=100, guide=3), 10**6)
    assert not stalled(skillset_with([0.9] * 19 + [0.1] * 11, capacity=100, guide=3), 10**6)
    assert not stalled(skillset_with([0.9] * 26 + [0.1] * 4, capacity=100, guide=3), 10**6)  # rule A's case
    # the stall growth adds rho skills and raises rho to 10 for good
    grown, _ = sk.add_skills(six, 5, guide=3, env_steps=250_001, stalled=True)
    assert int(grown.n_active) == 35 and int(grown.threshold_raise) == 5 and int(grown.last_growth) == 250_001
    assert not stalled(grown, 500_001) and stalled(grown, 500_002)
    nine = grown._replace(accuracy_fifo=grown.accuracy_fifo.at[:26].set(0.9))  # 9 unconverged
    assert bool(sk.should_grow(nine, fallback))  # 9 < 10: the raised threshold
    converged_first = lambda n: grown._replace(accuracy_fifo=jnp.zeros_like(grown.accuracy_fifo).at[:n].set(0.9))
    assert stalled(converged_first(20), 10**6)           # 15 of 35 unconverged: at most rho + raise + rho
    assert not stalled(converged_first(19), 10**6)       # 16
    again, _ = sk.add_skills(nine, 5, guide=3, env_steps=260_000)  # a regular growth keeps rho
    assert int(again.threshold_raise) == 5 and int(again.last_growth) == 260_000


def test_the_release_rule_on_a_short_history():
    """Every piece at once, worked by hand: 10 skills, rho = 5."""
    histories = ([[0.9] * 5] * 5                      # 0-4 converged
                 + [[0.9, 0.9, 0.9, 0.9, 0.4]] * 1    # 5: mean 0.82 -> converged by the mean, not by "any"
                 + [[0.1] * 5] * 4)                   # 6-9 unconverged
    s = played(histories, guide=0)
    assert int(sk.growth_count(s, PAPER)) == 4 and bool(sk.should_grow(s, PAPER))        # 4 < 5
    assert int(sk.growth_count(s, RELEASE)) == 5 and bool(sk.should_grow(s, RELEASE))    # 5 <= 5
    grown, _ = sk.add_skills(s, 5, guide=0, unconverged_now=sk.unconverged(s, 0.5, "any"))
    assert int(grown.retired.sum()) == 5                                                  # 0-4 retire; 5 does not
    assert int(sk.growth_count(grown, RELEASE)) == 10                                     # 5, 6-9 and 10-14
    assert not bool(sk.should_grow(grown, RELEASE))
    assert not bool(sk.growth_stalled(grown, RELEASE, 250_000)) and bool(sk.growth_stalled(grown, RELEASE, 250_001))


def test_add_skills_activates_slots_and_sets_the_guide():
    s = skillset_with([0.9, 0.8, 0.7], capacity=10)
    grown, new = sk.add_skills(s, 5, guide=2)
    np.testing.assert_array_equal(new, [0, 0, 0, 1, 1, 1, 1, 1, 0, 0])
    assert int(grown.n_active) == 8 and int(grown.guide) == 2 and bool(grown.has_guide)
    assert float(sk.skill_accuracy(grown)[3:8].max()) == 0.0  # new skills start unconverged
    partial, new = sk.add_skills(skillset_with([0.9] * 8, capacity=10), 5, guide=0)
    assert int(partial.n_active) == 10 and int(new.sum()) == 2


def test_apprentice_weights():
    s = skillset_with([0.9, 0.2, 0.5, 0.0], capacity=6, guide=1)
    np.testing.assert_allclose(sk.apprentice_weights(s, 0.5), [0, 0, 0.5, 1.0, 0, 0])  # the guide is no apprentice
    np.testing.assert_allclose(sk.apprentice_weights(s, 0.5, use_coefficient=False), [1, 0, 1, 1, 0, 0])
    no_guide = skillset_with([0.9, 0.2, 0.5, 0.0], capacity=6)
    np.testing.assert_allclose(sk.apprentice_weights(no_guide, 0.5), 0)


def test_new_skills_copy_the_guide_policy():
    params = nets.actor_init(jax.random.PRNGKey(0), 2, 2, capacity=8, hidden=16)
    new = jnp.arange(8) >= 5
    copied = copy_skill_rows(params, 2, new)
    s = jax.random.normal(jax.random.PRNGKey(1), (4, 2))
    for z in (5, 6, 7):
        for a, b in zip(nets.actor_apply(copied, s, jnp.full(4, z)), nets.actor_apply(copied, s, jnp.full(4, 2))):
            np.testing.assert_array_equal(a, b)
    untouched = nets.actor_apply(copied, s, jnp.full(4, 1))
    np.testing.assert_array_equal(untouched[0], nets.actor_apply(params, s, jnp.full(4, 1))[0])


# ---- Eq. 3: the guide is the skill owning the sparsest random-walk arrival state ------------
LINE = jnp.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [7.0, 0.0]])


def test_knn_scores_by_hand():
    valid = jnp.ones(4, bool)
    np.testing.assert_allclose(knn_scores(LINE, valid, 1), [1, 1, 2, 4], atol=1e-6)
    np.testing.assert_allclose(knn_scores(LINE, valid, 2), [2, 1.5, 2.5, 5], atol=1e-6)
    # an invalid point is neither a neighbour nor a candidate
    scores = knn_scores(LINE, valid.at[3].set(False), 1)
    np.testing.assert_allclose(scores[:3], [1, 1, 2], atol=1e-6)
    assert scores[3] == -jnp.inf


def test_select_guide_is_argmax_over_skills_of_max_over_points():
    skill_of = jnp.array([0, 0, 1, 1])  # skill 0 owns 0 and 1, skill 1 owns 3 and 7
    guide, score = select_guide(LINE, skill_of, jnp.ones(4, bool), density="knn", knn_k=1)
    assert int(guide) == 1 and float(score) == pytest.approx(4.0)
    guide, _ = select_guide(LINE, jnp.array([1, 1, 0, 0]), jnp.ones(4, bool).at[3].set(False),
                            density="knn", knn_k=1)
    assert int(guide) == 0  # without the point at 7, the sparsest is 3, owned by skill 0


def test_knn_matches_brute_force_beyond_one_block_and_the_release_ranking():
    pts = jax.random.uniform(jax.random.PRNGKey(0), (1300, 2)) * 10
    valid = jax.random.bernoulli(jax.random.PRNGKey(1), 0.8, (1300,))
    p, v = np.asarray(pts, np.float64), np.asarray(valid)
    d = np.sqrt(((p[:, None] - p[None]) ** 2).sum(-1))
    d_others = np.where(np.eye(1300, dtype=bool) | ~v[None], np.inf, d)
    expected = np.sort(d_others, 1)[:, :4].mean(1)
    ours = np.asarray(knn_scores(pts, valid, 4))
    np.testing.assert_allclose(ours[v], expected[v], rtol=1e-4)
    # the release's k = 5 counting the point itself ranks exactly as k = 4 others
    d_self = np.where(~v[None], np.inf, d)
    release = np.sort(d_self, 1)[:, :5].mean(1)
    assert np.argmax(np.where(v, release, -1)) == np.argmax(np.where(v, ours, -1))


def test_kde_scores_by_hand():
    pts = jnp.array([[0.0, 0.0], [0.0, 1.0], [5.0, 5.0]])
    h = 1.0
    scores = kde_scores(pts, jnp.ones(3, bool), bandwidth=h)
    d2 = np.array([[0, 1, 50], [1, 0, 41], [50, 41, 0]], float)
    log_density = np.log(np.exp(-0.5 * d2 / h**2).sum(1) / 3) - 2 * np.log(h * np.sqrt(2 * np.pi))
    np.testing.assert_allclose(scores, -log_density, rtol=1e-5)
    assert int(jnp.argmax(scores)) == 2


def test_cell_scores_by_hand():
    pts = jnp.array([[0.1, 0.1], [0.2, 0.3], [0.4, 0.2], [1.6, 0.1], [2.7, 2.7], [2.6, 2.9]])
    np.testing.assert_allclose(cell_scores(pts, jnp.ones(6, bool), 0.5), [-3, -3, -3, -1, -2, -2])
    guide, _ = select_guide(pts, jnp.arange(6), jnp.ones(6, bool), density="cells", cell_size=0.5)
    assert int(guide) == 3
