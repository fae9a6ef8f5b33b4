"""The Continuous Control "Reacher" arm, ported from Unity ML-Agents 0.4 to MuJoCo.

A double-jointed arm hangs from a fixed shoulder and must move its hand into a
goal sphere that circles around it, and keep it there. One arm is
:class:`ReacherEnv` (the course's version 1); N arms stepped together are
:class:`ReacherVectorEnv` (version 2, 20 arms by default). Both are registered
with Gymnasium::

    import gymnasium as gym
    import reacher_env

    env = gym.make(reacher_env.ENV_ID)                       # one arm
    envs = gym.make_vec(reacher_env.ENV_ID, num_envs=20,
                        vectorization_mode="vector_entry_point")  # 20 arms

The code is split as in dm_control's reacher: :class:`ArmPhysics` holds the
MuJoCo model and answers geometry queries (where is the hand, what do the
sensors read); :class:`ReacherTask` holds the task (the goals, their random
draws, the reward, the time limit) for N arms; the two Gymnasium classes only
adapt that to the single-env and vector-env APIs, so arm i of a vector env is,
by construction, the same computation as a single env.

Beside it: :mod:`unity_env`, the course's Unity API on these arms (``from reacher_env import
UnityEnvironment`` imports it on first use); :mod:`relabel`, goal relabelling for the agent's replay
buffer; :mod:`controller`, a hand-written controller.

This module needs MuJoCo, Gymnasium and NumPy; it does not import torch.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
import sys
from collections.abc import Callable
from typing import Any, NamedTuple

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

ENV_ID = "DoubleJointedArm-v1"
"""Gymnasium id: ``gym.make(ENV_ID)`` for one arm, ``gym.make_vec(ENV_ID, ...)`` for N."""

# --- Facts of the original (Unity ML-Agents 0.4 Reacher) -------------------------
OBS_SIZE = 33
"""Numbers in one arm's observation."""
ACTION_SIZE = 4
"""Numbers in one arm's action."""
TORQUE_SCALE = 150.0
"""An action of 1 is a torque of 150 (Unity's ``AddTorque(150 * a)``)."""
TICK = 0.02
"""Physics timestep in seconds (Unity's fixed timestep)."""
GRAVITY = -9.81
"""Acceleration along the vertical axis, units/s^2 (Unity's default)."""
TICKS_PER_STEP = 4
"""Physics ticks per env step; the action is held for all of them."""
MAX_EPISODE_STEPS = 1000
"""Env steps per episode (Unity's maxStep of 4000 physics ticks)."""
REWARD_PER_TICK = 0.01
"""Reward for each physics tick in which the hand touches the goal."""
MAX_STEP_REWARD = REWARD_PER_TICK * TICKS_PER_STEP
"""The most one env step can pay: 0.04."""
MAX_EPISODE_REWARD = MAX_STEP_REWARD * MAX_EPISODE_STEPS
"""The most one episode can pay: 40."""
GOAL_SIZE = 5.0
"""The goal's diameter in Unity units (the course's ``goal_size``): its sphere's radius is 2.5."""
GOAL_SPEED = 1.0
"""The course's ``goal_speed``: each episode's goal turns ``GOAL_SPEED * U(-1, 1)`` degrees a tick."""
GOAL_ORBIT_RADIUS = 8.0
"""The goal's centre circles the shoulder's vertical axis at this radius."""
GOAL_HEIGHT = -1.0
"""The goal's circle lies this far above (negative: below) the shoulder."""
UNIT_SPHERE_RADIUS = 0.5
"""Radius of Unity's unit sphere; the goal sphere's radius is goal_size times this."""
HAND_RADIUS = 1.0
"""Radius of the hand sphere at the lower arm's tip."""
SEGMENT_LENGTH = 6.0
"""Length of each arm segment (a capsule, caps included)."""
SEGMENT_RADIUS = 0.5
"""Radius of each arm segment (Unity: 1 thick)."""
UPPER_ARM_CENTRE = 4.0
"""Depth of the upper arm's centre below the shoulder."""
ELBOW_DEPTH = 7.0
"""Depth of the elbow below the shoulder."""
LOWER_ARM_CENTRE = 10.0
"""Depth of the lower arm's centre below the shoulder."""
HAND_DEPTH = 13.0
"""Depth of the hand below the shoulder when the arm hangs straight down."""
REACH = HAND_DEPTH
"""The hand is never further than this from the shoulder."""

# --- Our choices for MuJoCo (see "Differences from the original") ----------------
JOINT_DAMPING = 20.0
"""Viscous damping at each hinge in the ``"damped"`` dynamics (torque per rad/s); bounds the arm's speed."""
JOINT_ARMATURE = 1.0
"""Rotor inertia added at each hinge in the ``"damped"`` dynamics; eases the integration of the light lower arm."""
MAX_JOINT_SPEED = 7.0
"""The speed bound, rad/s (Unity's ``maxAngularVelocity``): of each hinge (``"damped"``) or each body (``"unity"``)."""
ANGULAR_DRAG = 0.05
"""Unity's default ``Rigidbody.angularDrag``, 1/s: each tick, a body's angular velocity shrinks by ``drag * tick``."""
ARM_SPACING = 30.0
"""Distance between neighbouring shoulders when several arms share one model."""
GOAL_OFF_RGBA = (0.25, 0.45, 0.95, 0.45)
"""The goal's colour while the hand is outside it: translucent blue."""
GOAL_ON_RGBA = (0.2, 0.95, 0.3, 0.8)
"""The goal's colour on a frame where the hand touches it: bright green."""


@dataclasses.dataclass(frozen=True)
class Dynamics:
    """How the arm loses and bounds its speed, where its mass lies, how a tick steps it: an entry of :data:`DYNAMICS`.

    A Dynamics of other values is a probe between the entries.
    """

    joint_damping: float
    """Viscous damping at each hinge, torque per rad/s."""
    joint_armature: float
    """Rotor inertia added at each hinge."""
    angular_drag: float
    """Unity's ``angularDrag``, 1/s: each tick, every angular velocity times ``1 - drag * tick`` (``"euler"``:
    the hinge speeds after the tick; ``"physx"``: each segment's free angular velocity, before the joints)."""
    speed_bound: str
    """``"hinge"``: each hinge speed clamped to MAX_JOINT_SPEED; ``"body"``: each segment's world angular speed
    (``"physx"``: its free angular velocity, before the joints, as PhysX 3.4 clamps it)."""
    hand_in_mass: bool
    """The hand sphere shares the lower segment's mass of 1 with its capsule, by volume (Unity's collider mass)."""
    stepping: str = "euler"
    """How a tick advances the arm: ``"euler"``, MuJoCo's Euler step in joint space, then the drag and the speed
    bound on its result; ``"physx"``, PhysX 3.4's tick (:meth:`ArmPhysics.physx_velocities`): each segment's free
    velocity (gravity, torque, drag, the clamp), projected onto the joints, then the positions integrated."""

    def __post_init__(self) -> None:
        # PhysX's tick steps free bodies and then projects onto the joints: there are no hinges of its own to damp
        # or load, and its bound acts on bodies.
        if self.stepping == "physx" and (self.joint_damping or self.joint_armature or self.speed_bound != "body"):
            raise ValueError("PhysX's tick (stepping=physx) bounds bodies and has no hinge damping or armature: "
                             "it needs joint_damping=0, joint_armature=0 and speed_bound=body")


STEPPINGS = ("euler", "physx")
"""The values of :attr:`Dynamics.stepping`."""

