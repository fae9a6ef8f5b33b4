"""Tests of relabel: rewards recomputed from observations, and fresh goals for stored steps."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import controller as C
import reacher_env as R
import relabel as L


def noisy_controller_steps(seed: int, steps: int, noise: float, actions=None):
    """Observations, next observations, rewards and actions of a controller with Gaussian noise."""
    env = R.ReacherEnv()
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    for t in range(steps):
        if actions is None:
            a = np.clip(C.jacobian_controller(env.physics) + rng.normal(0, noise, 4), -1, 1).astype(np.float32)
        else:
            a = actions[t]
        obs2, r, *_ = env.step(a)
        out.append((obs, obs2, r, a))
        obs = obs2
    s, s2, r, a = (np.array(x) for x in zip(*out, strict=True))
    return s, s2, r, a


def test_step_rewards_equal_the_env_rewards():
    runs = [noisy_controller_steps(seed, 600, noise) for seed, noise in ((0, 0.3), (1, 0.6), (2, 1.0))]
    s, s2, r = (np.concatenate([run[i] for run in runs]) for i in range(3))
    partial = np.isin(np.round(r, 2), (0.01, 0.02, 0.03))
    assert partial.sum() >= 20, "enough steps where the hand enters or leaves the goal mid-step"
    assert np.array_equal(L.step_rewards(s, s2), r)
    assert L.step_rewards(s, s2, goal_size=1.0).sum() < r.sum()  # goal_size is used


def test_goal_does_not_change_the_arm_so_swapped_goals_give_real_steps():
    """The premise of relabelling: the same actions move the arm alike under any goal."""
    s, s2, r, actions = noisy_controller_steps(0, 300, 0.3)
    t, t2, q, _ = noisy_controller_steps(5, 300, 0.0, actions=actions)  # another goal, the same actions
    goal = np.r_[26:29, 32]
    arm = np.setdiff1d(np.arange(33), goal)
    assert np.array_equal(s[:, arm], t[:, arm]) and not np.allclose(s[:, goal], t[:, goal])
    swapped, swapped2 = s.copy(), s2.copy()
    swapped[:, goal], swapped2[:, goal] = t[:, goal], t2[:, goal]
    assert np.array_equal(L.step_rewards(swapped, swapped2), q)


def test_relabel_goals_draws_goals_as_a_reset_does():
    s, s2, _, _ = noisy_controller_steps(0, 400, 0.3)
    new, new2 = s.copy(), s2.copy()
    rewards = L.relabel_goals(new, new2, np.random.default_rng(0), goal_speed=0.5)
    goal = np.r_[26:29, 32]
    arm = np.setdiff1d(np.arange(33), goal)
    assert np.array_equal(new[:, arm], s[:, arm]) and np.array_equal(new2[:, arm], s2[:, arm])
    for obs in (new, new2):
        assert np.allclose(np.hypot(obs[:, 26], obs[:, 27]), R.GOAL_ORBIT_RADIUS)
        assert np.all(obs[:, 28] == R.GOAL_HEIGHT)
    speed = new[:, 32]
    assert np.array_equal(speed, new2[:, 32]) and np.abs(speed).max() <= 0.5 and speed.std() > 0.1
    turn = np.degrees(np.arctan2(new2[:, 27], new2[:, 26]) - np.arctan2(new[:, 27], new[:, 26]))
    assert np.allclose((turn + 180) % 360 - 180, -R.TICKS_PER_STEP * speed, atol=1e-3)
    angles = np.degrees(np.arctan2(new[:, 27], new[:, 26])) % 360
    assert np.histogram(angles, bins=4, range=(0, 360))[0].min() > 60  # spread round the circle
    assert np.array_equal(rewards, L.step_rewards(new, new2))
    assert 0 < rewards.mean() < 0.04
    again = s.copy(), s2.copy()
    assert np.array_equal(L.relabel_goals(*again, np.random.default_rng(0), goal_speed=0.5), rewards)


def test_goal_relabeller_pays_what_its_env_pays():
    """Bound to an env of another goal size and speed, relabelled rewards are what that env's steps would pay."""
    env = R.ReacherEnv(goal_size=3.0, goal_speed=0.5)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    rows = []
    for _ in range(400):
        a = np.clip(C.jacobian_controller(env.physics) + rng.normal(0, 0.3, 4), -1, 1).astype(np.float32)
        obs2, r, *_ = env.step(a)
        rows.append((obs, obs2, r))
        obs = obs2
    s, s2, r = (np.array(x) for x in zip(*rows, strict=True))
    assert r.sum() > 0 and np.array_equal(L.step_rewards(s, s2, goal_size=3.0), r)  # the env's own pay
    assert not np.array_equal(L.step_rewards(s, s2), r)  # the default goal size would pay otherwise
    relabel = L.goal_relabeller(gym.wrappers.TimeLimit(env, 1000))
    new, new2 = s.copy(), s2.copy()
    rewards = relabel(new, new2, np.random.default_rng(1), 1.0)  # every goal near the hand: many touches
    assert rewards.sum() > 0 and np.array_equal(rewards, L.step_rewards(new, new2, goal_size=3.0))
    assert np.abs(new[:, 32]).max() <= 0.5  # speeds drawn at the env's goal_speed
    assert L.goal_relabeller(R.ReacherVectorEnv(num_envs=2, goal_size=3.0)).keywords["goal_size"] == 3.0
    with pytest.raises(TypeError, match="DoubleJointedArm"):
        L.goal_relabeller(gym.make("Pendulum-v1"))
    with pytest.raises(ValueError, match="deviation"):
        L.goal_relabeller(R.ReacherEnv(deviation=0.1, deviation_freq=1.0))


