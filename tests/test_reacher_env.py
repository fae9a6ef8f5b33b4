"""Tests of reacher_env: API, seeding, physics, the controller that solves it, vector env, rendering."""

from __future__ import annotations

import inspect
import math
import os

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import controller as C
import reacher_env as R
import unity_env


def run_episode(env: R.ReacherEnv, policy, seed: int) -> float:
    env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        _, reward, terminated, truncated, _ = env.step(policy())
        total += reward
        done = terminated or truncated
    return total


def test_check_env_passes():
    check_env(R.ReacherEnv(), skip_render_check=True)


def test_make_gives_time_limited_env():
    env = gym.make(R.ENV_ID)
    assert env.spec.max_episode_steps == R.MAX_EPISODE_STEPS == 1000
    assert isinstance(env.unwrapped, R.ReacherEnv)


def test_step_types_and_space():
    env = R.ReacherEnv()
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (33,) and env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)


def test_spaces_tick_and_rest_pose_are_the_originals():
    env = R.ReacherEnv()
    assert env.observation_space.shape == (33,) == (R.OBS_SIZE,)
    assert env.action_space.shape == (4,) == (R.ACTION_SIZE,)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    m = env.physics.model
    assert m.nu == 0  # actions are external torques, not actuators
    env.reset(seed=0)
    env.step(np.zeros(4))
    assert m.opt.timestep == pytest.approx(0.02) and env.physics.data.time == pytest.approx(4 * 0.02)  # 4 ticks
    # The goal circles at radius 8, 1 below the shoulder, and the rest pose is 13 deep.
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        assert math.hypot(obs[26], obs[27]) == pytest.approx(8.0, abs=1e-5)
        assert obs[28] == pytest.approx(-1.0, abs=1e-6)
        assert np.allclose(obs[29:32], [0, 0, -13], atol=1e-6)
        assert np.allclose(obs[0:3], [0, 0, -4]) and np.allclose(obs[13:16], [0, 0, -10])
        assert np.allclose(obs[3:7], [1, 0, 0, 0]) and np.allclose(obs[16:20], [1, 0, 0, 0])
        assert -1 <= obs[32] <= 1


def test_action_is_a_clipped_world_torque_of_150_on_each_segment():
    env = R.ReacherEnv()
    env.reset(seed=0)
    for _ in range(5):  # leave the rest pose, so that the Jacobians are not trivial
        env.step(np.array([1.0, -0.5, 0.3, 0.8]))
    ph = env.unwrapped.physics
    d = ph.data
    action = np.array([2.0, -0.5, 0.3, -3.0])  # out of range entries are clipped to +-1
    ph.set_actions(action[None, :])
    ph.forward()
    applied = (d.qfrc_smooth - d.qfrc_passive + d.qfrc_bias)[:4]  # hinge torques of the two torques
    _, rot_upper, rot_lower = C.jacobians(ph, 0)
    expected = rot_upper.T @ (150.0 * np.array([1.0, -0.5, 0.0])) + rot_lower.T @ (150.0 * np.array([0.3, -1.0, 0.0]))
    assert np.allclose(applied, expected, atol=1e-9)
    assert np.abs(expected).max() > 50  # the test is not vacuous


def test_goal_moves_goal_speed_degrees_per_tick():
    env = R.ReacherEnv()
    obs, _ = env.reset(seed=7)
    start = math.degrees(math.atan2(obs[26], obs[27]))
    for _ in range(10):
        obs, *_ = env.step(np.zeros(4))
    moved = math.degrees(math.atan2(obs[26], obs[27])) - start
    assert moved == pytest.approx(40 * obs[32], abs=1e-3)
    # The start angle is a whole degree.
    obs, _ = env.reset(seed=11)
    deg = math.degrees(math.atan2(obs[26], obs[27])) % 360
    assert deg == pytest.approx(round(deg), abs=1e-3)