DYNAMICS: dict[str, Dynamics] = {
    "damped": Dynamics(JOINT_DAMPING, JOINT_ARMATURE, 0.0, "hinge", False),
    "unity": Dynamics(0.0, 0.0, ANGULAR_DRAG, "body", True),
    "physx": Dynamics(0.0, 0.0, ANGULAR_DRAG, "body", True, "physx"),
}
"""The env's ``dynamics`` choices: ``"damped"`` (the default: damped hinges, chosen so that random play
scores as little as the original's), ``"unity"`` (the ML-Agents 0.4 prefab's: no joint damping, angular
drag 0.05, each body's angular speed at most 7 rad/s, the hand in the lower segment's mass, on MuJoCo's
Euler step) and ``"physx"`` (the same prefab stepped as PhysX 3.4 steps it: the drag and the bound of 7
act on each segment's free velocity before the joints make it consistent, so a torque along a tilted
segment's axis brakes its swing; see :meth:`ArmPhysics.physx_velocities`)."""
DEFAULT_DYNAMICS = "damped"
"""The envs' default ``dynamics``."""


def resolve_dynamics(dynamics: str | Dynamics) -> Dynamics:
    """The :class:`Dynamics` that an env's ``dynamics`` argument names: a key of :data:`DYNAMICS`, or a Dynamics.

    Raises:
        ValueError: neither.
    """
    if isinstance(dynamics, Dynamics):
        return dynamics
    if isinstance(dynamics, str) and dynamics in DYNAMICS:
        return DYNAMICS[dynamics]
    raise ValueError(f"dynamics must be one of {sorted(DYNAMICS)} or a Dynamics, got {dynamics!r}")


class ObsField(NamedTuple):
    """One block of the observation: its name, columns ``start:stop``, meaning and unit."""

    name: str
    start: int
    stop: int
    meaning: str
    unit: str


OBS_LAYOUT: tuple[ObsField, ...] = (
    ObsField("upper_arm_pos", 0, 3, "upper arm centre position x, y, z", "length"),
    ObsField("upper_arm_quat", 3, 7, "upper arm orientation quaternion w, x, y, z", "-"),
    ObsField("upper_arm_angvel", 7, 10, "upper arm angular velocity x, y, z", "rad/s"),
    ObsField("upper_arm_vel", 10, 13, "upper arm centre linear velocity x, y, z", "length/s"),
    ObsField("lower_arm_pos", 13, 16, "lower arm centre position x, y, z", "length"),
    ObsField("lower_arm_quat", 16, 20, "lower arm orientation quaternion w, x, y, z", "-"),
    ObsField("lower_arm_angvel", 20, 23, "lower arm angular velocity x, y, z", "rad/s"),
    ObsField("lower_arm_vel", 23, 26, "lower arm centre linear velocity x, y, z", "length/s"),
    ObsField("goal_pos", 26, 29, "goal centre position x, y, z", "length"),
    ObsField("hand_pos", 29, 32, "hand position x, y, z", "length"),
    ObsField("goal_speed", 32, 33, "goal speed (``goal_speed * u``)", "degrees/tick"),
)
"""The 33 observation columns, in order; ReacherEnv's docstring holds them as :func:`observation_table`."""
OBS = {f.name: slice(f.start, f.stop) for f in OBS_LAYOUT}
"""Each block's columns by name, e.g. ``obs[..., OBS["hand_pos"]]``."""

_SEGMENTS = ("upper_arm", "lower_arm")
_ARM_SENSOR_SIZE = OBS["goal_speed"].start  # everything before the goal speed comes from sensors


def touch_distance(goal_size: float = GOAL_SIZE) -> float:
    """The distance between the hand's and the goal's centres under which they touch, for a goal of ``goal_size``."""
    return goal_size * UNIT_SPHERE_RADIUS + HAND_RADIUS


def hand_mass_share(dynamics: Dynamics) -> float:
    """The share of the lower segment's unit mass in its hand: Unity gives a body's mass to its colliders by volume.

    With ``dynamics.hand_in_mass`` off (the damped arm) the hand weighs nothing.
    """
    if not dynamics.hand_in_mass:
        return 0.0
    capsule_volume = math.pi * SEGMENT_RADIUS**2 * (SEGMENT_LENGTH - 2 * SEGMENT_RADIUS) \
        + 4 / 3 * math.pi * SEGMENT_RADIUS**3
    hand_volume = 4 / 3 * math.pi * HAND_RADIUS**3
    return hand_volume / (capsule_volume + hand_volume)


def lower_arm_com_shift(dynamics: Dynamics) -> float:
    """How far the lower segment's centre of mass lies from its capsule's centre, toward the hand, in length units."""
    return hand_mass_share(dynamics) * (HAND_DEPTH - LOWER_ARM_CENTRE)


