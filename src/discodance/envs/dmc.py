"""DeepMind Control's cheetah and quadruped, ``dmc/<task>`` for the eight URLB tasks the paper
finetunes on (Section 4.3, Appendix E.2), stepped on the host (``envs/host.py``).

The models, resets and observations are dm_control's suite (``cheetah``, ``quadruped``), as URLB
loads them with state observations and action repeat 1: 1,000 steps per episode, actions in
[-1, 1] rescaled to the actuators' ranges. The cheetah's ground is 200 m long instead of 100
(URLB's model, by an edit of the suite's XML at load time; a plane collides everywhere, so only
rendering sees it). Pretraining uses a domain's physics and ignores the reward; ``reward``
gives each task's, the suite's three and URLB's five written here from URLB's task definitions:

    cheetah_run            clip(v / 10, 0, 1)         v: torso subtree linear velocity, x
    cheetah_run_backward   clip(-v / 10, 0, 1)
    cheetah_flip           clip(L / 5, 0, 1)          L: torso subtree angular momentum, y
    cheetah_flip_backward  clip(-L / 5, 0, 1)
    quadruped_stand        u                          u = (1 + zz) / 2, zz: torso z-axis, world z
    quadruped_walk         u clip(0.5 + v_x, 0, 1)    v_x: the torso's velocimeter, x
    quadruped_run          u clip(0.5 + v_x / 10, 0, 1)
    quadruped_jump         u clip(0.5 + h / 2, 0, 1)  h: centre-of-mass height

(each a ``dm_control.utils.rewards.tolerance`` with a linear sigmoid). The discriminator sees
the whole observation (the paper, Section 4.1); coverage is not defined for these domains.

The simulator state is MuJoCo's full physics state, then the values of the sensors MuJoCo
computes in its acceleration stage (the quadruped's accelerometer and toe force/torque sensors);
an env step is ``mujoco.rollout`` of the domain's substeps (cheetah 1 of 0.01 s, quadruped 4 of
0.005 s) from it. Those sensors are kept because dm_control's step ends with ``mj_step1``, which
recomputes the position and velocity sensors at the new state and leaves the acceleration ones
as the last substep computed them, before its integration: URLB's observation holds those
values, which a ``mj_forward`` at the new state would change (``observe`` puts them back).
"""

from __future__ import annotations

import os
import re

import numpy as np

from discodance.core.extras import need
from discodance.envs.host import HostSimulator

# Off-screen rendering (eval/frames.py) through EGL unless the user chose a backend: MuJoCo and
# dm_control fix theirs when first imported, and would otherwise look for a display.
os.environ.setdefault("MUJOCO_GL", "egl")

EPISODE_LENGTH = 1000
DOMAINS = {"cheetah": 1, "quadruped": 4}  # physics substeps per env step (control 0.01 s / 0.02 s)
TASKS = ("cheetah_run", "cheetah_run_backward", "cheetah_flip", "cheetah_flip_backward",
         "quadruped_stand", "quadruped_walk", "quadruped_run", "quadruped_jump")
CHEETAH_GROUND = 200.0


def _tolerance(x, lo, margin, value_at_margin):
    from dm_control.utils import rewards
    return rewards.tolerance(x, bounds=(lo, float("inf")), margin=margin, value_at_margin=value_at_margin,
                             sigmoid="linear")


def task_reward(task: str, physics) -> float:
    """The reward of ``task`` at the physics' current (forwarded) state."""
    named = physics.named.data
    if task.startswith("cheetah"):
        if "run" in task:
            v = named.sensordata["torso_subtreelinvel"][0]
            return float(_tolerance(-v if task.endswith("backward") else v, 10, 10, 0))
        angmom = named.subtree_angmom["torso"][1]
        return float(_tolerance(-angmom if task.endswith("backward") else angmom, 5, 5, 0))
    upright = float(_tolerance(named.xmat["torso", "zz"], 1, 2, 0))
    if task == "quadruped_stand":
        return upright
    if task == "quadruped_jump":
        return upright * float(_tolerance(named.sensordata["center_of_mass"][2], 1, 1, 0.5))
    speed = 0.5 if task == "quadruped_walk" else 5.0
    return upright * float(_tolerance(named.sensordata["velocimeter"][0], speed, speed, 0.5))