def test_same_seed_same_trajectory_and_different_seeds_differ():
    def trajectory(seed):
        env = R.ReacherEnv()
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = [obs]
        for _ in range(50):
            out.append(env.step(rng.uniform(-1, 1, 4))[0])
        return np.array(out)

    assert np.array_equal(trajectory(1), trajectory(1))
    assert not np.allclose(trajectory(1)[0, 26:], trajectory(2)[0, 26:])


def test_reward_is_per_tick_touch_count():
    env = R.ReacherEnv()
    phys = env.physics
    rewards = set()
    env.reset(seed=0)
    for _ in range(400):
        _, r, *_ = env.step(C.jacobian_controller(phys))
        rewards.add(round(r, 10))
    assert rewards <= {0.0, 0.01, 0.02, 0.03, 0.04}
    assert 0.04 in rewards and 0.0 in rewards


def test_touch_test_matches_hand_goal_distance():
    """A tick pays exactly when the hand's centre is within 3.5 (2.5 + 1) of the goal's, on both sides of 3.5."""
    env = R.ReacherEnv()
    phys = env.physics
    env.reset(seed=4)
    bound = 5.0 * R.UNIT_SPHERE_RADIUS + R.HAND_RADIUS
    near_inside = near_outside = 0
    rng = np.random.default_rng(0)
    for tick in range(4000):
        if tick % 4 == 0:  # a noisy controller: it brushes the goal's edge often
            action = np.clip(C.jacobian_controller(phys) + rng.normal(0, 1.0, 4), -1, 1)
        phys.set_actions(action[None, :])
        touched = int(phys.advance(1)[0])
        hand, goal, *_ = C.arm_state(phys, 0)
        dist = float(np.linalg.norm(hand - goal))
        if abs(dist - bound) > 1e-6:
            assert touched == (dist < bound), (dist, touched)
        near_inside += bound - 0.5 < dist < bound
        near_outside += bound < dist < bound + 0.5
    assert near_inside > 5 and near_outside > 5  # the boundary itself was tested from both sides


def test_random_policy_scores_below_one():
    env = gym.make(R.ENV_ID)
    rng = np.random.default_rng(0)
    scores = [run_episode(env, lambda: rng.uniform(-1, 1, 4), seed) for seed in range(20)]
    assert np.mean(scores) < 1.0


@pytest.mark.parametrize("dynamics, gains", [("damped", {}), ("unity", dict(kp=30.0, kd=12.0, kq=5.0))])
def test_jacobian_controller_solves_the_task(dynamics, gains):
    env = gym.make(R.ENV_ID, dynamics=dynamics)
    phys = env.unwrapped.physics
    scores = [run_episode(env, lambda: C.jacobian_controller(phys, **gains), 1000 + s) for s in range(20)]
    assert np.mean(scores) >= 35.0, scores


def segment_angular_speeds(physics: R.ArmPhysics) -> np.ndarray:
    """Each segment's world angular speed, (2,), from MuJoCo's body velocities (independent of bound_speeds)."""
    ids = [R.mujoco.mj_name2id(physics.model, R.mujoco.mjtObj.mjOBJ_BODY, f"{seg}_0") for seg in R._SEGMENTS]
    return np.linalg.norm(physics.data.cvel[ids, :3], axis=1)


@pytest.mark.slow
@pytest.mark.parametrize("dynamics", sorted(R.DYNAMICS))
def test_bang_bang_is_stable_and_within_reach(dynamics):
    env = gym.make(R.ENV_ID, dynamics=dynamics)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    worst_reach = worst_speed = 0.0
    for t in range(100_000):
        if t % 5 == 0:
            action = rng.choice([-1.0, 1.0], 4)
        obs, _, _, truncated, _ = env.step(action)
        if t % 97 == 0:
            assert np.all(np.isfinite(obs))
            worst_reach = max(worst_reach, float(np.linalg.norm(obs[29:32])))
            worst_speed = max(worst_speed, segment_angular_speeds(env.unwrapped.physics).max())
        if truncated:
            env.reset()
    assert np.all(np.isfinite(obs))
    assert worst_reach <= R.REACH + 1e-4
    # A hinge bound lets the lower segment spin at up to 2 * sqrt(2) * 7; Unity's bounds each segment at 7.
    assert worst_speed <= (R.MAX_JOINT_SPEED + 1e-9 if dynamics == "unity" else 2 * math.sqrt(2) * R.MAX_JOINT_SPEED)


