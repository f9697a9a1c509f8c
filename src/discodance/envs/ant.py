"""The paper's Ant mazes, ``ant/empty``, ``ant/u``, ``ant/pi``: the RIS / multiworld ant in small
walled mazes, simulated by MuJoCo on the host (``envs/host.py``). The geometry, the body, the
physics and the protocol are those of the RIS / multiworld models (docs/environments.md); the
MJCF is generated here from their wall boxes and body description (numbers only, no file copied).

* physics: RK4, timestep 0.03 s, frame_skip 5 (0.15 s per env step), gear 10 (Pi, Empty) or
  30 (U), a setting (``ant_gear``);
* observation (31): torso (x, y, z), an orientation code (cos, sin) of roll, pitch and yaw,
  the 8 hinge angles, the 14 velocities. We take MuJoCo's quaternion order (w, x, y, z), so the
  code is of the true roll, pitch and yaw (multiworld reads the quaternion as (x, y, z, w); its
  code is a smooth function of the orientation too, but of no named angles);
* reset: the initial pose with torso (x, y) uniform in the maze's start region, positions within
  0.75 m of a wall rejected, yaw one of 0, 90, 180, -90 degrees, zero velocities;
* 400 steps, no termination; the discriminator, the guide's kNN and coverage see torso (x, y);
* coverage: 10 x 10 buckets over the free area, every bucket counted (out of 100).

The simulator state is MuJoCo's full physics state (``mjSTATE_FULLPHYSICS``); each env step is
``mujoco.rollout`` of 5 substeps from it, a function of (state, action) only, so runs resume
bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from discodance.core.extras import need
from discodance.envs.host import HostSimulator

EPISODE_LENGTH = 400
FRAME_SKIP = 5
TIMESTEP = 0.03
WALL_MARGIN = 0.75      # reset rejects torso positions this close to a wall
YAWS = (0.0, 90.0, 180.0, -90.0)
# multiworld's initial pose: torso height, then the 8 hinges (hip, ankle) of legs 1-4
INIT_Z = 0.565
INIT_HINGES = (0.0, 1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0)


@dataclass(frozen=True)
class AntMazeSpec:
    """One maze: wall boxes ((cx, cy), (hx, hy)), each 1 m high above the floor, and whether it is
    an outer wall (contype 2) or an inner one (contype 3); the free area; the start region
    (x range, y range); the default gear."""

    name: str
    walls: tuple[tuple[tuple[float, float], tuple[float, float], bool], ...]
    free: tuple[tuple[float, float], tuple[float, float]]
    start: tuple[tuple[float, float], tuple[float, float]]
    gear: float


_PI_OUTER = (((0.0, 4.5), (4.0, 0.5), True), ((0.0, -4.5), (4.0, 0.5), True),
             ((4.5, 0.0), (0.5, 5.0), True), ((-4.5, 0.0), (0.5, 5.0), True))
_PI_START = ((-1.5, -1.25), (3.125, 3.875))

MAZES = {
    "u": AntMazeSpec(
        "u", (((0.0, 4.5), (3.5, 1.0), True), ((0.0, -4.5), (3.5, 1.0), True),
              ((4.5, 0.0), (1.0, 5.5), True), ((-4.5, 0.0), (1.0, 5.5), True),
              ((0.0, 1.125), (1.25, 2.375), False)),
        ((-3.5, 3.5), (-3.5, 3.5)), ((-2.5, -2.25), (2.5, 2.5)), 30.0),
    "pi": AntMazeSpec(
        "pi", _PI_OUTER + (((0.0, 1.0), (0.1, 3.0), False),
                           ((1.1875, 1.625), (1.0875, 0.1), False), ((-1.1875, 1.625), (1.0875, 0.1), False),
                           ((3.0, -1.125), (1.0, 0.1), False), ((-3.0, -1.125), (1.0, 0.1), False)),
        ((-4.0, 4.0), (-4.0, 4.0)), _PI_START, 10.0),
    # no public source has it: the Pi-maze's outer walls, its start and gear (antmazes.md 1.3)
    "empty": AntMazeSpec("empty", _PI_OUTER, ((-4.0, 4.0), (-4.0, 4.0)), _PI_START, 10.0),
}

# The goal-reaching task (antmazes.md section 6): the goal region farthest from the start, the
# start region reflected across x = 0; its centre is the distance field's source.
GOALS = {"u": (2.375, 2.5), "pi": (1.375, 3.5), "empty": (1.375, 3.5)}

# The four legs: the hip's direction from the torso and the ankle's hinge axis and range (degrees).
_LEGS = (((1, 1), (-1, 1, 0), (30, 70)),     # 1 front left
         ((-1, 1), (1, 1, 0), (-70, -30)),   # 2 front right
         ((-1, -1), (-1, 1, 0), (-70, -30)),  # 3 back
         ((1, -1), (1, 1, 0), (30, 70)))     # 4 right back
_ACTUATED = (4, 1, 2, 3)  # actuator order: hip_4, ankle_4, hip_1, ankle_1, ...


def _leg(i: int, direction, axis, ankle_range) -> str:
    dx, dy = 0.2 * direction[0], 0.2 * direction[1]
    ax = " ".join(str(a) for a in axis)
    return f"""
      <body name="leg_{i}" pos="0 0 0">
        <geom type="capsule" fromto="0 0 0 {dx} {dy} 0" size="0.08"/>
        <body pos="{dx} {dy} 0">
          <joint name="hip_{i}" type="hinge" axis="0 0 1" range="-30 30"/>
          <geom type="capsule" fromto="0 0 0 {dx} {dy} 0" size="0.08"/>
          <body pos="{dx} {dy} 0">
            <joint name="ankle_{i}" type="hinge" axis="{ax}" range="{ankle_range[0]} {ankle_range[1]}"/>
            <geom type="capsule" fromto="0 0 0 {2 * dx} {2 * dy} 0" size="0.08"/>
          </body>
        </body>
      </body>"""


def mjcf(spec: AntMazeSpec, gear: float) -> str:
    """The MJCF of the ant in ``spec``'s maze with actuator gear ``gear``."""
    walls = "".join(
        f'\n    <geom name="wall_{k}" type="box" pos="{cx} {cy} 0" size="{hx} {hy} 1" '
        f'contype="{2 if outer else 3}" conaffinity="3" rgba="0.6 0.6 0.6 1"/>'
        for k, ((cx, cy), (hx, hy), outer) in enumerate(spec.walls))
    legs = "".join(_leg(i + 1, *leg) for i, leg in enumerate(_LEGS))
    motors = "".join(f'\n    <motor joint="{part}_{i}" ctrlrange="-1 1" ctrllimited="true" gear="{gear}"/>'
                     for i in _ACTUATED for part in ("hip", "ankle"))
    return f"""<mujoco model="ant-{spec.name}">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option integrator="RK4" timestep="{TIMESTEP}"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom density="5.0" friction="1 0.5 0.5" margin="0.01" condim="3" contype="1" conaffinity="0"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 0" contype="1" conaffinity="1"/>{walls}
    <body name="torso" pos="0 0 {INIT_Z}">
      <freejoint name="root"/>
      <geom name="torso" type="sphere" size="0.25"/>{legs}
    </body>
  </worldbody>
  <actuator>{motors}
  </actuator>
</mujoco>
"""


