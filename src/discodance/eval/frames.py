"""Frames of a MuJoCo simulator's skills, rendered off-screen: what a DMC skill does, where no
maze shows it (docs/environments.md). Each skill is rolled out from a fresh reset with its
policy's mean action, on the host simulator itself (it keeps the full state a frame needs),
and a few evenly spaced steps are rendered with ``mujoco.Renderer`` (EGL where there is no
display; dm_control's environments ask for it)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from discodance.agents import sac
from discodance.core.extras import need

# the camera each domain is filmed with (its suite model's names)
CAMERAS = {"cheetah": "side", "quadruped": "x"}


def skill_frames(sim, actor, skills, steps: int, n_frames: int = 6, height: int = 72, width: int = 96,
                 seed: int = 0) -> np.ndarray:
    """(K, n_frames, height, width, 3) uint8: frames at ``n_frames`` evenly spaced steps of one
    rollout of each discrete skill in ``skills`` (K slot indices) of ``actor``, ``steps`` long."""
    mujoco = need("mujoco")

    skills = np.asarray(skills, np.int32)
    camera = CAMERAS.get(getattr(sim, "domain", ""), -1)
    renderer = mujoco.Renderer(sim.model, height, width)
    data = mujoco.MjData(sim.model)
    act = jax.jit(jax.vmap(lambda o, z: sac.act(actor, o, z, jax.random.PRNGKey(0), sim.action_range, True)))
    states = sim.reset(np.arange(len(skills), dtype=np.uint32) + seed)
    at = {int(t): i for i, t in enumerate(np.linspace(0, steps, n_frames).round())}
    frames = np.zeros((len(skills), n_frames, height, width, 3), np.uint8)
    for t in range(steps + 1):
        if t in at:
            kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
            size = mujoco.mj_stateSize(sim.model, kind)  # (a simulator may keep more after it: dmc.py)
            for k, state in enumerate(states):
                mujoco.mj_setState(sim.model, data, state[:size], kind)
                mujoco.mj_forward(sim.model, data)
                renderer.update_scene(data, camera=camera)
                frames[k, at[t]] = renderer.render()
        if t == steps:
            break
        actions = np.asarray(act(jnp.asarray(sim.observe(states)), jnp.asarray(skills)))
        states = sim.step(states, actions, np.zeros(len(skills), np.uint32))
    renderer.close()
    return frames