def test_unity_dynamics_bounds_each_segment_at_7_rad_s():
    env = gym.make(R.ENV_ID, dynamics="unity")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    speeds = []
    for t in range(300):
        if t % 5 == 0:
            action = rng.choice([-1.0, 1.0], 4)
        env.step(action)
        speeds.append(segment_angular_speeds(env.unwrapped.physics))
    speeds = np.array(speeds)
    assert speeds.max() <= R.MAX_JOINT_SPEED + 1e-9
    assert (speeds[:, 0] > R.MAX_JOINT_SPEED - 1e-6).sum() > 20  # the upper segment's bound binds
    assert (speeds[:, 1] > R.MAX_JOINT_SPEED - 1e-6).sum() > 20  # and the lower's
    # The damped arm bounds hinges, not segments: the lower segment goes faster than 7 there.
    env = gym.make(R.ENV_ID)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    fastest = 0.0
    for t in range(300):
        if t % 5 == 0:
            action = rng.choice([-1.0, 1.0], 4)
        env.step(action)
        fastest = max(fastest, segment_angular_speeds(env.unwrapped.physics)[1])
    assert fastest > R.MAX_JOINT_SPEED + 0.5


@pytest.mark.parametrize("dynamics", sorted(R.DYNAMICS))
def test_free_spin_decays_by_the_dynamics_drag(dynamics):
    """The straight arm spinning about the shoulder's x axis, with no gravity and no torque, is a rigid rotation:
    Unity's angular drag takes 0.05 * 0.02 of its speed each tick; damped hinges far more. PhysX's tick drags the
    segments' spin alike, but not their centres' swing, which each tick's projection onto the turned hinges
    shrinks instead, by the cosine of the angle turned."""
    env = R.ReacherEnv(gravity=0.0, dynamics=dynamics)
    env.reset(seed=0)
    physics = env.physics
    physics.data.qvel[0] = 5.0
    physics.forward()
    steps = 50  # 4 s
    for _ in range(steps):
        env.step(np.zeros(4))
    ticks = steps * R.TICKS_PER_STEP
    speed = physics.data.qvel[:4]
    if dynamics == "unity":
        np.testing.assert_allclose(speed, [5.0 * (1 - R.ANGULAR_DRAG * R.TICK) ** ticks, 0, 0, 0], atol=1e-6)
    elif dynamics == "physx":
        # In the momentum about the shoulder, the centres' part (sum m r^2) and the spins' (sum I) decay apart.
        segments = physics._segment_bodies[0]
        centres = sum(physics.model.body_mass[b] * physics.data.xipos[b] @ physics.data.xipos[b] for b in segments)
        spins = sum(physics.model.body_inertia[b][0] for b in segments)
        expected, turned = 5.0, 0.0
        for _ in range(ticks):
            expected = expected * (centres * math.cos(turned) + spins * (1 - R.ANGULAR_DRAG * R.TICK)) \
                / (centres + spins)
            turned = R.TICK * expected
        np.testing.assert_allclose(speed, [expected, 0, 0, 0], atol=0.01)
    else:  # each tick, Euler's implicit damping divides the speed by 1 + tick * damping / inertia
        unit, column = np.zeros(physics.model.nv), np.zeros(physics.model.nv)
        unit[0] = 1.0
        R.mujoco.mj_mulM(physics.model, physics.data, column, unit)  # the mass matrix's first column
        per_tick = 1 / (1 + R.TICK * R.JOINT_DAMPING / column[0])
        # (as the shoulder slows, the lower segment lags a little behind at the elbow)
        np.testing.assert_allclose(speed, [5.0 * per_tick**ticks, 0, 0, 0], atol=0.02)
        assert speed[0] < 0.6 * 5.0


