"""``discodance bench``: training throughput against the machine's own matmul rate.

Measures, in one process: the fp32 GFLOP/s of a large matrix product (the machine's
reference rate), then the env steps per second of the paper-config training run at each
requested seed count, after compilation and with a guide in place (so the guide reward
is computed). The update's share of the matmul rate is its FLOP count (from XLA's cost
analysis) times the updates per second, over the reference rate. Where the time goes: the
update alone (a compiled scan of updates), the loop without updates (the warm-up's episodes:
random actions, stepping, replay writes), and a host simulator alone.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from discodance.presets import resolve
from discodance.training.engine import Engine
from discodance.training.trainer import build_engine, make_env


def matmul_gflops(n: int = 1024, seconds: float = 1.0) -> float:
    """fp32 GFLOP/s of an n x n matrix product, best of a few timed batches."""
    a = jax.random.normal(jax.random.PRNGKey(0), (n, n), jnp.float32)
    b = jax.random.normal(jax.random.PRNGKey(1), (n, n), jnp.float32) / n
    product = jax.jit(lambda x, y: x @ y)
    product(a, b).block_until_ready()
    t0 = time.perf_counter()
    product(a, b).block_until_ready()
    reps = max(3, int(seconds / 3 / max(time.perf_counter() - t0, 1e-6)))
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        c = a
        for _ in range(reps):
            c = product(a, b)
        c.block_until_ready()
        best = max(best, 2 * n**3 * reps / (time.perf_counter() - t0) / 1e9)
    return best


def update_flops(engine: Engine, state) -> float:
    """FLOPs of one update (discriminator, critic, actor) from XLA's cost analysis."""
    single = jax.tree.map(lambda x: x[0], state)
    fn = jax.jit(engine.learn)
    cost = fn.lower(single, jax.random.PRNGKey(0)).compile().cost_analysis()
    cost = cost[0] if isinstance(cost, list) else cost
    return float(cost["flops"])


def measure(env_name: str, method: str, seeds: int, chunks: int, overrides: dict | None = None) -> dict:
    """Env steps per second of training with ``seeds`` vmapped seeds, after compilation."""
    cfg = resolve(env_name, method, {**(overrides or {}), "seeds": seeds})
    env = make_env(cfg)
    engine = build_engine(cfg, env)
    keys = jnp.stack([jax.random.PRNGKey(i) for i in range(seeds)])
    state = engine.warmup(engine.init(keys, jnp.full((seeds,), cfg.steps, jnp.int32)))
    if cfg.guide.grow:  # put a guide in place so that the guide reward is part of the timed work
        state, _ = engine.grow(state, jnp.ones((seeds,), bool), keys)
    t0 = time.perf_counter()
    state, _ = engine.chunk(state)
    jax.block_until_ready(state)
    compile_s = time.perf_counter() - t0
    start = np.asarray(state.env_steps).copy()
    t0 = time.perf_counter()
    for _ in range(chunks):
        state, _ = engine.chunk(state)
    jax.block_until_ready(state)
    elapsed = time.perf_counter() - t0
    steps = float((np.asarray(state.env_steps) - start).mean())
    updates = steps / cfg.update_every
    loop_only, state = steps_without_updates(engine, state) if engine.warmup_episodes else (None, state)
    return {"seeds": seeds, "steps_per_s": steps / elapsed, "updates_per_s": updates / elapsed,
            "loop_steps_per_s": loop_only,
            "first_chunk_s": compile_s, "flops_per_update": update_flops(engine, state), "cfg": cfg,
            "update_s": update_seconds(engine, state, seeds),
            "sim_steps_per_s": simulator_steps_per_s(env, seeds) if not env.pure_jax else None}


def steps_without_updates(engine: Engine, state):
    """Env steps per second (per seed) of the training loop without its updates: the warm-up's
    episodes (uniform random actions, replay writes, the simulator and its host transfers);
    and the state after them (the warm-up takes its input's buffers)."""
    state = engine.warmup(state)  # compiled already; once more so the timed call is warm
    jax.block_until_ready(state)
    start = np.asarray(state.env_steps).copy()
    t0 = time.perf_counter()
    state = engine.warmup(state)
    jax.block_until_ready(state)
    return float((np.asarray(state.env_steps) - start).mean()) / (time.perf_counter() - t0), state


