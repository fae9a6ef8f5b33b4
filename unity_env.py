"""The course's Unity API on the MuJoCo arm: ``unityagents.UnityEnvironment``, speaking Unity's numbers.

The course's code drives the Unity ML-Agents 0.4 build through ``unityagents`` (brains, ``BrainInfo``,
``reset(train_mode=True)``, ``step(actions)``). :class:`UnityEnvironment` is a stand-in for it on the port's arm
(:class:`reacher_env.ReacherVectorEnv`, one model for all the agents), so the course's notebook runs with one import
changed (``from reacher_env import UnityEnvironment`` works too). Its observations are the 33 numbers the build
sent, in Unity's axes and layout, and its actions are the build's: a network trained on Unity loads and plays here
with its weights unmodified (``benchmarks/unity_policy.py`` measures one). The Gymnasium envs keep the port's own
observation (``reacher_env.OBS_LAYOUT``); two pure functions convert, :func:`unity_observation` and
:func:`port_actions`.

What the build sends (:data:`UNITY_OBS_LAYOUT`; lengths in Unity units, positions relative to the agent, which sits
at the pivot; the segments at rest hang rotated 180 degrees about x, so their local +y points down):

{table}

Actions: 4 numbers, clipped to [-1, 1], each times 150: torques about world X and Z on the upper segment (0, 1),
then on the lower segment (2, 3).

The map between the frames
--------------------------
The port builds the arm in MuJoCo's axes, z up. Its goal follows Unity's formula, ``(8 sin a, -1, 8 cos a)`` with
``a`` growing by the goal's speed each tick, with Unity's z as its y. So a position ``p`` in the port is
``u = S p`` in Unity, ``S = [[1, 0, 0], [0, 0, 1], [0, 1, 0]]``: Unity's (x, y, z) is the port's (x, z, y).
``det S = -1``: the map is a reflection, not a rotation.

Unity's numbers obey the usual right-handed formulas with y up (``Vector3.Cross``, ``Quaternion * Vector3``, and
PhysX's ``v = w x r`` and ``AddTorque`` are the standard component formulas, whatever handedness Unity's renderer
draws the scene with). For an orthogonal ``S``, ``S (a x b) = det(S) (S a x S b)``. So where the port's motion obeys
``v = w x r``, the same motion in Unity's numbers obeys ``S v = (-S w) x (S r)``: polar vectors (positions,
velocities) map by ``S``, and axial ones (angular velocities, torques) by ``-S``. A rotation ``R`` maps by
conjugation, ``S R S``: a turn by ``phi`` about ``n`` becomes a turn by ``-phi`` about ``S n``, so a quaternion
``(w, v)`` becomes ``(w, -S v)``. Per quantity:

- positions and velocities: ``u = S p``;
- angular velocities: ``w_u = -S w_p``;
- rotations: ``q_u = (w_p, -S v_p) * q_rest``, the rest rotation 180 degrees about x, ``q_rest = (x, y, z, w) =
  (1, 0, 0, cos 90°)``, with ``cos 90°`` in single precision, ``-4.37e-08``, as the build printed it;
- torques: ``tau_p = -S tau_u``. Unity's ``150 (a0, 0, a1)`` about (X, Y, Z) is the port's ``150 (-a0, -a1, 0)``
  about (x, y, z): the port's action is minus Unity's (:func:`port_actions`).

A proper rotation instead, e.g. ``u = (x, z, -y)``, keeps the axial quantities' signs but turns the goal's circle
the other way about the vertical: the goal it sends would travel against the sign of its speed (column 32), not as
Unity's script moves it. Negating the speed too makes a consistent map as well: it sends each of the port's episodes
as the mirror image of the one the reflection sends, an episode the build could as well have played, since the task
is mirror-symmetric. Between those two the port's construction decides, not physics: its goal is Unity's formula with
Unity's z as its y, and its goal's speed is the build's draw, sent as it is. Measured with a public DDPG actor trained
on Unity, 5 episodes of 20 arms, seed 0, on the ``damped`` and ``unity`` dynamics (``benchmarks/unity_policy.py
--map``): this map scores 37.0 and 29.9; without negating the axial quantities, 0.1 and 0.4; the proper rotation,
14.9 and 12.5; the proper rotation with the goal's speed negated (the mirror image), 36.7 and 27.9. So the actor
tells the consistent maps from the others, and plays the two consistent ones about alike.

Two of the 33 numbers are not the port's at all. Columns 29-31 are the hand's local position in the lower segment,
always (0, 1, 0) (the segment's scale is 3 along its axis; the hand sits 3 below its centre). And Unity's velocity
is its body's centre of mass's: the hand's sphere shares the lower segment's mass (by volume, as Unity gives a body's
mass to its colliders), so that centre lies :data:`UNITY_LOWER_COM_SHIFT` (1.45) below the capsule's centre, toward
the hand, on every dynamics (it is the build's geometry, not the port's). The port's sensor reads the capsule's
centre; the facade adds ``w x`` the lever (measured without it: 36.2 and 22.0).

This module needs MuJoCo, Gymnasium and NumPy (through :mod:`reacher_env`); it does not import torch.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

import reacher_env as R

UNITY_BRAIN_NAME = "ReacherBrain"
"""The one brain of the course's Reacher build, as ``env.brain_names[0]`` names it."""