def build_mjcf(num_arms: int = 1, goal_size: float = GOAL_SIZE, gravity: float = GRAVITY,
               goal_lift: bool = False, dynamics: Dynamics = DYNAMICS[DEFAULT_DYNAMICS]) -> str:
    """Return the MJCF text of ``num_arms`` independent arms, each with its goal.

    Every body, joint, geom, site and sensor is named ``<part>_<i>`` for arm
    ``i``; the code looks them up by these names. No geom collides: the arms are
    independent, and the hand-goal touch is a ``distance`` sensor, as Unity's
    goal is a trigger that pushes nothing. There are no actuators: an action is
    an external world-frame torque on each segment (``MjData.xfrc_applied``), as
    Unity's ``Rigidbody.AddTorque`` is.

    Each goal rides a frictionless turntable (a hinge about the shoulder's
    vertical axis): spun at a constant speed it advances its angle by the same
    amount every tick, as Unity's script does, with no Python in the loop.

    Args:
        num_arms: Number of arms, laid out on a line ``ARM_SPACING`` apart.
        goal_size: Goal diameter in Unity units; the sphere's radius is half of it.
        gravity: Acceleration along the world z axis (up), in units/s^2.
        goal_lift: Give each goal a vertical slide joint, for the optional wobble
            (without it, the goal's only joint is its turntable: a cheaper model).
        dynamics: The hinges' damping and armature, and whether the hand shares
            the lower segment's mass (the speed bound and drag act in
            :meth:`ArmPhysics.advance`).

    Returns:
        The model as an MJCF XML string.
    """
    half = SEGMENT_LENGTH / 2 - SEGMENT_RADIUS  # half-length of the capsule's cylinder
    lower_centre = LOWER_ARM_CENTRE - ELBOW_DEPTH  # below the elbow
    hand = HAND_DEPTH - ELBOW_DEPTH
    goal_radius = goal_size * UNIT_SPHERE_RADIUS
    hand_mass = hand_mass_share(dynamics)
    arms, goals, sensors, touches = [], [], [], []
    for i in range(num_arms):
        x = i * ARM_SPACING
        # Bodies of arm i come first and in this order (shoulder, upper, lower),
        # its four hinges are dofs 4i .. 4i+3: the goals' joints come after all arms.
        arms.append(f"""
    <body name="shoulder_{i}" pos="{x} 0 0">
      <geom name="shoulder_geom_{i}" type="sphere" size="0.6" material="pivot"/>
      <site name="shoulder_frame_{i}"/>
      <body name="upper_arm_{i}">
        <joint name="shoulder_x_{i}" axis="1 0 0"/>
        <joint name="shoulder_y_{i}" axis="0 1 0"/>
        <geom name="upper_arm_geom_{i}" type="capsule" size="{SEGMENT_RADIUS}" mass="1"
              fromto="0 0 {half - UPPER_ARM_CENTRE} 0 0 {-half - UPPER_ARM_CENTRE}" material="arm"/>
        <site name="upper_arm_centre_{i}" pos="0 0 {-UPPER_ARM_CENTRE}"/>
        <body name="lower_arm_{i}" pos="0 0 {-ELBOW_DEPTH}">
          <joint name="elbow_x_{i}" axis="1 0 0"/>
          <joint name="elbow_y_{i}" axis="0 1 0"/>
          <geom name="lower_arm_geom_{i}" type="capsule" size="{SEGMENT_RADIUS}" mass="{1 - hand_mass:.6g}"
                fromto="0 0 {half - lower_centre} 0 0 {-half - lower_centre}" material="arm"/>
          <site name="lower_arm_centre_{i}" pos="0 0 {-lower_centre}"/>
          <geom name="hand_geom_{i}" type="sphere" size="{HAND_RADIUS}" pos="0 0 {-hand}"
                mass="{hand_mass:.6g}" material="hand"/>
          <site name="hand_{i}" pos="0 0 {-hand}"/>
        </body>
      </body>
    </body>""")
        # The turntable turns about -z, so that angle theta puts the goal at
        # (8 sin theta, 8 cos theta): Unity's formula, with its z as our y. Gravity
        # does no work on it; only the wobble's slide needs gravity compensation.
        goal = f"""
        <geom name="goal_geom_{i}" type="sphere" size="{goal_radius}" mass="1"
              rgba="{" ".join(map(str, GOAL_OFF_RGBA))}"/>
        <site name="goal_centre_{i}"/>"""
        if goal_lift:
            goal = f"""
        <joint name="goal_lift_{i}" type="slide" axis="0 0 1" damping="0" armature="0"/>{goal}"""
        goals.append(f"""
    <body name="goal_turntable_{i}" pos="{x} 0 0">
      <joint name="goal_angle_{i}" axis="0 0 -1" damping="0" armature="0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="goal_{i}" pos="0 {GOAL_ORBIT_RADIUS} {GOAL_HEIGHT}" gravcomp="{int(goal_lift)}">{goal}
      </body>
    </body>""")
        ref = f'reftype="site" refname="shoulder_frame_{i}"'
        for seg in _SEGMENTS:
            site = f"{seg}_centre_{i}"
            sensors.append(f"""
    <framepos name="{seg}_pos_{i}" objtype="site" objname="{site}" {ref}/>
    <framequat name="{seg}_quat_{i}" objtype="site" objname="{site}" {ref}/>
    <frameangvel name="{seg}_angvel_{i}" objtype="site" objname="{site}" {ref}/>
    <framelinvel name="{seg}_linvel_{i}" objtype="site" objname="{site}" {ref}/>""")
        sensors.append(f"""
    <framepos name="goal_pos_{i}" objtype="site" objname="goal_centre_{i}" {ref}/>
    <framepos name="hand_pos_{i}" objtype="site" objname="hand_{i}" {ref}/>""")
        touches.append(f"""
    <distance name="touch_gap_{i}" geom1="hand_geom_{i}" geom2="goal_geom_{i}" cutoff="{4 * REACH}"/>""")
    # The camera looks down at 40 degrees on a point 3 below the shoulders, from a
    # distance that just frames one arm's reach and its goal's circle (or the row of arms).
    centre = (num_arms - 1) * ARM_SPACING / 2
    distance = 34.0 + 0.75 * (num_arms - 1) * ARM_SPACING
    cos40, sin40 = math.cos(math.radians(40)), math.sin(math.radians(40))
    cam_y, cam_z = -distance * cos40, -3.0 + distance * sin40
    return f"""<mujoco model="continuous_control_reacher_{num_arms}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TICK}" gravity="0 0 {gravity}" integrator="Euler">
    <flag contact="disable" constraint="disable"/>
  </option>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="0"/>
  </visual>
  <default>
    <joint type="hinge" damping="{dynamics.joint_damping:g}" armature="{dynamics.joint_armature:g}"/>
    <geom contype="0" conaffinity="0"/>
    <site size="0.1" rgba="0 0 0 0"/>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".25 .3 .35" rgb2=".2 .25 .3"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="pivot" rgba=".5 .5 .5 1"/>
    <material name="arm" rgba=".85 .6 .3 1"/>
    <material name="hand" rgba=".9 .9 .9 1"/>
  </asset>
  <worldbody>
    <light name="sun" pos="{centre} -10 60" dir="0 0.2 -1" directional="true"/>
    <geom name="floor" type="plane" pos="{centre} 0 {-HAND_DEPTH - 2}"
          size="{centre + 30} 30 0.1" material="floor"/>
    <camera name="overview" mode="fixed" pos="{centre} {cam_y:.4f} {cam_z:.4f}"
            xyaxes="1 0 0 0 {sin40:.6f} {cos40:.6f}"/>{"".join(arms)}{"".join(goals)}
  </worldbody>
  <sensor>{"".join(sensors)}{"".join(touches)}
  </sensor>
</mujoco>
"""