def test_unity_dynamics_puts_the_hand_in_the_lower_segments_mass():
    """Unity shares a body's mass among its colliders by volume: the lower segment's capsule and the hand's sphere."""
    unity, damped = R.ArmPhysics(1, R.GOAL_SIZE, -9.81, dynamics=R.DYNAMICS["unity"]), \
        R.ArmPhysics(1, R.GOAL_SIZE, -9.81)
    lower = R.mujoco.mj_name2id(unity.model, R.mujoco.mjtObj.mjOBJ_BODY, "lower_arm_0")
    capsule = math.pi * 0.5**2 * 5 + 4 / 3 * math.pi * 0.5**3  # radius 0.5, 6 long caps included
    hand = 4 / 3 * math.pi * 1.0**3
    # Below the elbow: the capsule's centre at 3, the hand's at 6.
    expected = (3 * capsule + 6 * hand) / (capsule + hand)
    for physics, depth in ((unity, expected), (damped, 3.0)):
        assert physics.model.body_mass[lower] == pytest.approx(1.0)
        assert -physics.model.body_ipos[lower][2] == pytest.approx(depth)
    assert (unity.model.dof_damping[:4] == 0).all() and (unity.model.dof_armature[:4] == 0).all()
    assert (damped.model.dof_damping[:4] == R.JOINT_DAMPING).all()


def test_bad_actions():
    env = R.ReacherEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(4))
    env.reset(seed=0)
    before = env.physics.data.qpos.copy(), env.physics.data.time
    with pytest.raises(ValueError, match=r"NaN or infinite entries at \[1, 3\]"):
        env.step(np.array([0, np.nan, 0, np.inf]))
    assert np.array_equal(env.physics.data.qpos, before[0]) and env.physics.data.time == before[1]
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        env.step(np.zeros(3))
    # Out of range is clipped, like the original.
    a, b = R.ReacherEnv(), R.ReacherEnv()
    a.reset(seed=1)
    b.reset(seed=1)
    assert np.array_equal(a.step(np.full(4, 5.0))[0], b.step(np.ones(4))[0])


@pytest.mark.parametrize("kwargs", [dict(goal_size=-1), dict(goal_size=0), dict(goal_speed=-1),
                                    dict(gravity=float("nan")), dict(deviation=-0.5),
                                    dict(render_mode="window"), dict(dynamics="bullet")])
def test_bad_options(kwargs):
    with pytest.raises(ValueError):
        R.ReacherEnv(**kwargs)
    with pytest.raises(ValueError):
        R.ReacherVectorEnv(num_envs=2, **kwargs)
    with pytest.raises(ValueError, match="max_episode_steps"):
        R.ReacherVectorEnv(num_envs=2, max_episode_steps=0)


def episode_length(env) -> int:
    env.reset(seed=0)
    steps = 0
    while True:
        steps += 1
        *_, terminated, truncated, _ = env.step(env.action_space.sample())
        if np.any(terminated) or np.any(truncated):
            return steps


@pytest.mark.parametrize("limit", [None, 200, 1500])
def test_one_time_limit_single_and_vector(limit):
    kwargs = {} if limit is None else {"max_episode_steps": limit}
    expected = limit or R.MAX_EPISODE_STEPS
    assert episode_length(gym.make(R.ENV_ID, **kwargs)) == expected
    assert episode_length(gym.make_vec(R.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point",
                                       **kwargs)) == expected


def test_human_render_mode_is_listed_and_needs_a_display(monkeypatch):
    for cls in (R.ReacherEnv, R.ReacherVectorEnv):
        assert cls.metadata["render_modes"] == ["human", "rgb_array"] and cls.metadata["render_fps"] == 12
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="rgb_array"):
        gym.make(R.ENV_ID, render_mode="human")
    with pytest.raises(RuntimeError, match="no display"):
        R.ReacherVectorEnv(num_envs=2, render_mode="human")


def test_import_survives_stripped_docstrings():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-OO", "-c", "import reacher_env; print(reacher_env.ReacherEnv.__doc__)"],
                         capture_output=True, text=True, cwd=os.path.dirname(os.path.dirname(__file__)))
    assert out.returncode == 0 and out.stdout.strip() == "None", out.stderr