UNITY_AXES = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
"""``S``: a port vector ``p`` is ``S @ p`` in Unity's axes, and back (``S`` is its own inverse). ``det S = -1``."""
UNITY_REST_QUAT = (1.0, 0.0, 0.0, float(np.cos(np.float32(math.pi / 2))))
"""A segment's world rotation at rest, x, y, z, w: 180 degrees about x, ``w`` the single-precision ``cos 90°``."""
UNITY_HAND_LOCAL = (0.0, 1.0, 0.0)
"""The hand's local position in the lower segment, which the build sends as columns 29-31."""
UNITY_LOWER_COM_SHIFT = R.lower_arm_com_shift(R.DYNAMICS["unity"])
"""How far the build's lower segment's centre of mass lies below its capsule's centre, toward the hand (1.45)."""

UNITY_OBS_LAYOUT: tuple[R.ObsField, ...] = (
    R.ObsField("upper_arm_pos", 0, 3, "upper segment's transform position x, y, z ((0, -4, 0) at rest)", "length"),
    R.ObsField("upper_arm_rot", 3, 7, "its world rotation, quaternion x, y, z, w ((1, 0, 0, ~0) at rest)", "-"),
    R.ObsField("upper_arm_angvel", 7, 10, "its world angular velocity x, y, z", "rad/s"),
    R.ObsField("upper_arm_vel", 10, 13, "its centre of mass's velocity x, y, z", "length/s"),
    R.ObsField("lower_arm_pos", 13, 16, "lower segment's transform position x, y, z ((0, -10, 0) at rest)", "length"),
    R.ObsField("lower_arm_rot", 16, 20, "its world rotation, quaternion x, y, z, w", "-"),
    R.ObsField("lower_arm_angvel", 20, 23, "its world angular velocity x, y, z", "rad/s"),
    R.ObsField("lower_arm_vel", 23, 26, f"its centre of mass's velocity x, y, z ({UNITY_LOWER_COM_SHIFT:.2f} below "
               "the capsule's centre)", "length/s"),
    R.ObsField("goal_pos", 26, 29, "goal's position x, y, z (radius 8 about y, height -1)", "length"),
    R.ObsField("hand_local", 29, 32, "the hand's local position in the lower segment: always (0, 1, 0)",
               "segment scale (3)"),
    R.ObsField("goal_speed", 32, 33, "goal's speed (``goal_speed * u``, its angle's change a tick)", "degrees/tick"),
)
"""The build's 33 observation columns, in order, in Unity's axes (y up)."""
UNITY_OBS = {f.name: slice(f.start, f.stop) for f in UNITY_OBS_LAYOUT}
"""Each block's columns by name, e.g. ``states[:, UNITY_OBS["goal_pos"]]``."""

_SEGMENT_BLOCKS = (("upper_arm_pos", "upper_arm_rot", "upper_arm_angvel", "upper_arm_vel"),
                   ("lower_arm_pos", "lower_arm_rot", "lower_arm_angvel", "lower_arm_vel"))
_PORT_SEGMENTS = ("upper_arm", "lower_arm")
_LOWER_LEVER = UNITY_LOWER_COM_SHIFT / (R.HAND_DEPTH - R.LOWER_ARM_CENTRE)  # the centre of mass, as a share of hand