class ArmPhysics:
    """N arms in one MuJoCo model: the physics and its geometry queries, no task.

    Args:
        num_arms: Number of independent arms.
        goal_size: Goal diameter in Unity units (its sphere's radius is half of it).
        gravity: Acceleration along world z, in units/s^2 (negative pulls down).
        goal_lift: Give the goals a vertical slide, for :meth:`set_goal_lifts`.
        dynamics: The arm's damping, speed bound and mass (an entry of :data:`DYNAMICS`).

    Attributes:
        model: The compiled ``mujoco.MjModel``.
        data: Its ``mujoco.MjData``.
        dynamics: As given.
    """

    def __init__(self, num_arms: int, goal_size: float, gravity: float, goal_lift: bool = False,
                 dynamics: Dynamics = DYNAMICS[DEFAULT_DYNAMICS]) -> None:
        self.num_arms = n = num_arms
        self.dynamics = dynamics
        xml = build_mjcf(num_arms, goal_size, gravity, goal_lift, dynamics)
        self.model = m = mujoco.MjModel.from_xml_string(xml)
        self.data = d = mujoco.MjData(m)

        def ids(kind: mujoco.mjtObj, part: str) -> np.ndarray:
            return np.array([mujoco.mj_name2id(m, kind, f"{part}_{i}") for i in range(n)])

        def adr(ids_: np.ndarray, adr_of: np.ndarray, step: int) -> slice:
            """The slice that ``adr_of[ids_]`` spans, checked to be evenly spaced."""
            start = adr_of[ids_]
            assert np.array_equal(start, start[0] + step * np.arange(n)), "unexpected layout"
            return slice(int(start[0]), int(start[0]) + step * n)

        joint, sensor, site = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_SENSOR, mujoco.mjtObj.mjOBJ_SITE
        body = mujoco.mjtObj.mjOBJ_BODY
        # Views into MjData, found by name once, so that a step is a few array copies.
        self._arm_dofs = adr(ids(joint, "shoulder_x"), m.jnt_dofadr, 4)
        self._arm_qvel = d.qvel[self._arm_dofs]  # a view: the arms' hinge speeds
        self._arm_qpos = d.qpos[self._arm_dofs]  # a view: hinges have one qpos each, and the arms' come first
        assert np.shares_memory(self._arm_qpos, d.qpos) and m.jnt_qposadr[ids(joint, "shoulder_x")][0] == 0
        angle_qpos = m.jnt_qposadr[ids(joint, "goal_angle")]
        self._goal_angle = angle_qpos  # qpos index of each goal's turntable angle
        self._goal_angle_dof = m.jnt_dofadr[ids(joint, "goal_angle")]
        self._goal_lift = m.jnt_qposadr[ids(joint, "goal_lift")] if goal_lift else None
        obs = adr(ids(sensor, "upper_arm_pos"), m.sensor_adr, _ARM_SENSOR_SIZE)
        self._obs = d.sensordata[obs].reshape(n, _ARM_SENSOR_SIZE)
        self._gap = d.sensordata[adr(ids(sensor, "touch_gap"), m.sensor_adr, 1)]
        # Where each action entry goes: (N, 4) indices into the flat xfrc_applied
        # (6 numbers a body: force, then torque), to the torques about x and y of
        # the upper arm, then the lower arm. A fancy index beats a strided view here.
        self._xfrc = d.xfrc_applied.reshape(-1)
        assert np.shares_memory(self._xfrc, d.xfrc_applied)
        torque_rows = np.stack([ids(body, seg) for seg in _SEGMENTS], axis=1)  # (N, 2)
        self._torque_index = (6 * torque_rows[:, :, None] + np.array([3, 4])).reshape(n, 4)
        self._torque_index_list = self._torque_index.ravel().tolist()
        self._hand_site = ids(site, "hand")
        self._goal_site = ids(site, "goal_centre")
        self._segment_sites = (ids(site, "upper_arm_centre"), ids(site, "lower_arm_centre"))
        self._goal_geom = ids(mujoco.mjtObj.mjOBJ_GEOM, "goal_geom")
        # PhysX's tick (stepping "physx") reads each arm's two segments: (N, 2) body ids, their masses (N, 2)
        # and principal moments (N, 2, 3); it works in buffers made once.
        self._segment_bodies = torque_rows
        self._segment_list = torque_rows.ravel().tolist()
        self._segment_mass = m.body_mass[torque_rows]
        self._segment_inertia = m.body_inertia[torque_rows]
        self._momentum = np.zeros((1, m.nv))  # the free velocities' generalised momentum
        self._solved = np.zeros((1, m.nv))
        # The segments' velocities as PhysX's last solve left them, (N, 2, 6): angular, then linear at the
        # centre of mass; None after the state was written and evaluated (forward), when the hinge speeds give them.
        self._carried: np.ndarray | None = None
        self._renderer: MujocoRenderer | None = None

    def reset(self, goal_angles: np.ndarray, goal_speeds: np.ndarray) -> None:
        """Put every arm at rest, hanging straight down, and start the goals.

        Args:
            goal_angles: Each goal's starting angle, radians, (N,).
            goal_speeds: Each goal's angular speed, rad/s, (N,).
        """
        d = self.data
        # The arms' hinges come first, one qpos and one dof each: all 0 when hanging straight down.
        d.qpos[self._arm_dofs] = 0.0
        d.qvel[self._arm_dofs] = 0.0
        self._xfrc[self._torque_index] = 0.0
        d.qpos[self._goal_angle] = goal_angles
        d.qvel[self._goal_angle_dof] = goal_speeds
        if self._goal_lift is not None:
            d.qpos[self._goal_lift] = 0.0

    def set_actions(self, actions: np.ndarray) -> None:
        """Hold the torques ``TORQUE_SCALE * actions`` (N, 4), actions clipped to [-1, 1], until changed.

        Each is a world-frame torque about x or y on a segment's body (MuJoCo's
        ``xfrc_applied``): an external torque, like Unity's ``AddTorque``, not a
        joint motor.
        """
        if self.num_arms > 1:
            self._xfrc[self._torque_index] = actions.clip(-1.0, 1.0) * TORQUE_SCALE
            return
        # One arm: Python floats beat numpy calls here (see advance).
        for i, a in zip(self._torque_index_list, actions.ravel().tolist(), strict=True):
            self._xfrc[i] = TORQUE_SCALE * min(max(a, -1.0), 1.0)

    def goal_angles(self) -> np.ndarray:
        """Each goal's angle on its circle, radians, (N,)."""
        return self.data.qpos[self._goal_angle]

    def set_goal_lifts(self, lifts: np.ndarray) -> None:
        """Raise each goal by ``lifts`` (N,) above its circle's plane (needs ``goal_lift``)."""
        if self._goal_lift is None:
            raise RuntimeError("this model's goals cannot lift: build it with goal_lift=True")
        self.data.qpos[self._goal_lift] = lifts

    def advance(self, ticks: int, before_tick: Callable[[], None] | None = None) -> np.ndarray:
        """Run ``ticks`` ticks with the torques held; count, per arm, the ticks after which the hand touches its goal.

        The data is kept evaluated at the current state (positions, velocities
        and sensors: MuJoCo's ``mj_step1``) between calls, so a tick is the
        second half of ``mj_step`` (forces, accelerations, integration) at the
        old state, the speed bound, then the first half at the new state. This
        is ``mj_step`` exactly, with no extra ``mj_forward`` to bring the
        observation sensors up to date at the end. Whoever writes the state
        directly (as :meth:`reset` does) must call :meth:`forward` afterwards.

        With ``stepping`` ``"euler"``, the speeds are bounded after each tick
        (:meth:`bound_speeds`), where Unity's engine bounds them before the
        joints act. Without a bound, the velocity-product (Coriolis) forces that
        the integrator treats explicitly make the arm blow up under bang-bang
        torques at this tick.

        With ``stepping`` ``"physx"``, a tick is PhysX 3.4's instead: the new
        hinge speeds are :meth:`physx_velocities` at the old state, the
        positions (the goals' turntables too) are integrated with them
        (``mj_integratePos``), and no bound follows: PhysX clamps only before
        its solve. The segments' solved velocities are kept for the next tick,
        as PhysX keeps each body's.

        Args:
            ticks: Number of physics ticks.
            before_tick: Called after each tick, before its state is evaluated
                (to move the goals' wobble).

        Returns:
            (N,) int: the ticks after which each hand touched its goal.
        """
        m, d, gap = self.model, self.data, self._gap
        integrate, evaluate = mujoco.mj_step2, mujoco.mj_step1
        physx = self.dynamics.stepping == "physx"
        gaps = np.empty((ticks, self.num_arms))
        for k in range(ticks):
            if physx:
                self._arm_qvel[:] = self.physx_velocities().ravel()
                mujoco.mj_comVel(m, d)  # the solved velocities at this tick's start: PhysX keeps them
                self._carried = self._body_velocities()
                mujoco.mj_integratePos(m, d.qpos, d.qvel, TICK)
                d.time += TICK
            else:
                integrate(m, d)
                self.bound_speeds()
            if before_tick is not None:
                before_tick()
            evaluate(m, d)
            gaps[k] = gap
        return (gaps < 0.0).sum(axis=0)

    def segment_velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """Each segment's centre-of-mass velocity and angular velocity, as PhysX's tick starts from them.

        PhysX keeps each body's velocity from one tick to the next: what its last solve left, consistent
        with the joints as they stood at that tick's start. So these are the last tick's solved velocities;
        after :meth:`forward` (a reset, or a state written directly), the hinge speeds' at the evaluated state.

        Returns:
            Linear (length/s) and angular (rad/s) velocities, each (N, 2, 3): arm, segment, world axis.
        """
        both = self._carried if self._carried is not None else self._body_velocities()
        return both[..., 3:], both[..., :3]

    def _body_velocities(self) -> np.ndarray:
        """The segments' (angular, linear) velocities at their centres of mass, world axes, (N, 2, 6), from ``cvel``."""
        m, d = self.model, self.data
        out = np.empty((self.num_arms * 2, 6))
        for row, body in zip(out, self._segment_list, strict=True):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, row, 0)
        return out.reshape(self.num_arms, 2, 6)

    def physx_velocities(self) -> np.ndarray:
        """The hinge speeds that PhysX 3.4's tick gives from the evaluated state and the held torques.

        For each segment of mass ``m`` and world inertia ``I_w`` (its colliders', as Unity derives them, the
        hand's sphere in the lower segment's when ``hand_in_mass``), with velocity ``v`` at its centre of mass,
        angular velocity ``w`` (:meth:`segment_velocities`) and applied world torque ``tau``, PhysX first forms
        the free velocity (its ``bodyCoreComputeUnconstrainedVelocity``, before any joint acts)::

            v' = v + g dt,    w' = clamp_7((w + dt I_w^-1 tau) (1 - drag dt)),

        where ``clamp_7`` scales the whole vector down to norm MAX_JOINT_SPEED when it is longer. Then its
        joints' velocity solve makes the velocities consistent; converged, that is the projection of the free
        velocities onto the hinges' in the bodies' mass metric::

            qdot = M(q)^-1 sum_i J_i^T diag(m_i, I_w,i) (v'_i, w'_i),   M(q) = sum_i J_i^T diag(m_i, I_w,i) J_i,

        with ``J_i`` segment i's Jacobian at its centre of mass at this tick's start (``mj_applyFT`` forms the
        sum); ``M`` is the arm's joint-space mass matrix, with no armature on this dynamics (``mj_solveM``, on
        the factor that ``mj_step1`` made). A torque along a tilted segment's axis, which has little inertia
        (0.12 for the upper segment), spins it far past 7 rad/s in one tick: the clamp then shrinks its swing
        with its spin, and the projection removes the spin that the joint forbids. The projection never adds
        kinetic energy to the free velocities; projecting the last tick's velocities onto this tick's hinges is
        what carries the velocity-product (centripetal) terms, and it takes a share of about ``(w dt)^2`` of a
        swing's energy each tick (a straight arm swinging at 5 rad/s keeps 58% of its speed after 4 s, where
        the drag alone would leave 82%), as a velocity-level solve does.

        What still differs from PhysX: it runs 12 Gauss-Seidel iterations of its solve, not this exact
        projection, with a position bias that corrects the joints' drift (here the hinges cannot drift); and
        the lower segment and hand can strike the pivot there.

        Returns:
            The hinge speeds (N, 4), rad/s.
        """
        m, d, dyn, n = self.model, self.data, self.dynamics, self.num_arms
        v, w = self.segment_velocities()
        frame = d.ximat[self._segment_bodies].reshape(n, 2, 3, 3)  # principal axes in world axes (columns)
        frame_t = frame.swapaxes(-1, -2)
        moments = self._segment_inertia[..., None]  # (N, 2, 3, 1)
        torque = d.xfrc_applied[self._segment_bodies, 3:, None]  # (N, 2, 3, 1)
        accel = frame @ ((frame_t @ torque) / moments)  # I_w^-1 tau = R diag(1 / I) R^T tau
        w = (w + TICK * accel[..., 0]) * max(0.0, 1.0 - dyn.angular_drag * TICK)
        speed = np.sqrt((w * w).sum(axis=2, keepdims=True))
        w = w * (MAX_JOINT_SPEED / np.maximum(speed, MAX_JOINT_SPEED))
        force = self._segment_mass[:, :, None] * (v + TICK * m.opt.gravity)  # m v'
        spin = (frame @ (moments * (frame_t @ w[..., None])))[..., 0]  # I_w w'
        # sum_i J_i^T (m v', I_w w') at each centre of mass, then M^-1 of it (MuJoCo's factor, made by mj_step1)
        momentum, solved, point = self._momentum, self._solved, d.xipos
        momentum[:] = 0.0
        for body, f, t in zip(self._segment_list, force.reshape(-1, 3), spin.reshape(-1, 3), strict=True):
            mujoco.mj_applyFT(m, d, f, t, point[body], body, momentum[0])
        mujoco.mj_solveM(m, d, solved, momentum)
        return solved[0, self._arm_dofs].reshape(n, 4)

    def bound_speeds(self) -> None:
        """Apply the angular drag, then the speed bound, to the hinge speeds (after a tick's integration).

        With the ``"hinge"`` bound each hinge speed is clamped to +-MAX_JOINT_SPEED.
        With ``"body"`` (Unity's), each segment's world angular speed is: the
        upper segment's is the norm of its two shoulder speeds, so those are
        scaled down together; the lower segment's adds the elbow's to it, so the
        elbow's two speeds are scaled by the one factor in [0, 1] that brings
        the sum to the bound (the shoulder's share is already within it). The
        drag scales every angular velocity alike, so it scales every hinge speed.
        """
        dyn, v = self.dynamics, self._arm_qvel
        if dyn.angular_drag:
            v *= 1.0 - dyn.angular_drag * TICK
        if dyn.speed_bound == "hinge":
            v.clip(-MAX_JOINT_SPEED, MAX_JOINT_SPEED, out=v)
            return
        w = v.reshape(self.num_arms, 4)  # a view: shoulder x, shoulder y, elbow x, elbow y
        q = self._arm_qpos.reshape(self.num_arms, 4)
        upper = np.hypot(w[:, 0], w[:, 1])
        over = upper > MAX_JOINT_SPEED
        if over.any():
            w[over, :2] *= (MAX_JOINT_SPEED / upper[over])[:, None]
        # Both angular velocities in the upper segment's frame (x hinge, then y hinge, at each joint):
        # upper (w0 cos q1, w1, w0 sin q1); the elbow adds (w2, w3 cos q2, w3 sin q2).
        cos1, sin1, cos2, sin2 = np.cos(q[:, 1]), np.sin(q[:, 1]), np.cos(q[:, 2]), np.sin(q[:, 2])
        up = np.stack([w[:, 0] * cos1, w[:, 1], w[:, 0] * sin1], axis=1)
        rel = np.stack([w[:, 2], w[:, 3] * cos2, w[:, 3] * sin2], axis=1)
        lower2 = ((up + rel) ** 2).sum(axis=1)
        over = lower2 > MAX_JOINT_SPEED**2
        if over.any():
            # |up + s rel|^2 = bound^2: the root in [0, 1) (|up| <= bound, and s = 1 is over it).
            a, b = (rel[over] ** 2).sum(axis=1), (up[over] * rel[over]).sum(axis=1)
            c = (up[over] ** 2).sum(axis=1) - MAX_JOINT_SPEED**2
            w[over, 2:] *= ((-b + np.sqrt(b * b - a * c)) / a)[:, None]

    def forward(self) -> None:
        """Evaluate the model at the current state (positions, velocities, sensors).

        PhysX's tick then takes the segments' velocities from the hinge speeds (:meth:`segment_velocities`).
        """
        mujoco.mj_forward(self.model, self.data)
        self._carried = None

    def show(self, render_mode: str | None, height: int, width: int) -> np.ndarray | None:
        """What an env's ``render()`` returns: a frame for ``"rgb_array"``; for ``"human"``, the window updated.

        The frame is (height, width, 3) uint8; with ``"human"`` or None the result is None. Gymnasium's
        ``MujocoRenderer`` draws both, from the fixed overview camera.
        """
        if render_mode is None:
            return None
        if self._renderer is None or (self._renderer.height, self._renderer.width) != (height, width):
            self.close()
            # Gymnasium's renderer takes its OpenGL backend from MUJOCO_GL when it makes a context; unset, it tries
            # GLFW first, which fails without a display. So a Linux machine with no display renders through EGL,
            # headless, unless MUJOCO_GL says otherwise.
            if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
                os.environ.setdefault("MUJOCO_GL", "egl")
            camera = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, "overview")
            self._renderer = MujocoRenderer(
                self.model, self.data, width=width, height=height, camera_id=camera,
                default_cam_config={"type": mujoco.mjtCamera.mjCAMERA_FIXED, "fixedcamid": camera})
        self._colour_goals()
        return self._renderer.render(render_mode)

    def _colour_goals(self) -> None:
        """Each goal lit up while its hand touches it (Unity's ``goalOn`` sphere), dim otherwise."""
        self.model.geom_rgba[self._goal_geom] = np.where((self._gap < 0.0)[:, None], GOAL_ON_RGBA, GOAL_OFF_RGBA)

    def close(self) -> None:
        """Free the renderer and close its window, if either was made."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def arm_sensors(self) -> np.ndarray:
        """The sensors of every arm, (N, 32), a view into MjData.

        Per arm: upper arm centre position, quaternion (w, x, y, z), angular and
        linear velocity; the same for the lower arm; goal centre; hand position.
        All relative to the arm's shoulder, in world axes.
        """
        return self._obs


class ReacherTask:
    """The task for N arms: goals, their random draws, reward and time limit.

    Each arm draws from its own generator, so arm i given generator g behaves
    exactly like a single env whose generator is g.

    Args:
        num_arms: Number of arms.
        goal_size: Goal diameter (Unity units); the hand touches the goal when
            their centres are closer than ``goal_size * 0.5 + HAND_RADIUS``.
        goal_speed: Scale of the goal's angular speed, degrees per tick.
        deviation: Amplitude of the goal's vertical wobble (0 in the original).
        deviation_freq: Wobbles per revolution of the goal.
        gravity: Acceleration along world z, units/s^2.
        max_episode_steps: Env steps until the episode is truncated; None: never
            (a single env leaves its limit to Gymnasium's ``TimeLimit``).
        dynamics: A key of :data:`DYNAMICS` (``"damped"``, ``"unity"``, ``"physx"``), or a :class:`Dynamics`
            (a probe between them).
    """

    def __init__(
        self,
        num_arms: int,
        goal_size: float,
        goal_speed: float,
        deviation: float,
        deviation_freq: float,
        gravity: float,
        max_episode_steps: int | None,
        dynamics: str | Dynamics = DEFAULT_DYNAMICS,
    ) -> None:
        for name, value in (("goal_size", goal_size), ("goal_speed", goal_speed),
                            ("deviation", deviation), ("deviation_freq", deviation_freq)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if goal_size == 0:
            raise ValueError("goal_size must be > 0, got 0")
        if not (isinstance(gravity, (int, float)) and math.isfinite(gravity)):
            raise ValueError(f"gravity must be a finite number, got {gravity!r}")
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool)
                                              or not isinstance(max_episode_steps, int) or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps must be an integer >= 1, got {max_episode_steps!r}")
        self.dynamics = dynamics
        self.physics = ArmPhysics(num_arms, goal_size, gravity, deviation > 0, resolve_dynamics(dynamics))
        self.num_arms = num_arms
        self.goal_size = float(goal_size)
        self.goal_speed = float(goal_speed)
        self.deviation = float(deviation)
        self.deviation_freq = float(deviation_freq)
        self.max_episode_steps = max_episode_steps
        self.goal_step = np.zeros(num_arms)  # each goal's change of angle per tick, degrees
        self.elapsed = 0  # env steps this episode (all arms start together)

    def reset(self, rngs: list[np.random.Generator]) -> np.ndarray:
        """Start a new episode for every arm; return their observations (N, 33).

        All arms start together, and (the time limit being the only end) end together.

        Args:
            rngs: One generator per arm, in arm order.
        """
        if len(rngs) != self.num_arms:
            raise ValueError(f"need one generator per arm ({self.num_arms}), got {len(rngs)}")
        # Unity: goalDegree = Random.Range(0, 360) (an int); goalSpeed = Random.Range(-1f, 1f).
        degrees = np.array([float(rng.integers(0, 360)) for rng in rngs])
        self.goal_step[:] = self.goal_speed * np.array([rng.uniform(-1.0, 1.0) for rng in rngs])
        self.elapsed = 0
        self.physics.reset(np.radians(degrees), np.radians(self.goal_step) / TICK)
        if self.deviation:
            self._lift_goals()
        self.physics.forward()
        return self._observe()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """Advance every arm one env step (``TICKS_PER_STEP`` ticks, the action held).

        Args:
            actions: (N, 4), already checked to be finite; clipped to [-1, 1].

        Returns:
            observations (N, 33) float32, rewards (N,) float64, and whether the
            time limit (if the task has one) truncated the episode (of every arm).
        """
        self.physics.set_actions(actions)
        # Unity moves the goal, runs a physics tick, then tests the trigger. Here
        # the goal moves with the physics (its turntable), and the touch test of
        # each tick is a distance sensor.
        touching = self.physics.advance(TICKS_PER_STEP, self._lift_goals if self.deviation else None)
        rewards = REWARD_PER_TICK * touching
        self.elapsed += 1
        limit = self.max_episode_steps
        return self._observe(), rewards, limit is not None and self.elapsed >= limit

    def _lift_goals(self) -> None:
        """Later ML-Agents versions wobble the goal up and down as it goes round."""
        self.physics.set_goal_lifts(
                self.deviation * np.cos(self.deviation_freq * self.physics.goal_angles()))

    def _observe(self) -> np.ndarray:
        obs = np.empty((self.num_arms, OBS_SIZE), dtype=np.float32)
        obs[:, :_ARM_SENSOR_SIZE] = self.physics.arm_sensors()
        obs[:, _ARM_SENSOR_SIZE] = self.goal_step
        return obs


def _check_actions(actions: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``actions`` as a float64 array of ``shape``, or raise ValueError."""
    a = np.asarray(actions, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    # Fast path: a finite sum means every entry is finite (a Python sum of a
    # handful of floats is a third of the cost of a numpy one).
    if not math.isfinite(sum(a.ravel().tolist())):
        bad = ~np.isfinite(a)
        if not bad.any():
            return a  # the sum overflowed, the entries are fine
        where = [tuple(int(j) for j in ix) if a.ndim > 1 else int(ix[0]) for ix in np.argwhere(bad)]
        raise ValueError(f"action has NaN or infinite entries at {where}: {a[bad].tolist()}")
    return a


RENDER_MODES = ["human", "rgb_array"]


def _check_render(render_mode: str | None, width: int, height: int) -> None:
    if render_mode not in (None, *RENDER_MODES):
        raise ValueError(f"render_mode must be None, 'human' or 'rgb_array', got {render_mode!r}")
    if render_mode == "human" and sys.platform.startswith("linux") \
            and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RuntimeError("render_mode='human' opens a window, and this machine has no display (DISPLAY is "
                           "not set); use render_mode='rgb_array' for frames, e.g. a video")
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, int) or not 16 <= value <= 1280:
            raise ValueError(f"{name} must be an integer in [16, 1280], got {value!r}")


def observation_table() -> str:
    """:data:`OBS_LAYOUT` as a Markdown table: index, meaning, unit."""
    cols = [f"{f.start}" if f.stop - f.start == 1 else f"{f.start}-{f.stop - 1}" for f in OBS_LAYOUT]
    return "\n".join(["| index | meaning | unit |", "|---|---|---|",
                      *(f"| {c} | {f.meaning} | {f.unit} |" for c, f in zip(cols, OBS_LAYOUT, strict=True))])


@dataclasses.dataclass(frozen=True)
class ArmOptions:
    """The options both envs take, as keywords (``gym.make(ENV_ID, goal_speed=0)``); see ReacherEnv's Arguments."""

    goal_size: float = GOAL_SIZE
    """Goal diameter in Unity units."""
    goal_speed: float = GOAL_SPEED
    """Scale of the goal's angular speed, degrees per tick."""
    deviation: float = 0.0
    """Amplitude of the goal's vertical wobble (0 in the original)."""
    deviation_freq: float = 0.0
    """Wobbles per revolution of the goal."""
    gravity: float = GRAVITY
    """Acceleration along world z, units/s^2."""
    dynamics: str | Dynamics = DEFAULT_DYNAMICS
    """A key of :data:`DYNAMICS`, or a :class:`Dynamics` (a probe between them)."""
    render_mode: str | None = None
    """None, ``"rgb_array"`` or ``"human"``."""
    width: int = 480
    """Width of rendered frames, pixels."""
    height: int = 480
    """Height of rendered frames, pixels."""


RESET_OPTIONS = ("goal_speed", "goal_size")
"""What ``reset(options=...)`` may change, for this and later episodes: the build's reset parameters, which
``UnityEnvironment.reset(config=...)`` sets."""


class _ArmsEnv:
    """What the one-arm and the N-arm env share: the task of N arms built from :class:`ArmOptions`, and drawing."""

    def _build(self, num_arms: int, max_episode_steps: int | None, options: dict[str, Any]) -> None:
        unknown = sorted(set(options) - {f.name for f in dataclasses.fields(ArmOptions)})
        if unknown:
            raise TypeError(f"unknown option(s) {unknown}; the env takes "
                            f"{[f.name for f in dataclasses.fields(ArmOptions)]}")
        o = ArmOptions(**options)
        _check_render(o.render_mode, o.width, o.height)
        self.task = ReacherTask(num_arms, o.goal_size, o.goal_speed, o.deviation, o.deviation_freq, o.gravity,
                                max_episode_steps, o.dynamics)
        self.render_mode = o.render_mode
        self._render_size = (o.height, o.width)
        self._built = (num_arms, max_episode_steps, options)

    def _apply_reset_options(self, options: dict[str, Any] | None) -> None:
        """Change the goal's size or speed (:data:`RESET_OPTIONS`) from this reset on, as Unity's reset parameters did.

        Raises:
            ValueError: an option not in :data:`RESET_OPTIONS`, or a value that is not a number.
        """
        for key, value in (options or {}).items():
            if key not in RESET_OPTIONS:
                raise ValueError(f"{key!r} is not a reset option of this env; expected one of {list(RESET_OPTIONS)}")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"reset option {key!r} must be a number, got {value!r}")
        changed = {k: float(v) for k, v in (options or {}).items() if float(v) != getattr(self.task, k)}
        if changed:  # a new goal size is a new model: rebuild the task (the generators are the env's, kept)
            num_arms, max_episode_steps, built = self._built
            self.physics.close()
            self._build(num_arms, max_episode_steps, {**built, **changed})

    @property
    def physics(self) -> ArmPhysics:
        """The MuJoCo model and data behind this env."""
        return self.task.physics

    def render(self) -> np.ndarray | None:
        """An RGB frame (height, width, 3) uint8 with rgb_array; with human, the window is updated (None)."""
        return self.physics.show(self.render_mode, *self._render_size)

    def close(self, **kwargs: Any) -> None:
        """Free the renderer."""
        self.physics.close()