def _physics_and_task(domain: str):
    from dm_control.suite import cheetah, common, quadruped
    if domain == "cheetah":
        xml = cheetah.get_model_and_assets()[0]
        if isinstance(xml, bytes):
            xml = xml.decode()
        # the ground's half-length: 100 in the suite, 200 in URLB's model
        xml, n = re.subn(r'(<geom name="ground"[^>]*size=")100 ', rf'\g<1>{CHEETAH_GROUND:g} ', xml)
        assert n == 1, "the suite's cheetah.xml changed: its ground geom was not found"
        return cheetah.Physics.from_xml_string(xml, common.ASSETS), cheetah.Cheetah(random=0)
    xml = quadruped.make_model(floor_size=quadruped._DEFAULT_TIME_LIMIT * quadruped._WALK_SPEED)
    return quadruped.Physics.from_xml_string(xml, common.ASSETS), quadruped.Move(quadruped._WALK_SPEED, random=0)


class DmcSim(HostSimulator):
    """A ``HostSimulator`` (envs/host.py) of one DMC task's domain."""

    def __init__(self, task: str, name: str, episode_length: int | None = None, rewarded: bool = False):
        mujoco = need("mujoco")
        need("dm_control")
        from mujoco import rollout

        self.task, self.name = task, name
        self.rewarded = rewarded  # finetuning: each step rewarded by ``task`` (pretraining ignores it)
        self.domain = task.partition("_")[0]
        self.physics, self._task = _physics_and_task(self.domain)
        self.model, self.data = self.physics.model.ptr, self.physics.data.ptr
        self._mujoco, self._rollout = mujoco, rollout
        self._kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.physics_dim = mujoco.mj_stateSize(self.model, self._kind)
        # sensordata entries of the acceleration-stage sensors, kept after the physics state
        m = self.model
        self._late = np.array([m.sensor_adr[i] + k for i in range(m.nsensor)
                               if m.sensor_needstage[i] == mujoco.mjtStage.mjSTAGE_ACC
                               for k in range(m.sensor_dim[i])], np.int64)
        self.state_dim = self.physics_dim + len(self._late)
        self.substeps = DOMAINS[self.domain]
        self.episode_length = episode_length or EPISODE_LENGTH
        self.action_dim, self.action_range = self.model.nu, 1.0
        self._lo, self._hi = self.model.actuator_ctrlrange.T.copy()
        self.obs_dim = int(self._observation().shape[0])
        self.extent = None  # no plane to cover

    # ---- the HostSimulator calls
    def reset(self, seeds: np.ndarray) -> np.ndarray:
        states = np.empty((len(seeds), self.state_dim))
        for i, seed in enumerate(seeds):
            self._task._random = np.random.RandomState(int(seed))
            with self.physics.reset_context():  # (its exit forwards the physics, actuation off)
                self._task.initialize_episode(self.physics)
            self._mujoco.mj_getState(self.model, self.data, states[i, :self.physics_dim], self._kind)
            states[i, self.physics_dim:] = self.data.sensordata[self._late]
        return states

    def step(self, states: np.ndarray, actions: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        a = np.clip(np.asarray(actions, np.float64), -1.0, 1.0)
        control = (self._lo + (a + 1.0) / 2.0 * (self._hi - self._lo))[:, None, :]
        out, sensors = self._rollout.rollout(self.model, self.data,
                                             np.asarray(states, np.float64)[:, :self.physics_dim],
                                             np.repeat(control, self.substeps, axis=1), nstep=self.substeps)
        return np.concatenate([out[:, -1], sensors[:, -1][:, self._late]], axis=1)

    def observe(self, states: np.ndarray) -> np.ndarray:
        out = np.empty((len(states), self.obs_dim), np.float32)
        for i, state in enumerate(states):
            self._set(state)
            out[i] = self._observation()
        return out

    def reward(self, states: np.ndarray, task: str | None = None) -> np.ndarray:
        """(B,) the reward of ``task`` (default: this env's) at each state."""
        out = np.empty(len(states), np.float32)
        for i, state in enumerate(states):
            self._set(state)
            out[i] = task_reward(task or self.task, self.physics)
        return out

    def position(self, obs):
        return obs  # the discriminator sees the whole observation

    def coverage_buckets(self, bins: int):
        return None  # coverage is a maze metric

    # ---- helpers
    def _set(self, state: np.ndarray) -> None:
        """The physics at ``state`` as dm_control's step leaves it (the module's docstring)."""
        mj = self._mujoco
        state = np.asarray(state, np.float64)
        mj.mj_setState(self.model, self.data, state[:self.physics_dim], self._kind)
        mj.mj_forward(self.model, self.data)
        mj.mj_subtreeVel(self.model, self.data)
        self.data.sensordata[self._late] = state[self.physics_dim:]

    def _observation(self) -> np.ndarray:
        obs = self._task.get_observation(self.physics)
        return np.concatenate([np.asarray(v, np.float64).ravel() for v in obs.values()])
