"""Frames and videos of skills, rendered off-screen: what a skill does where no maze shows it.

A MuJoCo simulator (the Ant mazes, DMC) renders through ``mujoco.Renderer`` (EGL where there is no
display, ``envs/dmc.py``); a Gymnasium environment through its own ``render()`` in
``rgb_array`` mode. Each skill is rolled out from a fresh reset with its policy's mean action, on
the host simulator itself (it keeps the full state a frame needs). ``skill_frames`` gives a few
evenly spaced frames per skill (the figure ``frames.png``), ``skill_video`` every step's frame,
the skills side by side, and ``write_video`` writes them as a GIF (or an MP4 where ffmpeg is).
"""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from discodance.agents import sac
from discodance.core.errors import ConfigError
from discodance.core.extras import need

# the camera each domain is filmed with (its suite model's names)
CAMERAS = {"cheetah": "side", "quadruped": "x"}


def _rendered_rollout(sim, actor, skills, steps: int, at, height: int, width: int, seed: int):
    """Yield (t, frames (K, height, width, 3)) at the steps in ``at`` of one policy-mean rollout of
    each discrete skill in ``skills`` on the MuJoCo simulator ``sim``."""
    mujoco = need("mujoco")
    skills = jnp.asarray(skills)  # (K,) slots, or (K, d) continuous skills
    camera = CAMERAS.get(sim.domain, -1)
    renderer = mujoco.Renderer(sim.model, height, width)
    data = mujoco.MjData(sim.model)
    kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(sim.model, kind)  # (a simulator may keep more after it: dmc.py)
    act = jax.jit(jax.vmap(lambda o, z: sac.act(actor, o, z, jax.random.PRNGKey(0), sim.action_range, True)))
    states = sim.reset(np.arange(len(skills), dtype=np.uint32) + seed)
    try:
        for t in range(steps + 1):
            if t in at:
                frames = np.zeros((len(skills), height, width, 3), np.uint8)
                for k, state in enumerate(states):
                    mujoco.mj_setState(sim.model, data, state[:size], kind)
                    mujoco.mj_forward(sim.model, data)
                    renderer.update_scene(data, camera=camera)
                    frames[k] = renderer.render()
                yield t, frames
            if t == steps:
                break
            actions = np.asarray(act(jnp.asarray(sim.observe(states)), jnp.asarray(skills)))
            states = sim.step(states, actions, np.zeros(len(skills), np.uint32))
    finally:
        renderer.close()


def skill_frames(sim, actor, skills, steps: int, n_frames: int = 6, height: int = 72, width: int = 96,
                 seed: int = 0) -> np.ndarray:
    """(K, n_frames, height, width, 3) uint8: frames at ``n_frames`` evenly spaced steps of one
    rollout of each discrete skill in ``skills`` (K slot indices) of ``actor``, ``steps`` long."""
    at = {int(t): i for i, t in enumerate(np.linspace(0, steps, n_frames).round())}
    frames = np.zeros((len(skills), n_frames, height, width, 3), np.uint8)
    for t, shot in _rendered_rollout(sim, actor, skills, steps, at, height, width, seed):
        frames[:, at[t]] = shot
    return frames


def tile(frames: np.ndarray, columns: int) -> np.ndarray:
    """(K, H, W, 3) -> one (rows H, columns W, 3) image, the skills in reading order (black where
    the last row is short)."""
    k, h, w, c = frames.shape
    rows = -(-k // columns)
    grid = np.zeros((rows * h, columns * w, c), np.uint8)
    for i in range(k):
        r, col = divmod(i, columns)
        grid[r * h:(r + 1) * h, col * w:(col + 1) * w] = frames[i]
    return grid


def skill_video(sim, actor, skills, steps: int, every: int = 2, height: int = 120, width: int = 160,
                seed: int = 0) -> np.ndarray:
    """(frames, H, W, 3): every ``every``-th step of each skill's rollout on a MuJoCo simulator, the
    skills side by side (up to 5 a row)."""
    at = set(range(0, steps + 1, max(1, every)))
    columns = min(len(skills), 5)
    return np.stack([tile(shot, columns) for _, shot in _rendered_rollout(sim, actor, skills, steps, at, height,
                                                                           width, seed)])


def gymnasium_video(env, act, skills, steps: int, every: int = 2, seed: int = 0) -> np.ndarray:
    """The same for a Gymnasium environment that renders arrays (``render_mode='rgb_array'``):
    ``act(obs, skill) -> action`` in the environment's action box; each skill's episode in turn,
    then side by side (a skill whose episode ended early holds its last frame)."""
    from discodance.envs.gym import flatten_obs
    videos = []
    for i, skill in enumerate(skills):
        obs, _ = env.reset(seed=seed + i)
        shots = [env.render()]
        for t in range(steps):
            obs, _, terminated, truncated, _ = env.step(act(flatten_obs(env.observation_space, obs, 1)[0], skill))
            if (t + 1) % max(1, every) == 0:
                shots.append(env.render())
            if terminated or truncated:
                break
        videos.append(shots)
    length = max(len(v) for v in videos)
    frames = np.stack([np.stack([np.asarray(v[min(t, len(v) - 1)]) for v in videos]) for t in range(length)])
    return np.stack([tile(f, min(len(skills), 5)) for f in frames])


def write_video(frames: np.ndarray, path: Path, fps: int = 20) -> Path:
    """Write (N, H, W, 3) frames as an animated GIF (Pillow, which matplotlib brings), or an MP4
    where an ffmpeg program is on the PATH (matplotlib's writer)."""
    path = Path(path)
    if path.suffix.lower() == ".gif":
        from PIL import Image
        images = [Image.fromarray(f) for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        return path
    if path.suffix.lower() == ".mp4":
        import matplotlib.animation as animation
        if not animation.FFMpegWriter.isAvailable():
            raise ConfigError(f"{path}: an MP4 needs the ffmpeg program, which is not on the PATH; write a .gif, or "
                              f"install ffmpeg")
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig = plt.figure(figsize=(frames.shape[2] / 100, frames.shape[1] / 100), dpi=100)
        ax = fig.add_axes([0, 0, 1, 1])
        ax.axis("off")
        image = ax.imshow(frames[0])
        writer = animation.FFMpegWriter(fps=fps)
        with writer.saving(fig, str(path), dpi=100):
            for f in frames:
                image.set_data(f)
                writer.grab_frame()
        plt.close(fig)
        return path
    raise ConfigError(f"{path}: a video is a .gif or an .mp4")
