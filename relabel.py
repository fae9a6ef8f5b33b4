"""Goal relabelling for the arm: rewards recomputed from observations alone, and fresh goals for stored steps.

The goal moves on its own, whatever the arm does, so a stored step of the arm paired with any goal's step
is a step the env could have produced. :func:`step_rewards` recomputes a step's reward from its two
observations; :func:`relabel_goals` gives stored steps fresh goals and returns the rewards they would have
paid; :func:`goal_relabeller` binds it to an env's goal size and speed, for the agent's replay buffer
(``agent.Agent(..., relabel=relabel.goal_relabeller(env))``, ``agent.DDPGConfig.relabel_share``).

The env pays from MuJoCo's distance sensor at every tick (``reacher_env.ArmPhysics.advance``); these
functions read only the observations.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from reacher_env import (
    ENV_ID,
    GOAL_HEIGHT,
    GOAL_ORBIT_RADIUS,
    GOAL_SIZE,
    GOAL_SPEED,
    OBS,
    OBS_SIZE,
    REWARD_PER_TICK,
    TICK,
    TICKS_PER_STEP,
    ReacherTask,
    touch_distance,
)

ACHIEVED_AT = ("circle", "hand")
"""Where :func:`relabel_goals` may put the goals near the hand: on the goals' circle, or at the hand itself."""
HAND_GOAL_SPREAD = 1.25
"""Std of a relabelled goal's offset from the hand on each horizontal axis (half the goal sphere's radius)."""

# The observation columns read and written here (reacher_env.OBS_LAYOUT).
_LOWER_POS, _LOWER_ANGVEL, _LOWER_VEL = OBS["lower_arm_pos"], OBS["lower_arm_angvel"], OBS["lower_arm_vel"]
_GOAL_POS, _HAND_POS = OBS["goal_pos"], OBS["hand_pos"]
_GOAL_SPEED = OBS["goal_speed"].start  # one column: the goal's speed
_TICKS = np.arange(1, TICKS_PER_STEP + 1)[:, None]  # (ticks, 1): 1, 2, 3, 4
_F = _TICKS[:, :, None] / TICKS_PER_STEP  # (ticks, 1, 1): how far through the step each tick ends
# Cubic Hermite basis at those points: weights of the start position, start velocity, end position, end velocity.
_HERMITE_BASIS = np.stack([2 * _F**3 - 3 * _F**2 + 1, _F**3 - 2 * _F**2 + _F, 3 * _F**2 - 2 * _F**3, _F**3 - _F**2])


def _check_pair(states: Any, next_states: Any) -> tuple[np.ndarray, np.ndarray]:
    states, next_states = np.asarray(states), np.asarray(next_states)
    if states.ndim != 2 or states.shape[1] != OBS_SIZE or next_states.shape != states.shape:
        raise ValueError(f"states and next_states must both have shape (B, {OBS_SIZE}), "
                         f"got {states.shape} and {next_states.shape}")
    return states, next_states


