"""A hand-written policy for the arm, and the geometry it needs: a Jacobian-transpose PD controller.

It shows that the task is solvable and that 30 is a real bar (Report.md measures it on each dynamics).
As in dm_control, the geometry queries read the physics and know nothing of the task: they find each arm's
sites and hinges by the names that ``reacher_env.build_mjcf`` gives them (``<part>_<i>`` for arm i).

    physics = env.unwrapped.physics
    action = controller.jacobian_controller(physics)
"""

from __future__ import annotations

import mujoco
import numpy as np

from reacher_env import TORQUE_SCALE, ArmPhysics


def _hinges(physics: ArmPhysics, arm: int) -> slice:
    """The dofs of arm ``arm``'s four hinges: shoulder x, shoulder y, elbow x, elbow y, in a row."""
    start = int(physics.model.joint(f"shoulder_x_{arm}").dofadr[0])
    return slice(start, start + 4)


def _site(physics: ArmPhysics, name: str) -> int:
    return mujoco.mj_name2id(physics.model, mujoco.mjtObj.mjOBJ_SITE, name)


def jacobians(physics: ArmPhysics, arm: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World-frame Jacobians of arm ``arm`` over its four hinges.

    Args:
        physics: The env's physics, evaluated at its current state (as a reset or step leaves it).
        arm: Which arm.

    Returns:
        The hand's translational Jacobian and the two segments' rotational
        Jacobians, each (3, 4).
    """
    m, d = physics.model, physics.data
    dofs = _hinges(physics, arm)
    out = []
    for site, want_rot in ((f"hand_{arm}", False), (f"upper_arm_centre_{arm}", True),
                           (f"lower_arm_centre_{arm}", True)):
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, None if want_rot else jac, jac if want_rot else None, _site(physics, site))
        out.append(jac[:, dofs])
    return out[0], out[1], out[2]


def arm_state(physics: ArmPhysics, arm: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Hand position (3,), goal position (3,) in world axes, hinge speeds (4,) and bias torques (4,) of arm ``arm``.

    The bias torques are what the hinges need to hold the arm still
    against gravity (and the velocity-dependent forces). The arrays are views into the physics' data.
    """
    d = physics.data
    dofs = _hinges(physics, arm)
    return (d.site_xpos[_site(physics, f"hand_{arm}")], d.site_xpos[_site(physics, f"goal_centre_{arm}")],
            d.qvel[dofs], d.qfrc_bias[dofs])


def jacobian_controller(physics: ArmPhysics, arm: int = 0, kp: float = 60.0, kd: float = 12.0,
                        kq: float = 0.0) -> np.ndarray:
    """A hand-written policy: Jacobian-transpose PD toward the goal, gravity compensated.

    It pulls the hand toward the goal centre with a spring-damper force ``F``,
    asks the hinges for ``J^T F`` plus the torques that hold the arm against
    gravity and cancel the hinge damping (if any), less a damping ``kq`` of its
    own on every hinge (which the hand's damping leaves out: the elbow can
    swing about the line from shoulder to hand without moving the hand), and
    solves for the two world torques per segment that produce those hinge torques.

    Args:
        physics: The env's physics (``env.unwrapped.physics``), as left by a
            reset or step.
        arm: Which arm to control.
        kp: Spring constant toward the goal, force per unit length.
        kd: Damping on the hand's velocity, force per unit speed.
        kq: Damping on each hinge's speed, torque per rad/s.

    Returns:
        The action, (4,) float32 in [-1, 1].
    """
    hand, goal, qvel, bias = arm_state(physics, arm)
    jac_hand, rot_upper, rot_lower = jacobians(physics, arm)
    force = kp * (goal - hand) - kd * (jac_hand @ qvel)
    tau = jac_hand.T @ force + bias + (physics.dynamics.joint_damping - kq) * qvel
    # A world torque T on a segment gives the hinges J_rot^T T; only T's x and y
    # components are actions, so the four actions map to hinge torques by:
    action_to_tau = TORQUE_SCALE * np.hstack([rot_upper[:2].T, rot_lower[:2].T])  # (4, 4)
    action = np.linalg.lstsq(action_to_tau, tau, rcond=None)[0]
    return np.clip(action, -1.0, 1.0).astype(np.float32)
