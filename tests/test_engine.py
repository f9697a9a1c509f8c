"""The compiled training engine: growth without recompiling, budgets, the guide search."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from discodance.presets import resolve
from discodance.training.engine import make_engine
from discodance.training.trainer import make_env


# the engines here compile the programs test_runs.py trains: one worker runs both, once
pytestmark = pytest.mark.xdist_group("trained-run")


def engine_for(method="disco-dance", env="maze/bottleneck", **overrides):
    """The engine of the tiny configuration with 2 seeds: the programs test_runs.py trains too,
    so that a worker finds them in the session's compilation cache."""
    from conftest import TINY
    cfg = resolve(env, method, {**TINY, "seeds": 2, **overrides})
    return make_engine(cfg, make_env(cfg)), cfg


def started(engine):
    seeds = engine.pieces.cfg.seeds
    keys = jnp.stack([jax.random.PRNGKey(i) for i in range(seeds)])
    return engine.warmup(engine.init(keys, jnp.full((seeds,), engine.pieces.cfg.steps, jnp.int32)))


BOTH = jnp.array([True, True])
KEYS = jnp.stack([jax.random.PRNGKey(3), jax.random.PRNGKey(4)])


@pytest.mark.slow
def test_growth_does_not_recompile_and_new_skills_start_as_the_guide():
    engine, cfg = engine_for()
    state = started(engine)
    state, m = engine.chunk(state)
    assert int(m["n_skills"][0]) == 4
    before = int(state.env_steps[0])
    n_active = int(state.skills.n_active[0])
    state, info = engine.grow(state, BOTH, KEYS)
    guide = int(info["guide"][0])
    # the guide search is paid for: n skills x M rollouts x (T + R) steps (Appendix D.3)
    assert int(state.env_steps[0]) - before == n_active * cfg.guide.walk_repeats * (50 + 10) == int(info["search_steps"][0])
    assert int(state.skills.n_active[0]) == 6 and bool(state.skills.has_guide[0])
    # new skills 4 and 5 act exactly as the guide right after the growth
    from discodance.agents import networks as nets
    actor = jax.tree.map(lambda x: x[0], state.agent.actor)
    obs = jax.random.uniform(jax.random.PRNGKey(0), (8, 2)) * 9
    for z in (4, 5):
        np.testing.assert_array_equal(nets.actor_apply(actor, obs, jnp.full(8, z))[0],
                                      nets.actor_apply(actor, obs, jnp.full(8, guide))[0])
    state, m = engine.chunk(state)
    assert int(m["n_skills"][0]) == 6
    assert engine.chunk._cache_size() == 1  # the grown skill set reused the compiled chunk
    assert float(m["guided_share"][0]) > 0  # apprentices are guided once a guide exists


@pytest.mark.slow
def test_a_seed_past_its_budget_is_frozen():
    engine, cfg = engine_for()
    state = started(engine)
    state = state._replace(env_steps=state.env_steps.at[0].set(cfg.steps))
    before = jax.tree.map(np.asarray, state.agent.actor)
    replay_size = np.asarray(state.replay.size)
    state, _ = engine.chunk(state)
    after = jax.tree.map(np.asarray, state.agent.actor)
    same = jax.tree.map(lambda a, b: bool((a[0] == b[0]).all()), before, after)
    moved = jax.tree.map(lambda a, b: bool((a[1] != b[1]).any()), before, after)
    assert all(jax.tree.leaves(same)) and any(jax.tree.leaves(moved))
    assert int(state.env_steps[0]) == cfg.steps
    assert int(state.replay.size[0]) == replay_size[0] and int(state.replay.size[1]) > replay_size[1]