def update_seconds(engine: Engine, state, seeds: int, reps: int = 50) -> float:
    """Wall seconds of one update of every seed: ``reps`` updates in one compiled scan (no
    per-call dispatch), each seed batched as the engine batches it (one seed unbatched)."""
    keys = jnp.stack([jax.random.PRNGKey(i) for i in range(seeds)])
    learn = jax.vmap(engine.learn) if seeds > 1 else engine.learn
    if seeds == 1:
        state, keys = jax.tree.map(lambda x: x[0], state), keys[0]

    @jax.jit
    def many(state, keys):
        # each update starts from the last one's agent and objective, so none of its work is dead
        # code; the replay stays out of the carry (it is read, not written)
        def body(carry, i):
            k = jax.random.fold_in(keys, i) if seeds == 1 else jax.vmap(jax.random.fold_in, (0, None))(keys, i)
            return learn(state._replace(agent=carry[0], objective=carry[1]), k)[:2], None
        return jax.lax.scan(body, (state.agent, state.objective), jnp.arange(reps))[0]

    jax.block_until_ready(many(state, keys))
    t0 = time.perf_counter()
    jax.block_until_ready(many(state, keys))
    return (time.perf_counter() - t0) / reps


def simulator_steps_per_s(env, batch: int, steps: int = 200) -> float:
    """Env steps per second of a host simulator alone (step and observe), ``batch`` at a time."""
    sim, rng = env.sim, np.random.default_rng(0)
    states = sim.reset(np.arange(batch, dtype=np.uint32))
    actions = rng.uniform(-sim.action_range, sim.action_range, (steps, batch, sim.action_dim)).astype(np.float32)
    seeds = np.zeros(batch, np.uint32)
    t0 = time.perf_counter()
    for a in actions:
        states = sim.step(states, a, seeds)
        sim.observe(states)
    return steps * batch / (time.perf_counter() - t0)


def run(env_name: str = "maze/bottleneck", method: str = "disco-dance", seed_counts=(1, 10),
        chunks: int = 2, overrides: dict | None = None) -> list[dict]:
    peak = matmul_gflops()
    print(f"device: {jax.devices()[0].device_kind} ({jax.default_backend()}), fp32 matmul 1024^3: {peak:,.1f} GFLOP/s")
    results = []
    for seeds in seed_counts:
        r = measure(env_name, method, seeds, chunks if seeds == 1 else max(1, chunks // 2), overrides)
        achieved = r["flops_per_update"] * r["updates_per_s"] * seeds / 1e9
        r["gflops"], r["fraction"] = achieved, achieved / peak
        budget = r["cfg"].steps
        print(f"{method} {env_name}, {seeds} seed{'s' if seeds > 1 else ''}: "
              f"{r['steps_per_s']:,.0f} env steps/s per seed ({r['steps_per_s'] * seeds:,.0f} in all), "
              f"{r['updates_per_s']:,.0f} updates/s per seed; update {r['flops_per_update'] / 1e6:.1f} MFLOP, "
              f"{achieved:.1f} GFLOP/s = {100 * r['fraction']:.0f}% of the matmul rate; "
              f"paper budget {budget / 1e6:g}M steps: {budget / r['steps_per_s'] / 60:.0f} min")
        update_share = r["updates_per_s"] * r["update_s"]  # of the wall time, the updates' own
        line = f"  the update alone: {r['update_s'] * 1e3:.2f} ms per update of every seed, {100 * update_share:.0f}% of wall time"
        if r["loop_steps_per_s"]:
            line += (f"; the loop without updates: {r['loop_steps_per_s']:,.0f} env steps/s per seed, "
                     f"{100 * r['steps_per_s'] / r['loop_steps_per_s']:.0f}% of wall time")
        if r["sim_steps_per_s"] is not None:
            line += f"; the simulator alone: {r['sim_steps_per_s']:,.0f} env steps/s ({seeds} at a time)"
        print(line)
        results.append(r)
    if len(results) > 1:
        base = results[0]
        for r in results[1:]:
            ratio = r["steps_per_s"] * r["seeds"] / (base["steps_per_s"] * base["seeds"])
            print(f"throughput of {r['seeds']} vmapped seeds vs {base['seeds']}: {ratio:.2f}x")
    return results