class ReacherEnv(_ArmsEnv, gym.Env):
    """One double-jointed arm that must keep its hand in a moving goal.

    ## Description
    A MuJoCo port of the Unity ML-Agents 0.4 "Reacher" used by the Continuous
    Control project (version 1: one arm). Two capsule segments, 6 long, 1 thick,
    mass 1, hang from a fixed shoulder; each swings about the two horizontal
    axes (no twist). A hand sphere sits at the tip, 13 below the shoulder. A
    goal sphere of radius 2.5 circles the shoulder's vertical axis at radius 8,
    1 below the shoulder, at a random speed. World axes: z up, lengths and
    masses in Unity's units, gravity -9.81, a 0.02 s tick, 4 ticks per step.

    ## Action Space
    ``Box(-1, 1, (4,), float32)``; values outside are clipped. Each is a
    world-frame torque of ``150 * a`` on a body (Unity's ``AddTorque``, not a
    joint motor; MuJoCo's ``xfrc_applied``):

    | index | meaning                               | unit           |
    |-------|---------------------------------------|----------------|
    | 0     | torque about world x on the upper arm | 150 N m per 1  |
    | 1     | torque about world y on the upper arm | 150 N m per 1  |
    | 2     | torque about world x on the lower arm | 150 N m per 1  |
    | 3     | torque about world y on the lower arm | 150 N m per 1  |

    ## Observation Space
    ``Box(-inf, inf, (33,), float32)``. Positions are relative to the shoulder,
    vectors in world axes:

    | index | meaning | unit |
    |---|---|---|
    | 0-2 | upper arm centre position x, y, z | length |
    | 3-6 | upper arm orientation quaternion w, x, y, z | - |
    | 7-9 | upper arm angular velocity x, y, z | rad/s |
    | 10-12 | upper arm centre linear velocity x, y, z | length/s |
    | 13-15 | lower arm centre position x, y, z | length |
    | 16-19 | lower arm orientation quaternion w, x, y, z | - |
    | 20-22 | lower arm angular velocity x, y, z | rad/s |
    | 23-25 | lower arm centre linear velocity x, y, z | length/s |
    | 26-28 | goal centre position x, y, z | length |
    | 29-31 | hand position x, y, z | length |
    | 32 | goal speed (``goal_speed * u``) | degrees/tick |

    ## Rewards
    0.01 for every physics tick after which the hand touches the goal, summed
    over the step's 4 ticks: a step pays 0, 0.01, 0.02, 0.03 or 0.04, and an
    episode at most 40. The course page says "+0.1 per step", but the build it
    shipped pays 0.01 per tick, which is why good scores top out near 40 and
    the "solved" bar is a mean of 30 over 100 consecutive episodes.

    ## Starting State
    The arm hangs straight down at rest. The goal's angle is a random whole
    degree in [0, 360) and ``u ~ U(-1, 1)``, both drawn from the env's seeded
    generator; nothing else is random.

    ## Episode End
    Never terminated (no failure state). Truncated after 1000 steps (80 s of
    simulated time) by the ``TimeLimit`` that ``gym.make`` adds.

    ## Arguments
    Invalid values raise ``ValueError``.

    - ``goal_size``: goal diameter in Unity units (5): the goal sphere's radius
      is ``goal_size * 0.5`` (2.5); the hand touches it when the centres are
      closer than that plus ``HAND_RADIUS`` (1).
    - ``goal_speed``: the goal's angle changes by ``goal_speed * u`` degrees each
      tick, ``u ~ U(-1, 1)`` drawn at reset (default 1).
    - ``deviation``: amplitude of a vertical wobble of the goal, as in later
      ML-Agents versions (default 0, the original's flat circle).
    - ``deviation_freq``: wobbles per revolution (default 0).
    - ``gravity``: acceleration along world z in units/s^2 (default -9.81).
    - ``dynamics``: ``"damped"`` (default: hinge damping 20, armature 1, each
      hinge's speed at most 7 rad/s), ``"unity"`` (the ML-Agents 0.4
      prefab's: no joint damping, angular drag 0.05, each segment's world
      angular speed at most 7 rad/s, the hand's sphere in the lower segment's
      mass) or ``"physx"`` (the same prefab on PhysX 3.4's tick: the drag and
      the bound act on each segment's free velocity, before the joints; see
      :meth:`ArmPhysics.physx_velocities`); see :data:`DYNAMICS`. A
      :class:`Dynamics` of your own is a probe between them.
    - ``render_mode``: None, ``"rgb_array"`` (frames from a camera that frames
      the arm and its goal's circle; headless through EGL) or ``"human"`` (a
      live window, MuJoCo's viewer; needs a display).
    - ``width``, ``height``: size of rendered frames in pixels (default 480).

    The episode length is not an argument of the env: ``gym.make`` wraps it in
    Gymnasium's ``TimeLimit``, 1000 steps unless ``max_episode_steps`` says
    otherwise (``gym.make(ENV_ID, max_episode_steps=1500)``). Built directly,
    ``ReacherEnv()`` never truncates, as Gymnasium's MuJoCo envs.

    ## Differences from the original
    | what | Unity ML-Agents 0.4 | here |
    |---|---|---|
    | axes | y up, left-handed | z up, right-handed; Unity (x, y, z) is our (x, z, y) |
    | torque axes | world X and Z | world x and y (the same two axes) |
    | quaternion order | x, y, z, w | w, x, y, z (MuJoCo's) |
    | observation 29-31 | the hand in the lower arm's frame: always (0, 1, 0) | the hand relative to the shoulder |
    | velocities observed | each body's centre of mass | each segment's centre (with the hand in its mass, the lower segment's centre of mass lies toward the hand) |
    | speed bound | angular drag 0.05, each body's angular speed at most 7 rad/s, both on its free velocity, before the joints act | hinge damping 20, armature 1, each hinge's speed at most 7 rad/s; `dynamics="unity"`: Unity's drag and bound, after the step; `dynamics="physx"`: as Unity |
    | the hand's mass | its sphere shares the lower segment's mass of 1 by volume | none; `dynamics="unity"` and `"physx"`: as Unity |
    | joints | PhysX joints with twist locked | two hinges per segment (x, then y) |
    | integrator | PhysX 3.4: free velocities (gravity, torque, drag, the clamp), then 12 Gauss-Seidel iterations of the joints' velocity solve with a position bias, then the poses integrated | MuJoCo's Euler (damping implicit) at the same 0.02 s tick; `dynamics="physx"`: PhysX's tick, its solve converged (the exact projection of the free velocities onto the hinges), the hinges integrated (they cannot drift) |
    | contact | the lower segment and hand can strike the pivot; neighbouring arms of the 20-arm build, 20 apart, can touch | none (the arms are 30 apart) |
    | goal motion | a script moves it every tick | it rides a frictionless turntable spun at the drawn speed |
    | goal wobble | none in 0.4 | optional `deviation` (later ML-Agents versions) |
    | goal on touch | a `goalOn` sphere shows | the goal turns green |

    By default, hinge damping 20 stands in for the drag and keeps the arm
    from swinging freely. Report.md measures random play, a hand-written
    controller and the original report's DDPG on each dynamics.
    """  # noqa: E501 (the tables' rows; a test holds them to observation_table() and unity_env's differences_table())

    metadata = {"render_modes": RENDER_MODES, "render_fps": int(1 / (TICK * TICKS_PER_STEP))}

    def __init__(self, **options: Any) -> None:
        # No limit of its own: gym.make's TimeLimit is the one mechanism, so two limits cannot disagree.
        self._build(1, None, options)
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZE,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), np.float32)
        self._started = False

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Hang the arm straight down, draw a new goal; return the observation (33,) and ``{}``.

        ``options`` may change the goal's size or speed for this and later episodes (:data:`RESET_OPTIONS`).
        """
        super().reset(seed=seed)
        self._apply_reset_options(options)
        obs = self.task.reset([self.np_random])
        self._started = True
        if self.render_mode == "human":
            self.render()
        return obs[0], {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Hold ``action`` (4,) for 4 ticks; return observation, reward, terminated, truncated, info."""
        if not self._started:
            raise RuntimeError("step() called before reset(): call env.reset() first")
        a = _check_actions(action, (ACTION_SIZE,))
        obs, rewards, truncated = self.task.step(a[None, :])
        if self.render_mode == "human":
            self.render()
        return obs[0], float(rewards[0]), False, truncated, {}