def step_rewards(states: np.ndarray, next_states: np.ndarray, goal_size: float = GOAL_SIZE) -> np.ndarray:
    """The reward of each step, computed from its two observations alone.

    The env counts the ticks after which the hand touches the goal; the
    observations hold only the step's two ends. In between, the hand is put on
    the cubic Hermite curve through its positions and velocities at both ends
    (its velocity is the lower arm's, plus the lower arm's spin times the
    lever from its centre to the hand), and the goal turns by its speed each
    tick. On the steps of a noisy controller this gives the env's reward
    exactly (``tests/test_relabel.py``). It assumes no goal wobble
    (``deviation`` 0, the original task).

    Args:
        states: Observations at the steps' starts, (B, 33).
        next_states: Observations at their ends, (B, 33).
        goal_size: The env's ``goal_size``.

    Returns:
        Rewards (B,), float64: 0.01 for each of the step's ticks with a touch.
    """
    s, s2 = _check_pair(states, next_states)  # in the observations' dtype: float32 from the env is precise enough
    step_time = TICK * TICKS_PER_STEP
    v0, v1 = (step_time * (o[:, _LOWER_VEL] + np.cross(o[:, _LOWER_ANGVEL], o[:, _HAND_POS] - o[:, _LOWER_POS]))
              for o in (s, s2))
    b0, b1, b2, b3 = _HERMITE_BASIS.astype(s.dtype)  # each (ticks, 1, 1)
    hand = b0 * s[:, _HAND_POS] + b1 * v0 + b2 * s2[:, _HAND_POS] + b3 * v1  # (ticks, B, 3)
    goal, speed = s[:, _GOAL_POS], s[:, _GOAL_SPEED]
    turn = np.radians(-_TICKS.astype(s.dtype) * speed)  # (ticks, B): the goal's angle falls by its speed each tick
    cos, sin = np.cos(turn), np.sin(turn)
    gap2 = ((hand[..., 0] - (goal[:, 0] * cos - goal[:, 1] * sin)) ** 2
            + (hand[..., 1] - (goal[:, 0] * sin + goal[:, 1] * cos)) ** 2 + (hand[..., 2] - goal[:, 2]) ** 2)
    touching = (gap2 < touch_distance(goal_size) ** 2).sum(axis=0)
    return REWARD_PER_TICK * touching


def relabel_goals(states: np.ndarray, next_states: np.ndarray, rng: np.random.Generator,
                  achieved_share: float = 0.0, *, goal_size: float = GOAL_SIZE, goal_speed: float = GOAL_SPEED,
                  achieved_spread: float = 0.5, achieved_at: str = "circle",
                  hand_spread: float = HAND_GOAL_SPREAD) -> np.ndarray:
    """Give each step a fresh goal, drawn as a reset draws one; return the steps' new rewards.

    The goal moves on its own, whatever the arm does, so an arm's step paired
    with any goal's step is a step the env could have produced. Each row gets
    a goal at an angle drawn uniformly on its circle, with a speed of
    ``goal_speed * U(-1, 1)`` degrees a tick; in ``next_states`` that goal has
    moved on by one step. A replay buffer can hand this to the learner (see
    ``agent.DDPGConfig.relabel_share``): one arm's episode then teaches about
    many goals, as twenty arms' episodes do. Assumes no goal wobble.

    With ``achieved_share`` above 0, that share of the rows (each row by a coin
    flip) gets its goal near where the hand is, as hindsight experience replay
    puts goals where they were achieved: at the hand's angle about the vertical
    axis plus a Gaussian offset of ``achieved_spread`` radians. Uniform goals
    rarely touch the hand, so most relabelled rows pay 0; these pay whenever
    the hand is near the goal's circle, and teach what a touch is worth.

    With ``achieved_at="hand"`` those goals are put at the hand itself instead:
    the next step's goal at the next hand's horizontal position plus a Gaussian
    offset of ``hand_spread`` on each horizontal axis, at the goals' height, and
    the step's goal one step back along its turn. These pay even while the hand
    is far from the goals' circle (a run whose arm starts out folded gets
    rewards to learn from); their goals lie inside the circle, at positions the
    env never draws, so the critic learns the reward as a function of the
    hand-goal distance rather than of where goals usually are.

    Args:
        states: Observations (B, 33), float; columns 26-28 and 32 are overwritten.
        next_states: The next observations (B, 33); the same columns are overwritten.
        rng: Generator of the goals' angles and speeds.
        achieved_share: Share of the rows whose goal starts near the hand (0: none,
            every goal drawn as a reset draws it).
        goal_size: The env's ``goal_size`` (:func:`goal_relabeller` binds an env's).
        goal_speed: The env's ``goal_speed`` (likewise).
        achieved_spread: Standard deviation of those goals' angle about the hand's, radians
            (``achieved_at="circle"``).
        achieved_at: ``"circle"``: goals near the hand on the goals' circle; ``"hand"``:
            at the hand itself.
        hand_spread: Standard deviation of those goals' offset from the hand on each
            horizontal axis, in Unity units (``achieved_at="hand"``).

    Returns:
        The rewards (B,) of the steps with their new goals (:func:`step_rewards`).
    """
    for name, obs in (("states", states), ("next_states", next_states)):
        if not (isinstance(obs, np.ndarray) and np.issubdtype(obs.dtype, np.floating)):
            raise TypeError(f"{name} must be a float numpy array (its goals are rewritten in place), "
                            f"got {type(obs).__name__} of {getattr(obs, 'dtype', None)}")
    _check_pair(states, next_states)
    n = len(states)
    angle = rng.uniform(0.0, 2 * math.pi, n)
    speed = goal_speed * rng.uniform(-1.0, 1.0, n)  # degrees per tick
    if not 0.0 <= achieved_share <= 1.0:
        raise ValueError(f"achieved_share must be in [0, 1], got {achieved_share!r}")
    if achieved_at not in ACHIEVED_AT:
        raise ValueError(f"achieved_at must be one of {ACHIEVED_AT}, got {achieved_at!r}")
    near = np.zeros(n, dtype=bool)
    if achieved_share > 0:  # drawn after the others, so that share 0 draws the same goals as a plain call
        near = rng.random(n) < achieved_share
        if achieved_at == "circle":
            hand = states[near][:, _HAND_POS]
            angle[near] = np.arctan2(hand[:, 1], hand[:, 0]) + rng.normal(0.0, achieved_spread, int(near.sum()))
    turn = np.radians(TICKS_PER_STEP * speed)  # the goal's angle falls by this over one step
    for obs, a in ((states, angle), (next_states, angle - turn)):
        obs[:, _GOAL_POS] = np.column_stack(
            [GOAL_ORBIT_RADIUS * np.cos(a), GOAL_ORBIT_RADIUS * np.sin(a), np.full(n, GOAL_HEIGHT)])
        obs[:, _GOAL_SPEED] = speed
    if achieved_at == "hand" and near.any():
        xy = next_states[near][:, _HAND_POS][:, :2] + rng.normal(0.0, hand_spread, (int(near.sum()), 2))
        cos_t, sin_t = np.cos(turn[near]), np.sin(turn[near])  # undo one step's turn for the step's own goal
        rows = np.flatnonzero(near)
        next_states[rows, _GOAL_POS.start] = xy[:, 0]
        next_states[rows, _GOAL_POS.start + 1] = xy[:, 1]
        states[rows, _GOAL_POS.start] = cos_t * xy[:, 0] - sin_t * xy[:, 1]
        states[rows, _GOAL_POS.start + 1] = sin_t * xy[:, 0] + cos_t * xy[:, 1]
    return step_rewards(states, next_states, goal_size)


