"""UPSIDE's coverage when each execution is cut to the other methods' episode length.

An UPSIDE node is executed as its ancestors' directed parts and then its own directed and
diffusing parts: depth x T + H steps (T = H = 5 on the 2D mazes), longer than the maze's
episode length (30 on the 5x5 mazes, 50 on Bottleneck) once the tree is deeper than 5 or 9.
Every other method's skill is evaluated for one episode length. This recomputes coverage from
a run's ``rollouts.npz`` (its last evaluation) with every execution cut to its first
``episode_length`` steps, so that UPSIDE is measured with the others' horizon.

The rollouts hold each execution as: the start, ``max_depth`` ancestor slots of T steps (a
node with fewer ancestors stays put in the unused ones, which come after the used ones), then
the node's own T + H steps. A node's depth is read from that padding: the run of unchanged
positions before its own part, the shortest over its episodes, in whole slots. Where the run
directory still has its checkpoint, the depths are checked against the tree stored there.
The rollouts store positions as float16 (for drawing): on the 5x5 mazes the whole executions
give the run's own coverage exactly, on Bottleneck (coordinates up to 9.5) 1-2 buckets more
per seed, points at a wall rounding onto it; compare the two rows with each other.

    python scripts/upside_horizon.py RUN_DIR [RUN_DIR ...]

(A diagnostic of runs made before UPSIDE's evaluation horizon was a setting,
``upside.eval_horizon``: runs today are evaluated at the episode length as they train.)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from discodance import compat
from discodance.config import Config
from discodance.core.rundir import CHECKPOINT, CONFIG, ROLLOUTS
from discodance.eval.coverage import coverage, coverage_counts
from discodance.eval.summary import mean_std
from discodance.training.trainer import make_env


def padded_slots(node_positions: np.ndarray, T: int, own: int) -> int:
    """Unused ancestor slots of one node, from its episodes (E, steps, 2)."""
    ancestors = node_positions[:, 1:-own]  # the ancestor slots, after the start
    before = node_positions[:, :-own]
    still = np.all(ancestors == before[:, :-1], axis=-1)  # step j left the position unchanged
    # trailing run of unchanged steps per episode; a real step that happens not to move can
    # only lengthen it, so the shortest over the episodes, in whole slots, is the padding
    trailing = [len(s) - 1 - np.flatnonzero(~s)[-1] if (~s).any() else len(s) for s in still]
    return min(trailing) // T


def without_padding(node_positions: np.ndarray, T: int, own: int, max_depth: int):
    """One node's executions (E, 1 + depth*T + H, 2) with the unused ancestor slots removed,
    and its depth (ancestors + the node itself)."""
    p = node_positions.astype(np.float32)
    depth = max_depth - padded_slots(p, T, own) + 1
    used = 1 + (depth - 1) * T
    return np.concatenate([p[:, :used], p[:, -own:]], axis=1), depth


def held_after(executions: np.ndarray, horizon: int, length: int) -> np.ndarray:
    """Executions cut after ``horizon`` steps and held at their last position up to ``length``
    positions: a still agent adds no bucket, so coverage sees only the first ``horizon`` steps."""
    cut = executions[:, :horizon + 1]
    return np.pad(cut, ((0, 0), (0, length - cut.shape[1]), (0, 0)), mode="edge")


def stored_depths(run_dir: Path):
    """(depth, active) of every seed's tree from the run's checkpoint, or None without one."""
    checkpoint = run_dir / CHECKPOINT
    if not checkpoint.exists():
        return None
    z = np.load(checkpoint)
    return z[compat.stored_name(".method_state.depth", z.files)], z[".skills.active"]


def cut_executions(cfg: Config, run_dir: Path, rollouts, stored=None, where: str = "") -> dict:
    """Per seed: coverage of the whole executions, coverage and buckets with each execution cut
    to the episode length, and the longest execution; ``stored`` (``stored_depths``) checks the
    depths read from the padding. ``run_dir``: the run, whose environment (a drawn maze's copy
    of its map, its settings) the rollouts were made in."""
    env = make_env(cfg, run_dir)
    T, H, max_depth = cfg.own.T, cfg.own.H, cfg.own.max_depth
    own = T + H
    out = {"full": [], "cut": [], "cut_buckets": [], "longest": [], "reachable": 0}
    for seed in range(rollouts["positions"].shape[0]):
        positions, active = rollouts["positions"][seed], rollouts["active"][seed]
        nodes = [without_padding(positions[k], T, own, max_depth) for k in np.flatnonzero(active)]
        depths = np.array([depth for _, depth in nodes])
        if stored is not None:
            truth = stored[0][seed][stored[1][seed]]
            if not np.array_equal(np.sort(truth), np.sort(depths)):
                sys.exit(f"{where}, seed {seed}: depths read from the padding {sorted(depths)} differ from "
                         f"the checkpoint's {sorted(truth)}; these rollouts cannot be cut")
        length = positions.shape[-2]
        out["full"].append(coverage(env, positions[active].astype(np.float32)))
        visited, out["reachable"] = coverage_counts(
            env, np.stack([held_after(e, env.episode_length, length) for e, _ in nodes]))
        out["cut"].append(100.0 * visited / out["reachable"])
        out["cut_buckets"].append(visited)
        out["longest"].append(int(depths.max()) * T + H)
    return out


def main(run_dirs: list[str]) -> None:
    for run in map(Path, run_dirs):
        cfg = Config.from_dict(json.loads((run / CONFIG).read_text()))
        rollouts = np.load(run / ROLLOUTS)
        stored = stored_depths(run)
        result = cut_executions(cfg, run, rollouts, stored, str(run))
        length = make_env(cfg, run).episode_length
        print(f"{run}: {cfg.env}, episode length {length}")
        print(f"  longest execution per seed (steps): {result['longest']}")
        print(f"  coverage, whole executions:   {_fmt(result['full'])}   (the run's own: {_fmt(rollouts['coverage'])})")
        print(f"  coverage, cut to {length} steps: {_fmt(result['cut'])}")
        if stored is not None:
            print("  depths read from the padding match the checkpoint's tree")


def _fmt(values) -> str:
    mean, std = mean_std([float(v) for v in values])
    return f"{mean:.1f} ± {std:.1f} ({', '.join(f'{float(v):.1f}' for v in values)})"


if __name__ == "__main__":
    main(sys.argv[1:])