def test_step_rewards_reject_bad_shapes():
    with pytest.raises(ValueError, match=r"\(B, 33\)"):
        L.step_rewards(np.zeros((4, 33)), np.zeros((3, 33)))
    with pytest.raises(ValueError, match=r"\(B, 33\)"):
        L.relabel_goals(np.zeros(33), np.zeros(33), np.random.default_rng(0))
    with pytest.raises(TypeError, match="in place"):
        L.relabel_goals(np.zeros((2, 33)).tolist(), np.zeros((2, 33)), np.random.default_rng(0))
    with pytest.raises(TypeError, match="in place"):
        L.relabel_goals(np.zeros((2, 33)), np.zeros((2, 33), dtype=int), np.random.default_rng(0))


def test_relabel_goals_near_the_hand():
    s, s2, _, _ = noisy_controller_steps(5, 400, 0.3)
    plain = L.relabel_goals(s.copy(), s2.copy(), np.random.default_rng(0))
    zero = L.relabel_goals(s.copy(), s2.copy(), np.random.default_rng(0), achieved_share=0.0)
    assert np.array_equal(plain, zero)  # share 0 draws exactly what the plain call draws
    near_s, near_s2 = s.copy(), s2.copy()
    near = L.relabel_goals(near_s, near_s2, np.random.default_rng(0), achieved_share=1.0, achieved_spread=0.2)
    goal, hand = near_s[:, R.OBS["goal_pos"]], s[:, R.OBS["hand_pos"]]
    gap = np.angle(np.exp(1j * (np.arctan2(goal[:, 1], goal[:, 0]) - np.arctan2(hand[:, 1], hand[:, 0]))))
    assert np.abs(gap).max() < 5 * 0.2 and 0.15 < gap.std() < 0.25  # on the hand's angle, spread 0.2
    assert np.allclose(np.hypot(goal[:, 0], goal[:, 1]), R.GOAL_ORBIT_RADIUS, atol=1e-4)  # still on the circle
    assert np.array_equal(near, L.step_rewards(near_s, near_s2))  # the rewards are the new goals' own
    assert (near > 0).mean() > 3 * max((plain > 0).mean(), 0.01)  # goals near the hand pay far more often
    half = L.relabel_goals(s.copy(), s2.copy(), np.random.default_rng(1), achieved_share=0.5, achieved_spread=0.2)
    assert 0.35 * (near > 0).mean() < (half > 0).mean() < 0.65 * (near > 0).mean()  # about half the rows
    with pytest.raises(ValueError, match="achieved_share"):
        L.relabel_goals(s.copy(), s2.copy(), np.random.default_rng(0), achieved_share=1.5)