def goal_relabeller(env: gym.Env | gym.vector.VectorEnv, achieved_at: str = "circle") -> Callable[..., np.ndarray]:
    """:func:`relabel_goals` bound to ``env``'s goal size and speed, for a replay buffer to call.

    The result is called as ``relabel(states, next_states, rng, achieved_share)``
    (``agent.Agent``'s ``relabel``), and pays what ``env`` would pay.

    Args:
        env: One of this module's envs (single or vector), wrapped or not.
        achieved_at: Where the goals near the hand go (:func:`relabel_goals`'s argument).

    Raises:
        TypeError: ``env`` is not one of this module's envs.
        ValueError: its goals wobble (``deviation`` > 0): relabelled goals could not follow them.
    """
    task = getattr(env.unwrapped, "task", None)
    if not isinstance(task, ReacherTask):
        raise TypeError(f"goal_relabeller needs a {ENV_ID} env (ReacherEnv or ReacherVectorEnv), "
                        f"got {type(env.unwrapped).__name__}")
    if task.deviation > 0:
        raise ValueError(f"relabel_goals draws goals that do not wobble; this env has deviation {task.deviation}")
    if achieved_at not in ACHIEVED_AT:
        raise ValueError(f"achieved_at must be one of {ACHIEVED_AT}, got {achieved_at!r}")
    return functools.partial(relabel_goals, goal_size=task.goal_size, goal_speed=task.goal_speed,
                             achieved_at=achieved_at)