def test_the_observation_layout_tiles_the_33_columns_in_order():
    fields = list(R.OBS_LAYOUT)
    assert fields[0].start == 0 and fields[-1].stop == R.OBS_SIZE
    assert all(a.stop == b.start for a, b in zip(fields, fields[1:], strict=False))  # contiguous, in order
    assert len(R.observation_table().splitlines()) == 2 + len(fields)


def test_the_env_docstring_holds_the_observation_and_difference_tables_as_the_code_renders_them():
    doc = inspect.cleandoc(R.ReacherEnv.__doc__)
    for table in (R.observation_table(), unity_env.differences_table()):
        assert f"\n{table}\n" in doc


def test_goal_lights_up_on_touching_frames():
    env = gym.make(R.ENV_ID, render_mode="rgb_array", width=160, height=160)
    env.reset(seed=1)
    physics = env.unwrapped.physics

    def colour_share(rgba) -> float:
        frame = env.render().astype(int)
        # pixels whose dominant channel is the colour's dominant channel, by a margin
        main = int(np.argmax(rgba[:3]))
        others = [c for c in range(3) if c != main]
        return float(((frame[..., main] - frame[..., others].max(axis=-1)) > 60).mean())

    def gap() -> float:  # the hand-goal distance sensor, < 0 while they touch
        return float(physics.data.sensor("touch_gap_0").data[0])

    assert gap() > 0
    off = colour_share(R.GOAL_OFF_RGBA), colour_share(R.GOAL_ON_RGBA)
    touching = 0
    for _ in range(200):
        env.step(C.jacobian_controller(physics))
        if gap() < 0:
            touching += 1
            if touching == 5:
                break
    assert touching == 5
    on = colour_share(R.GOAL_OFF_RGBA), colour_share(R.GOAL_ON_RGBA)
    assert off[0] > 0.01 and off[1] < 0.002  # blue goal, no green
    assert on[1] > 0.01 and on[0] < 0.002  # green goal, no blue


def test_bad_vector_options():
    for n in (0, -3, 2.5):
        with pytest.raises(ValueError, match="num_envs"):
            R.ReacherVectorEnv(num_envs=n)


def test_options_take_effect():
    env = R.ReacherEnv(goal_size=2.0, goal_speed=0.0, deviation=2.0, deviation_freq=3.0)
    obs, _ = env.reset(seed=5)
    assert obs[32] == 0.0
    theta = math.atan2(obs[26], obs[27])
    assert obs[28] == pytest.approx(-1 + 2 * math.cos(3 * theta), abs=1e-5)
    goal_geom = env.physics.model.geom("goal_geom_0")
    assert goal_geom.size[0] == pytest.approx(1.0)  # goal_size 2 -> radius 1
    assert R.ReacherEnv(gravity=0.0).physics.model.opt.gravity[2] == 0.0
    # The wobble follows the goal round as it moves; only a wobbling goal has a lift joint.
    env = R.ReacherEnv(deviation=2.0, deviation_freq=3.0)
    env.reset(seed=6)
    for _ in range(30):
        obs, *_ = env.step(np.zeros(4))
    theta = math.atan2(obs[26], obs[27])
    assert obs[32] != 0 and obs[28] == pytest.approx(-1 + 2 * math.cos(3 * theta), abs=1e-5)
    assert env.physics.model.nv == 6 and R.ReacherEnv().physics.model.nv == 5
    with pytest.raises(RuntimeError, match="goal_lift"):
        R.ReacherEnv().physics.set_goal_lifts(np.zeros(1))


def test_make_vec_gives_native_vector_env():
    envs = gym.make_vec(R.ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, R.ReacherVectorEnv)
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3, 33) and obs.dtype == np.float32
    obs, rewards, term, trunc, _ = envs.step(envs.action_space.sample())
    assert rewards.shape == (3,) and term.shape == trunc.shape == (3,)