UNITY_DIFFERENCES: tuple[tuple[str, str, str], ...] = (
    ("axes", "y up, left-handed", "z up, right-handed; Unity (x, y, z) is our (x, z, y)"),
    ("torque axes", "world X and Z", "world x and y (the same two axes)"),
    ("quaternion order", "x, y, z, w", "w, x, y, z (MuJoCo's)"),
    ("observation 29-31", "the hand in the lower arm's frame: always (0, 1, 0)", "the hand relative to the shoulder"),
    ("velocities observed", "each body's centre of mass", "each segment's centre (with the hand in its mass, "
     "the lower segment's centre of mass lies toward the hand)"),
    ("speed bound", f"angular drag {R.ANGULAR_DRAG:g}, each body's angular speed at most {R.MAX_JOINT_SPEED:g} rad/s, "
     "both on its free velocity, before the joints act",
     f"hinge damping {R.JOINT_DAMPING:g}, armature {R.JOINT_ARMATURE:g}, each hinge's speed at most "
     f"{R.MAX_JOINT_SPEED:g} rad/s; `dynamics=\"unity\"`: Unity's drag and bound, after the step; "
     "`dynamics=\"physx\"`: as Unity"),
    ("the hand's mass", "its sphere shares the lower segment's mass of 1 by volume",
     "none; `dynamics=\"unity\"` and `\"physx\"`: as Unity"),
    ("joints", "PhysX joints with twist locked", "two hinges per segment (x, then y)"),
    ("integrator", "PhysX 3.4: free velocities (gravity, torque, drag, the clamp), then 12 Gauss-Seidel iterations "
     "of the joints' velocity solve with a position bias, then the poses integrated",
     f"MuJoCo's Euler (damping implicit) at the same {R.TICK:g} s tick; `dynamics=\"physx\"`: PhysX's tick, "
     "its solve converged (the exact projection of the free velocities onto the hinges), the hinges integrated "
     "(they cannot drift)"),
    ("contact", "the lower segment and hand can strike the pivot; neighbouring arms of the 20-arm build, 20 apart, "
     "can touch", f"none (the arms are {R.ARM_SPACING:g} apart)"),
    ("goal motion", "a script moves it every tick", "it rides a frictionless turntable spun at the drawn speed"),
    ("goal wobble", "none in 0.4", "optional `deviation` (later ML-Agents versions)"),
    ("goal on touch", "a `goalOn` sphere shows", "the goal turns green"),
)
"""How this arm differs from the Unity one: (what, Unity ML-Agents 0.4, here). :func:`differences_table` renders it
for Report.md's appendix B; :class:`reacher_env.ReacherEnv`'s docstring holds that table."""


def differences_table() -> str:
    """:data:`UNITY_DIFFERENCES` as a Markdown table."""
    return "\n".join(["| what | Unity ML-Agents 0.4 | here |", "|---|---|---|",
                      *(f"| {what} | {unity} | {here} |" for what, unity, here in UNITY_DIFFERENCES)])


def unity_observation_table() -> str:
    """:data:`UNITY_OBS_LAYOUT` as a Markdown table: index, meaning, unit."""
    cols = [f"{f.start}" if f.stop - f.start == 1 else f"{f.start}-{f.stop - 1}" for f in UNITY_OBS_LAYOUT]
    return "\n".join(["| index | meaning (Unity's axes, y up) | unit |", "|---|---|---|",
                      *(f"| {c} | {f.meaning} | {f.unit} |" for c, f in zip(cols, UNITY_OBS_LAYOUT, strict=True))])