@pytest.mark.slow
@pytest.mark.parametrize("stall_steps", [0, 1000])
def test_stalled_growth_after_a_guide(stall_steps):
    engine, cfg = engine_for(stall_steps=stall_steps)  # rho = 2, 4 skills
    state = started(engine)
    # 3 of 4 skills unconverged (not fewer than rho), a guide chosen, no growth for 5000 steps
    skills = state.skills._replace(accuracy_fifo=state.skills.accuracy_fifo.at[:, 0].set(0.9),
                                   has_guide=jnp.array([True, True]))  # (not BOTH: grow donates the state)
    state = state._replace(skills=skills, env_steps=jnp.array([5000, 5000], jnp.int32))
    need = bool(engine.needs_growth(state)[0])
    assert need == bool(stall_steps)
    if need:
        state, _ = engine.grow(state, BOTH, KEYS)
        assert int(state.skills.n_active[0]) == 6 and int(state.skills.threshold_raise[0]) == 2
        assert int(state.skills.last_growth[0]) == 5000


@pytest.mark.slow
def test_diayn_has_a_fixed_uniform_skill_set():
    paper = resolve("maze/bottleneck", "diayn")
    assert paper.skills == paper.max_skills == 70 and paper.steps == 5_000_000
    assert not paper.guide.reward and not paper.guide.grow and paper.priority == "uniform"
    assert resolve("maze/y", "diayn").skills == 50
    from conftest import RUN  # the diayn smoke run's settings (test_methods.py), whose programs it shares
    cfg = resolve("maze/y", "diayn", {**RUN, "skills": 4, "max_skills": 4})
    engine = make_engine(cfg, make_env(cfg))
    state = started(engine)
    state, m = engine.chunk(state)
    assert not bool(engine.needs_growth(state)[0])
    assert "r_guide" not in m and float(m["r_explore"][0]) == 0.0  # no exploration term


@pytest.mark.slow
def test_efficient_random_walk_queues_arrival_states_of_converged_skills():
    # epsilon tiny: every episode counts as converged and appends R = 10 random steps
    engine, cfg = engine_for(efficient_walk=True, epsilon=1e-6)
    state = started(engine)
    episodes_before = int(state.episodes[0])
    steps_before = int(state.env_steps[0])
    queued_before = int(state.guide.queue.valid[0].sum())  # the warm-up episodes qualified too
    state, _ = engine.chunk(state)
    episodes = int(state.episodes[0]) - episodes_before
    assert int(state.env_steps[0]) - steps_before == episodes * (50 + 10)
    assert int(state.guide.queue.valid[0].sum()) == min(queued_before + episodes * 10, cfg.guide.walk_queue)
    traced = []  # the guide search, counted where it is traced into a compiled program
    search_points = engine.pieces.guidance.search_points
    engine.pieces.guidance.search_points = lambda *args: traced.append(1) or search_points(*args)
    # growth takes the guide from the queue: no search steps, and no search compiled in
    state, info = engine.grow(state, BOTH, KEYS)
    assert int(info["search_steps"][0]) == 0 and not traced
    assert bool(state.guide.queue.valid[0][state.guide.queue.skill[0] == info["guide"][0]].any())
    # seed 1's queue emptied: it searches and pays for it, seed 0 still takes its queue's guide
    queue = state.guide.queue
    state = state._replace(guide=state.guide._replace(queue=queue._replace(valid=queue.valid.at[1].set(False))))
    n_active = np.asarray(state.skills.n_active)
    state, info = engine.grow(state, BOTH, KEYS)
    assert traced and int(info["search_steps"][0]) == 0
    assert int(info["search_steps"][1]) == n_active[1] * cfg.guide.walk_repeats * (50 + 10)


@pytest.mark.slow
@pytest.mark.parametrize("walk_fraction", [0.0, 0.2])
def test_guide_search_points(walk_fraction):
    """With R = 0 the candidates are the skills' terminal states (the 'w/o random walk' ablation)."""
    engine, cfg = engine_for(walk_fraction=walk_fraction)
    state = jax.tree.map(lambda x: x[0], started(engine))
    points, skill_of, valid = engine.pieces.guidance.search_points(state, jax.random.PRNGKey(0))
    per_rollout = max(int(round(walk_fraction * 50)), 1)
    assert points.shape == (cfg.max_skills * cfg.guide.walk_repeats * per_rollout, 2)
    assert int(valid.sum()) == 4 * cfg.guide.walk_repeats * per_rollout
    assert (np.asarray(skill_of)[np.asarray(valid)] < 4).all()