@pytest.mark.parametrize("dynamics", sorted(R.DYNAMICS))
def test_vector_arm_matches_single_env(dynamics):
    n, seed = 4, 10
    envs = R.ReacherVectorEnv(num_envs=n, max_episode_steps=30, dynamics=dynamics)
    singles = [gym.make(R.ENV_ID, max_episode_steps=30, dynamics=dynamics) for _ in range(n)]
    obs_v, _ = envs.reset(seed=seed)
    obs_s = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    assert np.array_equal(obs_v, np.array(obs_s))
    rng = np.random.default_rng(1)
    for _ in range(30):
        actions = rng.uniform(-1.2, 1.2, (n, 4))
        obs_v, r_v, _, tr_v, _ = envs.step(actions)
        outs = [e.step(actions[i]) for i, e in enumerate(singles)]
        np.testing.assert_allclose(obs_v, np.array([o[0] for o in outs]), rtol=0, atol=1e-5)
        assert np.allclose(r_v, [o[1] for o in outs])
        assert list(tr_v) == [o[3] for o in outs]
    assert tr_v.all()
    # Next-step autoreset: the following step resets, pays nothing, and starts a new episode.
    obs_v, r_v, term, tr_v, _ = envs.step(np.zeros((n, 4)))
    assert not r_v.any() and not tr_v.any() and not term.any()
    assert np.allclose(obs_v[:, 29:32], [0, 0, -13], atol=1e-6)


def test_speed_clamp_binds_alike_for_one_arm_and_many():
    """The one-arm env clamps in Python floats, the vector env in numpy: same physics."""
    single, envs = R.ReacherEnv(), R.ReacherVectorEnv(num_envs=2)
    single.reset(seed=3)
    envs.reset(seed=3)
    rng = np.random.default_rng(2)
    at_limit = 0
    for t in range(200):
        if t % 10 == 0:
            action = rng.choice([-1.0, 1.0], 4)  # bang-bang drives the hinges to the limit
        obs, reward, *_ = single.step(action)
        obs_v, rewards_v, *_ = envs.step(np.stack([action, -action]))
        np.testing.assert_allclose(obs_v[0], obs, rtol=0, atol=1e-5)
        assert rewards_v[0] == reward
        speeds = single.physics.data.qvel[:4]
        assert np.abs(speeds).max() <= R.MAX_JOINT_SPEED
        assert np.abs(envs.physics.data.qvel[:8]).max() <= R.MAX_JOINT_SPEED
        at_limit += np.abs(speeds).max() == R.MAX_JOINT_SPEED
    assert at_limit > 20  # the clamp did bind


def test_vector_bad_actions():
    envs = R.ReacherVectorEnv(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.zeros((2, 4)))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 4\)"):
        envs.step(np.zeros(4))
    with pytest.raises(ValueError, match=r"\(1, 2\)"):
        envs.step(np.array([[0, 0, 0, 0], [0, 0, np.nan, 0]]))


def test_rgb_array_frames():
    env = R.ReacherEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # not blank
    # The goal is drawn, untouched at reset: its blue colour is present.
    blue = (frame[..., 2] > 150) & (frame[..., 0] < 120)
    assert blue.sum() > 100
    # Drawn from the overview camera (the tight framing of the arm and its goal's circle), as MuJoCo draws it.
    direct = R.mujoco.Renderer(env.physics.model, 480, 480)
    direct.update_scene(env.physics.data, camera="overview")
    assert np.abs(direct.render().astype(int) - frame).mean() < 1.0
    direct.close()
    env.close()
    assert R.ReacherEnv().render() is None
    envs = R.ReacherVectorEnv(num_envs=3, render_mode="rgb_array")
    envs.reset(seed=0)
    assert envs.render().std() > 10


def test_import_sets_no_backend_and_a_machine_with_no_display_still_renders_frames():
    import subprocess
    import sys

    script = ("import os, reacher_env as R; assert 'MUJOCO_GL' not in os.environ; "
              "env = R.ReacherEnv(render_mode='rgb_array', width=64, height=64); env.reset(seed=0); "
              "print(env.render().std() > 10, os.environ['MUJOCO_GL'])")
    environ = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=environ,
                         cwd=os.path.dirname(os.path.dirname(__file__)))
    assert out.returncode == 0 and out.stdout.split() == ["True", "egl"], out.stderr


