"""Tests of the ``"physx"`` dynamics: PhysX 3.4's tick (free velocities, the pre-solve clamp, the projection)."""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import reacher_env as R


def physx_arm(qpos: list[float], qvel: list[float]) -> R.ArmPhysics:
    """One arm on the physx dynamics, put at hinge angles ``qpos`` (rad) and speeds ``qvel`` (rad/s), evaluated."""
    physics = R.ArmPhysics(1, R.GOAL_SIZE, R.GRAVITY, dynamics=R.DYNAMICS["physx"])
    physics.reset(np.zeros(1), np.zeros(1))
    physics.data.qpos[:4], physics.data.qvel[:4] = qpos, qvel
    physics.forward()
    return physics


def world_inertia(physics: R.ArmPhysics, body: int) -> np.ndarray:
    """Body ``body``'s inertia about its centre of mass in world axes, (3, 3), from MuJoCo's principal frame."""
    frame = physics.data.ximat[body].reshape(3, 3)
    return frame @ np.diag(physics.model.body_inertia[body]) @ frame.T


def segment_energy(physics: R.ArmPhysics) -> float:
    """The arm's kinetic energy, from the segments' velocities as PhysX holds them, plus its potential energy."""
    v, w = physics.segment_velocities()
    energy = 0.0
    for b, body in enumerate(physics._segment_bodies[0]):
        mass = physics.model.body_mass[body]
        energy += 0.5 * mass * v[0, b] @ v[0, b] + 0.5 * w[0, b] @ world_inertia(physics, body) @ w[0, b]
        energy -= mass * physics.data.xipos[body] @ physics.model.opt.gravity
    return float(energy)


def test_the_segments_have_unitys_inertia_and_start_from_their_centres_velocities():
    """The README's figures (about the axis 0.122 and 0.257, across 2.75 and 3.86); after a state is written, a
    tick starts from the hinges' velocities at each centre of mass (mj_jacBodyCom's), then from the solved ones."""
    physics = physx_arm([0.4, -0.7, 1.1, 0.3], [1.0, -2.0, 0.5, 3.0])
    np.testing.assert_allclose(physics._segment_inertia[0], [[2.75, 2.75, 0.122], [3.86, 3.86, 0.257]], atol=6e-3)
    m, d = physics.model, physics.data
    v, w = physics.segment_velocities()
    for b, body in enumerate(physics._segment_bodies[0]):
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacBodyCom(m, d, jacp, jacr, body)
        np.testing.assert_allclose(v[0, b], jacp @ d.qvel, atol=1e-12)
        np.testing.assert_allclose(w[0, b], jacr @ d.qvel, atol=1e-12)
    jacobians = []
    for body in physics._segment_bodies[0]:
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacBodyCom(m, d, jacp, jacr, body)
        jacobians.append((jacp, jacr))
    physics.advance(1)  # the solved velocities, at the tick's start pose: not those of the new pose
    v, w = physics.segment_velocities()
    for b, (jacp, jacr) in enumerate(jacobians):
        np.testing.assert_allclose(v[0, b], jacp @ d.qvel, atol=1e-12)
        np.testing.assert_allclose(w[0, b], jacr @ d.qvel, atol=1e-12)
    now = np.zeros((3, m.nv))
    mujoco.mj_jacBodyCom(m, d, now, None, physics._segment_bodies[0, 1])
    assert np.abs(v[0, 1] - now @ d.qvel).max() > 1e-3


def test_a_hanging_arm_given_horizontal_torques_is_not_braked_while_under_7(monkeypatch):
    """Under 7 rad/s the clamp never acts: the run equals one with the bound lifted, and, in the arm's plane,
    follows MuJoCo's exact rigid-body dynamics with the same drag (``"unity"``) to a few percent."""

    def run(action: list[float], dynamics: str = "physx") -> tuple[np.ndarray, float]:
        env = R.ReacherEnv(dynamics=dynamics)
        env.reset(seed=0)
        speeds, fastest = [], 0.0
        for _ in range(15):
            env.step(np.array(action))
            speeds.append(env.physics.data.qvel[:4].copy())
            fastest = max(fastest, float(np.linalg.norm(env.physics.segment_velocities()[1], axis=2).max()))
        return np.array(speeds), fastest

    for action in ([0.3, 0.0, 0.3, 0.0], [0.2, -0.15, 0.15, 0.1]):
        clamped, fastest = run(action)
        assert 0.5 < fastest < R.MAX_JOINT_SPEED
        with monkeypatch.context() as patch:
            patch.setattr(R, "MAX_JOINT_SPEED", 1e12)
            free, _ = run(action)
        np.testing.assert_array_equal(clamped, free)
    planar, _ = run([0.3, 0.0, 0.3, 0.0])
    exact, _ = run([0.3, 0.0, 0.3, 0.0], "unity")
    assert np.abs(planar - exact).max() < 0.06 * np.abs(exact).max()


