"""Skill discovery on your own environment, through Gymnasium (docs/environments.md, "Your own
environment"). A point on a plane with a wall, registered with Gymnasium, then trained with
DIAYN and DISCO-DANCE from Python; the same runs from the command line:

    discodance train --env gym/own_env:PointWall-v0 --method diayn --set position=0,1 \
        --set coverage_range=-1,1,-1,1 --steps 20000 --out runs/pointwall-diayn

(run from this folder, or with it on PYTHONPATH, so that ``own_env`` can be imported).
"""

import gymnasium
import numpy as np
from gymnasium import spaces


class PointWall(gymnasium.Env):
    """A point in [-1, 1]^2 moved by its action (scaled by 0.1); a wall at x = 0 lets it pass
    only through |y| > 0.5. Observation: (x, y). No reward: skill discovery ignores it."""

    def __init__(self, speed: float = 0.1):
        self.observation_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.speed, self.p = speed, np.zeros(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.p = np.array([-0.5, 0.0]) + self.np_random.uniform(-0.05, 0.05, 2)
        return self.p.astype(np.float32), {}

    def step(self, action):
        new = np.clip(self.p + self.speed * np.clip(action, -1, 1), -1.0, 1.0)
        if np.sign(new[0]) != np.sign(self.p[0]) and abs(new[1]) <= 0.5:
            new[0] = self.p[0]  # the wall
        self.p = new
        return self.p.astype(np.float32), 0.0, False, False, {}


if "PointWall-v0" not in gymnasium.registry:
    gymnasium.register("PointWall-v0", entry_point=PointWall, max_episode_steps=50)


if __name__ == "__main__":
    import argparse

    from discodance.cli import main

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--out", default="runs/pointwall")
    args = parser.parse_args()
    for method in ("diayn", "disco-dance"):
        # ``gym/<module>:<id>`` imports the module that registers the id, in this process or a resumed one
        main(["train", "--env", "gym/own_env:PointWall-v0", "--method", method, "--steps", str(args.steps),
              "--out", f"{args.out}-{method}", "--set", "position=0,1", "--set", "coverage_range=-1,1,-1,1",
              "--set", "hidden_dim=128", "--set", "batch_size=128", "--set", "eval_every=10000",
              "--set", "skills=10", "--set", "max_skills=10" if method == "diayn" else "max_skills=30"])