def capsule_inertia(mass: float, radius: float, cylinder: float) -> tuple[float, float]:
    """A uniform capsule's moments about its centre (about its axis, across it), as PhysX derives a collider's."""
    v_cyl, v_caps = math.pi * radius**2 * cylinder, 4 / 3 * math.pi * radius**3
    m_cyl, m_caps = mass * v_cyl / (v_cyl + v_caps), mass * v_caps / (v_cyl + v_caps)
    axial = m_cyl * radius**2 / 2 + m_caps * 2 * radius**2 / 5
    across = m_cyl * (cylinder**2 / 12 + radius**2 / 4) \
        + m_caps * (2 * radius**2 / 5 + cylinder**2 / 4 + 3 * cylinder * radius / 8)
    return axial, across


def test_segments_have_the_inertia_unity_derives_from_their_colliders():
    r, cylinder = R.SEGMENT_RADIUS, R.SEGMENT_LENGTH - 2 * R.SEGMENT_RADIUS
    axial, across = capsule_inertia(1.0, r, cylinder)
    for dynamics in R.DYNAMICS:
        m = R.ArmPhysics(1, R.GOAL_SIZE, R.GRAVITY, dynamics=R.DYNAMICS[dynamics]).model
        upper = m.body("upper_arm_0").id
        np.testing.assert_allclose(m.body_inertia[upper], [across, across, axial], rtol=1e-6)
    # Unity's lower segment: its capsule and the hand's sphere share the mass of 1 by volume.
    m = R.ArmPhysics(1, R.GOAL_SIZE, R.GRAVITY, dynamics=R.DYNAMICS["unity"]).model
    lower = m.body("lower_arm_0").id
    v_caps = math.pi * r**2 * cylinder + 4 / 3 * math.pi * r**3
    v_hand = 4 / 3 * math.pi * R.HAND_RADIUS**3
    m_hand = v_hand / (v_caps + v_hand)
    a, c = capsule_inertia(1.0 - m_hand, r, cylinder)
    d = R.HAND_DEPTH - R.LOWER_ARM_CENTRE  # the hand's centre below the capsule's
    com = -m_hand * d  # the body's centre of mass, from the capsule's centre
    across = c + (1 - m_hand) * com**2 + 2 / 5 * m_hand * R.HAND_RADIUS**2 + m_hand * (d + com) ** 2
    axial = a + 2 / 5 * m_hand * R.HAND_RADIUS**2
    np.testing.assert_allclose(m.body_ipos[lower][2], com - (R.LOWER_ARM_CENTRE - R.ELBOW_DEPTH), rtol=1e-5)
    np.testing.assert_allclose(m.body_inertia[lower], [across, across, axial], rtol=1e-5)
    # What the report quotes, from the constants alone, is the model's shift.
    assert R.lower_arm_com_shift(R.DYNAMICS["unity"]) == pytest.approx(-com, rel=1e-5)
    assert R.lower_arm_com_shift(R.DYNAMICS["damped"]) == 0.0


@pytest.mark.parametrize("arms", [1, 3])
def test_reset_options_change_the_goal_from_then_on_and_the_draws_go_on(arms):
    def make(**options):
        if arms == 1:
            return R.ReacherEnv(**options)
        return R.ReacherVectorEnv(num_envs=arms, **options)

    changed, built = make(), make(goal_speed=0.5, goal_size=10.0)
    changed.reset(seed=3)
    built.reset(seed=3)
    a, _ = changed.reset(options={"goal_speed": 0.5, "goal_size": 10.0})
    b, _ = built.reset()
    np.testing.assert_array_equal(a, b)  # the second episode's goals: the same draws, at the new speed
    assert changed.unwrapped.task.goal_size == 10.0
    np.testing.assert_array_equal(changed.reset()[0], built.reset()[0])  # the options hold for later episodes
    with pytest.raises(ValueError, match="not a reset option"):
        changed.reset(options={"gravity": 0.0})
    with pytest.raises(ValueError, match="must be a number"):
        changed.reset(options={"goal_size": None})