def test_relabel_goals_at_the_hand_pay_where_goals_on_the_circle_do_not():
    runs = [noisy_controller_steps(seed, 400, noise) for seed, noise in ((6, 2.0), (7, 3.0))]  # a flailing arm
    s, s2 = (np.concatenate([run[i] for run in runs]) for i in range(2))
    at_s, at_s2 = s.copy(), s2.copy()
    at = L.relabel_goals(at_s, at_s2, np.random.default_rng(0), achieved_share=1.0, achieved_at="hand")
    assert np.array_equal(at, L.step_rewards(at_s, at_s2))  # the rewards are the new goals' own
    # Where the hand is at the goals' height but off their circle, goals near it on the circle rarely pay;
    # goals at the hand do.
    hand = s[:, R.OBS["hand_pos"]]
    radius = np.hypot(hand[:, 0], hand[:, 1])
    off = (np.abs(hand[:, 2] - R.GOAL_HEIGHT) < 1) & (np.abs(radius - R.GOAL_ORBIT_RADIUS) > 2.5)
    assert off.sum() >= 15
    circle = L.relabel_goals(s[off], s2[off], np.random.default_rng(0), achieved_share=1.0)
    assert (at[off] > 0).mean() > 0.8 and (circle > 0).mean() < 0.3
    goal, goal2, hand2 = at_s[:, R.OBS["goal_pos"]], at_s2[:, R.OBS["goal_pos"]], s2[:, R.OBS["hand_pos"]]
    assert np.all(goal[:, 2] == R.GOAL_HEIGHT) and np.all(goal2[:, 2] == R.GOAL_HEIGHT)
    offset = goal2[:, :2] - hand2[:, :2]  # the next goal: the next hand's place, spread on each axis
    assert abs(offset.mean()) < 0.2 and 0.8 * L.HAND_GOAL_SPREAD < offset.std() < 1.2 * L.HAND_GOAL_SPREAD
    turn = np.radians(R.TICKS_PER_STEP * at_s[:, R.OBS["goal_speed"].start])  # the goal turns as the env's does
    moved = np.column_stack([np.cos(turn) * goal[:, 0] + np.sin(turn) * goal[:, 1],
                             -np.sin(turn) * goal[:, 0] + np.cos(turn) * goal[:, 1]])
    assert np.allclose(moved, goal2[:, :2], atol=1e-4)
    assert np.all(np.abs(at_s2[:, R.OBS["goal_speed"]]) <= R.GOAL_SPEED)
    plain = L.relabel_goals(s.copy(), s2.copy(), np.random.default_rng(0), achieved_at="hand")
    assert np.array_equal(plain, L.relabel_goals(s.copy(), s2.copy(), np.random.default_rng(0)))  # share 0
    with pytest.raises(ValueError, match="achieved_at"):
        L.relabel_goals(s.copy(), s2.copy(), np.random.default_rng(0), achieved_share=0.5, achieved_at="feet")
    with pytest.raises(ValueError, match="achieved_at"):
        L.goal_relabeller(R.ReacherEnv(), achieved_at="feet")
    bound = L.goal_relabeller(R.ReacherEnv(), achieved_at="hand")
    assert np.array_equal(bound(s.copy(), s2.copy(), np.random.default_rng(0), 1.0), at)