def _quat_mul_xyzw(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``a * b`` of quaternions stored x, y, z, w, row by row: (N, 4) each."""
    x1, y1, z1, w1 = a.T
    x2, y2, z2, w2 = b.T
    return np.stack([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
                     w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2], axis=-1)


def unity_observation(obs: Any) -> np.ndarray:
    """The 33 numbers the Unity build sends for the arm that the port's observation ``obs`` describes.

    A pure function of the port's observation (``reacher_env.OBS_LAYOUT``), by the map in this module's docstring:
    positions and velocities ``S p``, angular velocities ``-S w``, rotations ``(w, -S v) * q_rest`` sent as x, y, z,
    w, the lower segment's velocity moved to the build's centre of mass, the hand's constant local position.

    Args:
        obs: The port's observations, (N, 33) or (33,), as ``reacher_env``'s envs return them.

    Returns:
        float32 of ``obs``'s shape, columns as :data:`UNITY_OBS_LAYOUT`.

    Raises:
        ValueError: ``obs`` is not numbers of shape (N, 33) or (33,).
    """
    try:
        p = np.asarray(obs, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"obs must be numbers of shape (N, {R.OBS_SIZE}) or ({R.OBS_SIZE},), got {obs!r:.80}") from e
    if p.ndim not in (1, 2) or p.shape[-1] != R.OBS_SIZE:
        raise ValueError(f"obs must have shape (N, {R.OBS_SIZE}) or ({R.OBS_SIZE},), got shape {p.shape}")
    rows = p.reshape(-1, R.OBS_SIZE)
    out = np.empty_like(rows)
    rest = np.broadcast_to(UNITY_REST_QUAT, (len(rows), 4))
    for seg, (pos, rot, angvel, vel) in zip(_PORT_SEGMENTS, _SEGMENT_BLOCKS, strict=True):
        centre, quat = rows[:, R.OBS[f"{seg}_pos"]], rows[:, R.OBS[f"{seg}_quat"]]
        spin, speed = rows[:, R.OBS[f"{seg}_angvel"]], rows[:, R.OBS[f"{seg}_vel"]]
        if seg == "lower_arm":  # the build's centre of mass lies toward the hand, on the segment's axis
            speed = speed + np.cross(spin, _LOWER_LEVER * (rows[:, R.OBS["hand_pos"]] - centre))
        out[:, UNITY_OBS[pos]] = centre @ UNITY_AXES.T
        motion = np.concatenate([-quat[:, 1:] @ UNITY_AXES.T, quat[:, :1]], axis=1)  # (w, v) -> (-S v, w)
        out[:, UNITY_OBS[rot]] = _quat_mul_xyzw(motion, rest)
        out[:, UNITY_OBS[angvel]] = -spin @ UNITY_AXES.T
        out[:, UNITY_OBS[vel]] = speed @ UNITY_AXES.T
    out[:, UNITY_OBS["goal_pos"]] = rows[:, R.OBS["goal_pos"]] @ UNITY_AXES.T
    out[:, UNITY_OBS["hand_local"]] = UNITY_HAND_LOCAL
    out[:, UNITY_OBS["goal_speed"]] = rows[:, R.OBS["goal_speed"]]
    return out.reshape(p.shape).astype(np.float32)


def port_actions(unity_actions: Any) -> np.ndarray:
    """The port's actions for Unity's: torques about Unity's X and Z, upper segment then lower.

    A torque is axial: ``tau_p = -S tau_u``, so Unity's ``(a0, a1)`` about (X, Z) is ``(-a0, -a1)`` about the
    port's (x, y). Both clip to [-1, 1] alike, before or after.

    Args:
        unity_actions: (..., 4) numbers, as the build takes them.

    Returns:
        float64 of the same shape: the port's actions (``reacher_env``'s action table).

    Raises:
        ValueError: not numbers, or a last axis other than 4.
    """
    try:
        a = np.asarray(unity_actions, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"actions must be numbers of shape (..., {R.ACTION_SIZE}), got {unity_actions!r:.80}") from e
    if a.ndim == 0 or a.shape[-1] != R.ACTION_SIZE:
        raise ValueError(f"actions must have shape (..., {R.ACTION_SIZE}), got shape {a.shape}")
    return -a


@dataclasses.dataclass(frozen=True)
class BrainParameters:
    """What ``env.brains[name]`` tells of a brain, as ``unityagents`` 0.4 did (the course's names)."""

    brain_name: str = UNITY_BRAIN_NAME
    vector_observation_space_size: int = R.OBS_SIZE
    num_stacked_vector_observations: int = 1
    vector_action_space_size: int = R.ACTION_SIZE
    vector_action_descriptions: tuple[str, ...] = ("",) * R.ACTION_SIZE
    vector_action_space_type: str = "continuous"
    vector_observation_space_type: str = "continuous"
    number_visual_observations: int = 0
    camera_resolutions: tuple = ()

    def __str__(self) -> str:
        return (f"Unity brain name: {self.brain_name}\n"
                f"        Number of Visual Observations (per agent): {self.number_visual_observations}\n"
                f"        Vector Observation space type: {self.vector_observation_space_type}\n"
                f"        Vector Observation space size (per agent): {self.vector_observation_space_size}\n"
                f"        Number of stacked Vector Observation: {self.num_stacked_vector_observations}\n"
                f"        Vector Action space type: {self.vector_action_space_type}\n"
                f"        Vector Action space size (per agent): {self.vector_action_space_size}\n"
                f"        Vector Action descriptions: {', '.join(self.vector_action_descriptions)}")


@dataclasses.dataclass
class BrainInfo:
    """One brain's agents after a reset or step, as ``unityagents`` 0.4 gave them (N agents)."""

    vector_observations: np.ndarray
    """(N, 33) float32: each agent's observation, Unity's numbers (:data:`UNITY_OBS_LAYOUT`)."""
    rewards: list[float]
    """N floats: each agent's reward for the step (0 after a reset)."""
    local_done: list[bool]
    """N bools: True on the step that ends the episode (step 1000)."""
    max_reached: list[bool]
    """N bools: the episode ended at its step limit (the only way it ends here), as ``local_done``."""
    agents: list[int]
    """N ids, 0 .. N-1."""
    previous_vector_actions: np.ndarray
    """(N, 4) float64: the actions of the last step, as sent (Unity's; zeros after a reset)."""
    visual_observations: list = dataclasses.field(default_factory=list)
    """Always empty: the build has no cameras for its agents."""
    text_observations: list[str] = dataclasses.field(default_factory=list)
    """N empty strings."""


class UnityEnvironment:
    """The course's ``unityagents.UnityEnvironment``, on this MuJoCo arm: the course notebook runs unchanged.

    Replace ``from unityagents import UnityEnvironment`` by ``from reacher_env import UnityEnvironment`` (or
    ``from unity_env import UnityEnvironment``); the rest of the course's loop stays as it is::

        env = UnityEnvironment(file_name="Reacher.app", num_agents=20)
        brain_name = env.brain_names[0]
        env_info = env.reset(train_mode=True)[brain_name]
        states = env_info.vector_observations          # (20, 33), Unity's numbers
        while True:
            env_info = env.step(actions)[brain_name]   # actions (20, 4), Unity's torques
            ...
            if np.any(env_info.local_done):
                break

    Observations and actions are the build's (:func:`unity_observation`, :func:`port_actions`); rewards and dones
    are the port's. Agent i behaves as ``gym.make(reacher_env.ENV_ID)`` reset with seed ``seed + i`` (one model holds
    all the arms, as :class:`reacher_env.ReacherVectorEnv`); later episodes continue each agent's generator. As in
    Unity, stepping after an episode's end raises until ``reset()``.

    Args:
        file_name: The Unity build's path in the course's code: accepted and ignored.
        num_agents: Arms N: 1 (the course's version 1) or 20 (version 2), or any N >= 1.
        seed: Seed of the first reset (Unity's ``seed``).
        dynamics: A key of :data:`reacher_env.DYNAMICS`, or a :class:`reacher_env.Dynamics` (a probe between them).
        no_graphics: Accepted and ignored (nothing is drawn; render frames with :class:`reacher_env.ReacherEnv`).
        worker_id: Accepted and ignored (Unity's port offset; there is no port).
    """

    def __init__(self, file_name: str | None = None, *, num_agents: int = 1, seed: int = 0,
                 dynamics: str | R.Dynamics = R.DEFAULT_DYNAMICS, no_graphics: bool = True, worker_id: int = 0) -> None:
        if isinstance(num_agents, bool) or not isinstance(num_agents, int) or num_agents < 1:
            raise ValueError(f"num_agents must be an integer >= 1 (1 or 20 in the course), got {num_agents!r}")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise ValueError(f"seed must be an integer, got {seed!r}")
        R.resolve_dynamics(dynamics)  # a bad one fails here, before any model is built
        self.num_agents, self.dynamics, self._seed = num_agents, dynamics, seed
        self.reset_parameters = {"goal_speed": R.GOAL_SPEED, "goal_size": R.GOAL_SIZE}
        self.academy_name = "Academy"
        self._brain = BrainParameters()
        self._envs = R.ReacherVectorEnv(num_agents, dynamics=dynamics)
        self._reset_seed: int | None = seed  # the first reset seeds the agents; later ones continue them
        self._done: bool | None = None  # None: never reset; True: the episode ended, reset() first

    @property
    def brain_names(self) -> list[str]:
        """The one brain's name: ``["ReacherBrain"]``."""
        return [self._brain.brain_name]

    @property
    def external_brain_names(self) -> list[str]:
        """The brains Python acts for: the one brain."""
        return self.brain_names

    @property
    def brains(self) -> dict[str, BrainParameters]:
        """``{brain name: BrainParameters}``."""
        return {self._brain.brain_name: self._brain}

    @property
    def number_brains(self) -> int:
        """Brains in the build: one."""
        return 1

    @property
    def number_external_brains(self) -> int:
        """Brains that Python acts for: the one."""
        return 1

    @property
    def global_done(self) -> bool | None:
        """True once the episode has ended (step 1000), None before the first reset."""
        return self._done

    @property
    def physics(self) -> R.ArmPhysics:
        """The MuJoCo model and data behind the agents (the port's, for rendering or a hand-written policy)."""
        return self._envs.physics

    def reset(self, train_mode: bool = True, config: dict[str, float] | None = None,
              lesson: int | None = None) -> dict[str, BrainInfo]:
        """Start an episode for every agent; return ``{brain name: BrainInfo}``.

        Args:
            train_mode: Unity's fast, unrendered mode: accepted and ignored (this env is always fast).
            config: Reset parameters to change, ``goal_speed`` and ``goal_size``; they hold for later resets.
            lesson: Unity's curriculum lesson: accepted and ignored.

        Raises:
            ValueError: an unknown reset parameter (:data:`reacher_env.RESET_OPTIONS`), or a value that is not a
                number.
        """
        obs, _ = self._envs.reset(seed=self._reset_seed, options=config)  # checks config; the agents' draws go on
        self.reset_parameters.update({k: float(v) for k, v in (config or {}).items()})
        self._reset_seed, self._done = None, False
        n = self.num_agents
        return self._info(obs, np.zeros(n), np.zeros(n, dtype=bool), np.zeros((n, R.ACTION_SIZE)))

    def step(self, vector_action: Any = None, memory: Any = None, text_action: Any = None) -> dict[str, BrainInfo]:
        """Hold each agent's action (Unity's 4 torques in [-1, 1]) for one step; return ``{brain name: BrainInfo}``.

        Args:
            vector_action: (N, 4), a flat list of N * 4 numbers, (4,) for one agent, a
                ``{brain name: actions}`` dict of one of these, or None (all zeros, as Unity sent).
            memory: Unity's memories: accepted and ignored.
            text_action: Unity's text actions: accepted and ignored.

        Raises:
            ValueError: actions of another size or shape, not numbers, or NaN or infinite.
            RuntimeError: ``step()`` before ``reset()``, or after the episode ended.
        """
        if self._done is None:
            raise RuntimeError("step() called before reset(): call env.reset(train_mode=True) first")
        if self._done:
            raise RuntimeError("the episode is completed (step 1000): reset the environment with reset()")
        actions = self._actions(vector_action)
        obs, rewards, _, truncated, _ = self._envs.step(port_actions(actions))
        self._done = bool(truncated.any())
        return self._info(obs, rewards, truncated, actions)

    def _actions(self, vector_action: Any) -> np.ndarray:
        """``vector_action`` as (N, 4) float64, or a ValueError that names the shapes it may have."""
        n = self.num_agents
        if isinstance(vector_action, dict):
            if set(vector_action) != set(self.brain_names):
                raise ValueError(f"a dict of actions must have the one key {self.brain_names[0]!r}, "
                                 f"got {sorted(map(str, vector_action))}")
            vector_action = vector_action[self.brain_names[0]]
        if vector_action is None:
            return np.zeros((n, R.ACTION_SIZE))
        size = R.ACTION_SIZE
        expected = f"({n}, {size}) or {n * size} numbers" + (f" or ({size},)" if n == 1 else "")
        try:
            a = np.asarray(vector_action, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"actions must be numbers of shape {expected}, got {vector_action!r:.80}") from e
        if a.shape not in ((n, size), (n * size,)):
            raise ValueError(f"actions must have shape {expected} for {n} agent(s), got shape {a.shape}")
        return R._check_actions(a.reshape(n, size), (n, size))

    def _info(self, obs: np.ndarray, rewards: np.ndarray, done: np.ndarray,
              actions: np.ndarray) -> dict[str, BrainInfo]:
        n, ended = self.num_agents, [bool(d) for d in done]
        info = BrainInfo(vector_observations=unity_observation(obs), rewards=[float(r) for r in rewards],
                         local_done=ended, max_reached=list(ended), agents=list(range(n)),
                         previous_vector_actions=actions.copy(), text_observations=[""] * n)
        return {self._brain.brain_name: info}

    def close(self) -> None:
        """Free the env (Unity's closed its build's process)."""
        self._envs.close()

    def __str__(self) -> str:
        params = "\n\t\t".join(f"{k} -> {v}" for k, v in self.reset_parameters.items())
        return (f"Unity Academy name: {self.academy_name}\n"
                f"        Number of Brains: {self.number_brains}\n"
                f"        Number of External Brains : {self.number_external_brains}\n"
                f"        Lesson number : 0\n"
                f"        Reset Parameters :\n\t\t{params}\n{self._brain}")


if __doc__:  # None under python -OO; the table comes from the data it describes
    __doc__ = __doc__.replace("{table}", unity_observation_table())