class ReacherVectorEnv(_ArmsEnv, VectorEnv):
    """N arms of :class:`ReacherEnv` in one MuJoCo model, stepped in one call.

    The course's version 2 has 20 arms. Each arm has its own goal and draws
    from its own generator: ``reset(seed=s)`` seeds arm i with ``s + i``, so arm
    i then behaves exactly like ``ReacherEnv`` reset with seed ``s + i``.
    Observations are (N, 33) float32, rewards (N,) float64. All arms start and
    end their episodes together (there is no early termination); on the step
    after a truncation, the arms reset and that step's actions are ignored
    (Gymnasium's next-step autoreset, declared in ``metadata``).

    Args:
        num_envs: Number of arms N (default 20), at least 1.
        max_episode_steps: Env steps until every arm is truncated (default 1000;
            ``gym.make_vec(..., max_episode_steps=...)`` passes it here, as a
            vector env has no ``TimeLimit`` wrapper).
        **options: :class:`ArmOptions`, as :class:`ReacherEnv`'s (see its Arguments).
    """

    metadata = {"render_modes": RENDER_MODES, "render_fps": ReacherEnv.metadata["render_fps"],
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 20, max_episode_steps: int = MAX_EPISODE_STEPS, **options: Any) -> None:
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self._build(self.num_envs, max_episode_steps, options)
        self.single_action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZE,), np.float32)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator] | None = None
        self._needs_reset = False

    def reset(self, *, seed: int | list[int] | None = None,
              options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Reset every arm; an int seed s seeds arm i with s + i. Returns observations (N, 33) and ``{}``.

        ``options`` may change the goals' size or speed for this and later episodes (:data:`RESET_OPTIONS`).
        """
        self._apply_reset_options(options)
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list must have {self.num_envs} entries, got {len(seeds)}")
        if self._rngs is None or seed is not None:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        obs = self.task.reset(self._rngs)
        self._needs_reset = False
        return obs, {}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Hold ``actions`` (N, 4) for 4 ticks; return observations, rewards, terminated, truncated, info."""
        if self._rngs is None:
            raise RuntimeError("step() called before reset(): call envs.reset() first")
        a = _check_actions(actions, (self.num_envs, ACTION_SIZE))
        no = np.zeros(self.num_envs, dtype=bool)
        if self._needs_reset:
            # Next-step autoreset: the step after a truncation resets and ignores
            # the actions. All arms start together and end only by the time
            # limit, so they always reset together.
            obs, _ = self.reset()
            return obs, np.zeros(self.num_envs), no, no.copy(), {}
        obs, rewards, truncated = self.task.step(a)
        self._needs_reset = truncated
        if self.render_mode == "human":
            self.render()
        return obs, rewards, no, np.full(self.num_envs, truncated), {}


# --- Names that live in other modules, handed out on first use (PEP 562) -------------------
_ELSEWHERE = {"UnityEnvironment": "unity_env", "BrainInfo": "unity_env", "BrainParameters": "unity_env",
              "UNITY_BRAIN_NAME": "unity_env", "goal_relabeller": "relabel", "jacobian_controller": "controller"}
"""Each name this module hands out from another, and that module. ``from reacher_env import UnityEnvironment`` is
the one line the course's code changes; ``reacher_env.goal_relabeller(env)`` and
``reacher_env.jacobian_controller(physics)`` are how the notebook and the course's users reach relabelling
(:mod:`relabel`) and the hand-written controller (:mod:`controller`)."""


def __getattr__(name: str) -> Any:
    """A name of :data:`_ELSEWHERE`, imported from its module when first asked for.

    Those modules import this one, so this one imports them only here, where no cycle can form.
    """
    if name in _ELSEWHERE:
        return getattr(importlib.import_module(_ELSEWHERE[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """This module's names, and those that :func:`__getattr__` hands out."""
    return sorted([*globals(), *_ELSEWHERE])


gym.register(
    id=ENV_ID,
    entry_point=ReacherEnv,
    vector_entry_point=ReacherVectorEnv,
    max_episode_steps=MAX_EPISODE_STEPS,
)