def orientation_code(quat: np.ndarray) -> np.ndarray:
    """(..., 4) MuJoCo quaternions (w, x, y, z) -> (..., 6) (cos, sin) of roll, pitch, yaw."""
    w, x, y, z = np.moveaxis(np.asarray(quat, np.float64), -1, 0)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)], -1)


def near_wall(spec: AntMazeSpec, x: float, y: float, margin: float = WALL_MARGIN) -> bool:
    """Whether (x, y) lies inside a wall box grown by ``margin`` on every side."""
    return any(abs(x - cx) < hx + margin and abs(y - cy) < hy + margin for (cx, cy), (hx, hy), _ in spec.walls)


class AntMaze(HostSimulator):
    """A ``HostSimulator`` (envs/host.py): the ant in one of ``MAZES``, batched by ``mujoco.rollout``."""

    obs_dim = 31
    action_dim = 8
    action_range = 1.0

    def __init__(self, maze: str, name: str, episode_length: int | None = None, gear: float | None = None,
                 goal: bool = False):
        mujoco = need("mujoco")
        from mujoco import rollout

        self.spec = MAZES[maze]
        # the goal task: r = -d_geo(torso, goal) / max d_geo over the maze, in [-1, 0]
        self.rewarded = goal
        if goal:
            from discodance.envs.geodesic import distance_field
            self.goal = GOALS[maze]
            self.field = distance_field(self.spec.walls, self.spec.free, self.goal)
        self.name, self.episode_length = name, episode_length or EPISODE_LENGTH
        self.gear = gear or self.spec.gear
        self.extent = self.spec.free
        self.model = mujoco.MjModel.from_xml_string(mjcf(self.spec, self.gear))
        self.data = mujoco.MjData(self.model)
        self._mujoco, self._rollout = mujoco, rollout
        self._kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.state_dim = mujoco.mj_stateSize(self.model, self._kind)
        self.nq = self.model.nq
        # the state vector's layout: time, qpos, qvel, ... (mjSTATE_FULLPHYSICS's order)
        self._qpos = slice(1, 1 + self.nq)
        self._qvel = slice(1 + self.nq, 1 + self.nq + self.model.nv)
        self.walls = np.array([seg for (cx, cy), (hx, hy), _ in self.spec.walls
                               for seg in _box_edges(cx, cy, hx, hy)], np.float32)

    # ---- the HostSimulator calls
    def reset(self, seeds: np.ndarray) -> np.ndarray:
        return np.stack([self._start_state(np.random.default_rng(int(s))) for s in seeds])

    def step(self, states: np.ndarray, actions: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        control = np.clip(np.asarray(actions, np.float64), -1.0, 1.0)[:, None, :]
        out, _ = self._rollout.rollout(self.model, self.data, np.asarray(states, np.float64),
                                       np.repeat(control, FRAME_SKIP, axis=1), nstep=FRAME_SKIP)
        return out[:, -1]

    def observe(self, states: np.ndarray) -> np.ndarray:
        qpos, qvel = states[:, self._qpos], states[:, self._qvel]
        return np.concatenate([qpos[:, :3], orientation_code(qpos[:, 3:7]), qpos[:, 7:], qvel], -1).astype(np.float32)

    def position(self, obs):
        return obs[..., :2]

    def goal_distance(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) torso positions -> (...) obstacle-aware distances to the goal (m)."""
        return self.field.at(xy)

    def reward(self, states: np.ndarray) -> np.ndarray:
        """The goal task's reward at each state, normalised so the lowest is -1."""
        return (-self.goal_distance(states[:, self._qpos][:, :2]) / self.field.farthest).astype(np.float32)

    # ---- coverage and figures
    def coverage_buckets(self, bins: int) -> np.ndarray:
        """Every bucket of the free area counts (antmazes.md section 5: out of 100)."""
        return np.ones((bins, bins), bool)

    # ---- reset
    def _start_state(self, rng: np.random.Generator) -> np.ndarray:
        (x0, x1), (y0, y1) = self.spec.start
        for _ in range(10_000):
            x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
            if not near_wall(self.spec, x, y):
                break
        else:
            raise RuntimeError(f"ant/{self.spec.name}: no start position clear of the walls by {WALL_MARGIN} m")
        yaw = np.deg2rad(YAWS[rng.integers(len(YAWS))])
        mj = self._mujoco
        mj.mj_resetData(self.model, self.data)
        self.data.qpos[:] = np.concatenate([[x, y, INIT_Z, np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)], INIT_HINGES])
        self.data.qvel[:] = 0.0
        mj.mj_forward(self.model, self.data)
        state = np.empty(self.state_dim)
        mj.mj_getState(self.model, self.data, state, self._kind)
        return state


def _box_edges(cx, cy, hx, hy):
    corners = [(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)]
    return [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