def test_a_tilted_segment_given_a_torque_along_its_axis_loses_swing_speed_by_the_formula():
    """The upper segment tilted 45 degrees about x, swinging at 3 rad/s about x, given a torque of 150 (an action's
    full scale) along its own axis: the joints forbid that spin, but the clamp first shrinks the segment's whole
    angular velocity (its swing with it) to 7, so the swing slows in one tick, by what the issue's formula gives."""
    tilt, swing, spin_torque = math.pi / 4, 3.0, R.TORQUE_SCALE

    def tilted(dynamics: str = "physx", torque: float = spin_torque) -> R.ArmPhysics:
        physics = R.ArmPhysics(1, R.GOAL_SIZE, R.GRAVITY, dynamics=R.DYNAMICS[dynamics])
        physics.reset(np.zeros(1), np.zeros(1))
        physics.data.qpos[:4], physics.data.qvel[:4] = [tilt, 0, 0, 0], [swing, 0, 0, 0]
        physics.forward()
        upper = physics._segment_bodies[0, 0]
        axis = physics.data.ximat[upper].reshape(3, 3)[:, 2]  # the segment's own axis, world
        np.testing.assert_allclose(axis, [0.0, -math.sin(tilt), math.cos(tilt)], atol=1e-12)
        physics.data.xfrc_applied[upper, 3:] = torque * axis
        return physics

    physics = tilted()
    m, d = physics.model, physics.data
    # The formula, from MuJoCo's own Jacobians and mass matrix (no armature on this dynamics).
    momentum, mass_matrix = np.zeros(4), np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass_matrix)
    spins = []
    for body in physics._segment_bodies[0]:
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacBodyCom(m, d, jacp, jacr, body)
        inertia = world_inertia(physics, body)
        v = jacp[:, :4] @ d.qvel[:4] + R.TICK * m.opt.gravity
        w = (jacr[:, :4] @ d.qvel[:4] + R.TICK * np.linalg.solve(inertia, d.xfrc_applied[body, 3:])) \
            * (1 - R.ANGULAR_DRAG * R.TICK)
        spins.append(np.linalg.norm(w))
        w *= min(1.0, R.MAX_JOINT_SPEED / np.linalg.norm(w))
        momentum += jacp[:, :4].T @ (m.body_mass[body] * v) + jacr[:, :4].T @ (inertia @ w)
    expected = np.linalg.solve(mass_matrix[:4, :4], momentum)
    assert spins[0] > 3 * R.MAX_JOINT_SPEED and spins[1] < R.MAX_JOINT_SPEED  # the upper segment's clamp binds
    physics.advance(1)
    np.testing.assert_allclose(d.qvel[:4], expected, rtol=0, atol=1e-9)
    # Without the torque the swing slows only by gravity's pull and the drag; with it, by 0.15 rad/s more.
    unforced = tilted(torque=0.0)
    unforced.advance(1)
    assert swing - 0.1 < unforced.data.qvel[0] and d.qvel[0] < unforced.data.qvel[0] - 0.15
    # On MuJoCo's Euler step ("unity"), a torque along the segment does no work on the hinges: it changes nothing.
    euler, euler_unforced = tilted("unity"), tilted("unity", 0.0)
    euler.advance(1)
    euler_unforced.advance(1)
    np.testing.assert_allclose(euler.data.qvel[:4], euler_unforced.data.qvel[:4], rtol=0, atol=1e-9)


@pytest.mark.parametrize("qpos, qvel", [([1.0, 0.5, -0.8, 0.3], [1.0, 0.0, 0.0, -1.0]),
                                        ([1.5, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]),
                                        ([0.3, -1.2, 2.0, 0.4], [2.0, 1.0, -3.0, 0.0])])
def test_an_unforced_swing_never_gains_energy(qpos, qvel):
    """Released with no torque, the arm's energy (its velocities as PhysX holds them) never rises above where it
    started, and no tick adds more than the step's own rounding of a swing (about 1e-4 of the energy that gravity
    exchanges in a tick); the drag and the projection take energy out."""
    physics = physx_arm(qpos, qvel)
    energies = [segment_energy(physics)]
    for _ in range(2000):  # 40 s
        physics.advance(1)
        energies.append(segment_energy(physics))
    e = np.array(energies)
    assert (e <= e[0] + 1e-9).all(), (e - e[0]).max()
    assert np.diff(e).max() < 0.01
    assert e[-1] < e[0] - 10.0


def test_arm_i_of_the_20_arm_env_equals_a_single_env():
    n, seed, picked = 20, 5, (0, 7, 19)
    envs = R.ReacherVectorEnv(num_envs=n, max_episode_steps=40, dynamics="physx")
    singles = {i: gym.make(R.ENV_ID, max_episode_steps=40, dynamics="physx") for i in picked}
    obs_v, _ = envs.reset(seed=seed)
    for i, env in singles.items():
        np.testing.assert_array_equal(obs_v[i], env.reset(seed=seed + i)[0])
    rng = np.random.default_rng(3)
    for _ in range(40):
        actions = rng.uniform(-1.2, 1.2, (n, 4))
        obs_v, r_v, _, tr_v, _ = envs.step(actions)
        for i, env in singles.items():
            obs, reward, _, truncated, _ = env.step(actions[i])
            np.testing.assert_allclose(obs_v[i], obs, rtol=0, atol=1e-5)
            assert r_v[i] == reward and tr_v[i] == truncated
    assert tr_v.all()
