"""unity_env.UnityEnvironment: the course's unityagents API on the MuJoCo arm, in Unity's numbers."""

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import reacher_env
import unity_env
from reacher_env import UnityEnvironment
from unity_env import UNITY_AXES, UNITY_HAND_LOCAL, UNITY_OBS, port_actions, unity_observation


def course_random_episode(env: UnityEnvironment, seed: int) -> tuple[np.ndarray, int, list]:
    """The course notebook's random loop, in our words: reset, random clipped actions until any agent is done."""
    rng = np.random.default_rng(seed)
    brain_name = env.brain_names[0]
    brain = env.brains[brain_name]
    env_info = env.reset(train_mode=True)[brain_name]
    num_agents = len(env_info.agents)
    states = env_info.vector_observations
    assert states.shape == (num_agents, brain.vector_observation_space_size)
    scores, steps = np.zeros(num_agents), 0
    while True:
        actions = np.clip(rng.standard_normal((num_agents, brain.vector_action_space_size)), -1, 1)
        env_info = env.step(actions)[brain_name]
        states, dones = env_info.vector_observations, env_info.local_done
        scores += env_info.rewards
        steps += 1
        if np.any(dones):
            return scores, steps, env_info.max_reached


@pytest.mark.parametrize("num_agents", [1, 20])
def test_the_course_notebooks_random_loop_runs_unchanged(num_agents):
    env = UnityEnvironment(file_name="Reacher_Linux/Reacher.x86_64", num_agents=num_agents)
    brain = env.brains[env.brain_names[0]]
    assert (brain.vector_action_space_size, brain.vector_observation_space_size) == (4, 33)
    assert brain.vector_action_space_type == "continuous" and env.brain_names == ["ReacherBrain"]
    scores, steps, max_reached = course_random_episode(env, seed=0)
    assert steps == reacher_env.MAX_EPISODE_STEPS and scores.shape == (num_agents,) and all(max_reached)
    assert ((scores >= 0) & (scores <= reacher_env.MAX_EPISODE_REWARD)).all()
    with pytest.raises(RuntimeError, match="reset"):  # as Unity: the episode is over until reset()
        env.step(np.zeros((num_agents, 4)))
    again, steps, _ = course_random_episode(env, seed=1)  # a second episode after reset
    assert steps == reacher_env.MAX_EPISODE_STEPS
    env.close()


def test_the_facade_and_gym_make_give_the_same_steps_for_the_same_seed_and_actions():
    """Rewards and dones are the env's; observations are the env's in Unity's numbers; actions are Unity's."""
    rng = np.random.default_rng(3)
    actions = np.clip(rng.standard_normal((1200, 3, 4)), -1, 1).astype(np.float32)
    one, single = UnityEnvironment(num_agents=1, seed=7), gym.make(reacher_env.ENV_ID)
    many = UnityEnvironment(num_agents=3, seed=7)
    vec = gym.make_vec(reacher_env.ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    for episode, steps in enumerate((reacher_env.MAX_EPISODE_STEPS, 200)):  # the second continues each generator
        seed = 7 if episode == 0 else None
        info, obs = one.reset()["ReacherBrain"], single.reset(seed=seed)[0]
        infos, vobs = many.reset()["ReacherBrain"], vec.reset(seed=seed)[0]
        np.testing.assert_array_equal(info.vector_observations, unity_observation(obs[None]))
        np.testing.assert_array_equal(infos.vector_observations, unity_observation(vobs))
        for t in range(steps):
            a = actions[t + 1000 * episode]
            info = one.step(a[0])["ReacherBrain"]
            obs, reward, terminated, truncated, _ = single.step(port_actions(a[0]))
            infos = many.step(a)["ReacherBrain"]
            vobs, rewards, vterminated, vtruncated, _ = vec.step(port_actions(a))
            np.testing.assert_array_equal(info.vector_observations, unity_observation(obs[None]))
            assert info.rewards == [reward] and info.local_done == [terminated or truncated]
            np.testing.assert_array_equal(infos.vector_observations, unity_observation(vobs))
            assert infos.rewards == rewards.tolist() and infos.local_done == (vterminated | vtruncated).tolist()
            np.testing.assert_array_equal(infos.previous_vector_actions, a)
        assert info.local_done == [episode == 0] and infos.max_reached == [episode == 0] * 3
    assert one.global_done is False and many.global_done is False  # mid-episode


# The course notebook's printed first state (udacity/deep-reinforcement-learning,
# p2_continuous-control/Continuous_Control.ipynb, the build's one-agent version), as it printed it.
NOTEBOOK_FIRST_STATE = np.array([
    0.00000000e+00, -4.00000000e+00, 0.00000000e+00, 1.00000000e+00,
    -0.00000000e+00, -0.00000000e+00, -4.37113883e-08, 0.00000000e+00,
    0.00000000e+00, 0.00000000e+00, 0.00000000e+00, 0.00000000e+00,
    0.00000000e+00, 0.00000000e+00, -1.00000000e+01, 0.00000000e+00,
    1.00000000e+00, -0.00000000e+00, -0.00000000e+00, -4.37113883e-08,
    0.00000000e+00, 0.00000000e+00, 0.00000000e+00, 0.00000000e+00,
    0.00000000e+00, 0.00000000e+00, 5.75471878e+00, -1.00000000e+00,
    5.55726671e+00, 0.00000000e+00, 1.00000000e+00, 0.00000000e+00,
    -1.68164849e-01], dtype=np.float32)
ARM = np.r_[0:26, 29:32]  # the arm's parts and the hand's local position: the same at every reset


@pytest.mark.parametrize("num_agents", [1, 20])
@pytest.mark.parametrize("dynamics", sorted(reacher_env.DYNAMICS))
def test_the_reset_observation_is_the_course_notebooks_first_state(num_agents, dynamics):
    env = UnityEnvironment(num_agents=num_agents, seed=5, dynamics=dynamics)
    for _ in range(2):
        states = env.reset(train_mode=True)["ReacherBrain"].vector_observations
        assert states.dtype == np.float32 and states.shape == (num_agents, 33)
        np.testing.assert_array_equal(states[:, ARM], np.broadcast_to(NOTEBOOK_FIRST_STATE[ARM], (num_agents, 29)))
        # The goal's angle and speed are random there and here: its radius and height are not.
        goal = states[:, UNITY_OBS["goal_pos"]]
        np.testing.assert_allclose(np.hypot(goal[:, 0], goal[:, 2]), 8.0, rtol=1e-6)
        np.testing.assert_array_equal(goal[:, 1], -1.0)
        assert np.hypot(*NOTEBOOK_FIRST_STATE[[26, 28]]) == pytest.approx(8.0, rel=1e-6)
        assert (np.abs(states[:, 32]) <= reacher_env.GOAL_SPEED).all()


def test_the_goal_sent_moves_as_unitys_script_moves_it_by_its_speed():
    """``(8 sin a, -1, 8 cos a)``, ``a`` growing by the speed sent each tick, which is the port's draw as it is.

    A proper rotation of the port's frame would send the goal travelling against its speed.
    """
    env = UnityEnvironment(num_agents=20, seed=3)
    before = env.reset()["ReacherBrain"].vector_observations.astype(np.float64)
    port, _ = reacher_env.ReacherVectorEnv(20).reset(seed=3)
    np.testing.assert_array_equal(before[:, 32], port[:, reacher_env.OBS["goal_speed"]][:, 0])
    after = env.step(np.zeros((20, 4)))["ReacherBrain"].vector_observations.astype(np.float64)
    angle = [np.degrees(np.arctan2(s[:, 26], s[:, 28])) for s in (before, after)]
    turned = (angle[1] - angle[0] + 180) % 360 - 180
    assert (before[:, 32] > 0.1).any() and (before[:, 32] < -0.1).any()  # goals going both ways
    np.testing.assert_allclose(turned, reacher_env.TICKS_PER_STEP * before[:, 32], atol=1e-3)
    # The goal's start is a whole degree, as Unity's Random.Range(0, 360).
    np.testing.assert_allclose(angle[0] % 360, np.round(angle[0]) % 360, atol=1e-3)


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``v`` turned by the unit quaternions ``q`` (x, y, z, w), rows of (N, 4) and (N, 3): the usual formula."""
    u, w = q[:, :3], q[:, 3:]
    t = 2 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def unity_numbers_after_random_play(dynamics: str, steps: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Unity's numbers, and the port's hand in Unity's axes, after ``steps`` steps of 5 arms at random full torques."""
    envs = reacher_env.ReacherVectorEnv(5, dynamics=dynamics)
    obs, _ = envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for t in range(steps):
        if t % 10 == 0:
            actions = rng.choice([-1.0, 1.0], (5, 4))
        obs, *_ = envs.step(actions)
    return unity_observation(obs).astype(np.float64), obs[:, reacher_env.OBS["hand_pos"]] @ UNITY_AXES.T


@pytest.mark.parametrize("dynamics", sorted(reacher_env.DYNAMICS))
def test_unitys_numbers_obey_the_right_handed_formulas_with_y_up(dynamics):
    """Positions from the rotations of the rest pose, and velocities as ``w x r``: Unity's formulas, y up."""
    u, hand = unity_numbers_after_random_play(dynamics, steps=40)
    up, low = (u[:, UNITY_OBS[f"{seg}_pos"]] for seg in ("upper_arm", "lower_arm"))
    q_up, q_low = (u[:, UNITY_OBS[f"{seg}_rot"]] for seg in ("upper_arm", "lower_arm"))
    w_up, w_low = (u[:, UNITY_OBS[f"{seg}_angvel"]] for seg in ("upper_arm", "lower_arm"))
    v_up, v_low = (u[:, UNITY_OBS[f"{seg}_vel"]] for seg in ("upper_arm", "lower_arm"))
    assert np.abs(w_up).max() > 1 and np.abs(w_low).max() > 1  # the arms move: the checks below have teeth
    np.testing.assert_allclose(np.linalg.norm(q_up, axis=1), 1, atol=1e-6)
    # At rest local +y points down (180 degrees about x): the segments' centres 4 and 3 along it.
    along = np.array([0.0, 1.0, 0.0])
    elbow = rotate(q_up, np.broadcast_to(7 * along, up.shape))
    np.testing.assert_allclose(up, rotate(q_up, np.broadcast_to(4 * along, up.shape)), atol=1e-4)
    np.testing.assert_allclose(low, elbow + rotate(q_low, np.broadcast_to(3 * along, up.shape)), atol=1e-4)
    np.testing.assert_allclose(hand, low + rotate(q_low, np.broadcast_to(3 * along, up.shape)), atol=1e-4)
    np.testing.assert_array_equal(u[:, UNITY_OBS["hand_local"]], np.broadcast_to(UNITY_HAND_LOCAL, up.shape))
    # The pivot is fixed, so the upper segment's centre moves at w x r; the lower's centre of mass, the build's,
    # lies UNITY_LOWER_COM_SHIFT further along the segment.
    np.testing.assert_allclose(v_up, np.cross(w_up, up), atol=1e-3)
    com = rotate(q_low, np.broadcast_to((3 + unity_env.UNITY_LOWER_COM_SHIFT) * along, up.shape))
    np.testing.assert_allclose(v_low, np.cross(w_up, elbow) + np.cross(w_low, com), atol=1e-3)


@pytest.mark.parametrize(("action", "spin", "moves"), [
    ([1, 0, 0, 0], 7, (2, -1)),    # +X: the right-hand rule turns down (-Y) toward -Z
    ([-1, 0, 0, 0], 7, (2, +1)),
    ([0, 1, 0, 0], 9, (0, +1)),    # +Z: it turns down (-Y) toward +X
    ([0, -1, 0, 0], 9, (0, -1)),
])
def test_a_torque_turns_a_hanging_segment_the_way_unitys_formulas_say(action, spin, moves):
    env = UnityEnvironment(num_agents=1, seed=0)
    env.reset()
    for _ in range(3):
        s = env.step(action)["ReacherBrain"].vector_observations[0]
    sign = np.sign(np.sum(action))
    w = s[7:10]
    assert np.sign(w[spin - 7]) == sign and abs(w[spin - 7]) > 10 * np.abs(np.delete(w, spin - 7)).max()
    axis, direction = moves
    # Its centre, and the lower segment hanging from it, swing that way: y up, the arm still below the pivot.
    assert np.sign(s[axis]) == direction and np.sign(s[13 + axis]) == direction and s[1] < 0
    assert np.sign(s[10 + axis]) == direction  # and its centre's velocity points there


@pytest.mark.parametrize("component", [0, 1])
def test_a_torque_on_the_lower_segment_turns_it_about_its_elbow_by_the_same_rule(component):
    env = UnityEnvironment(num_agents=1, seed=0)
    env.reset()
    action = np.zeros(4)
    action[2 + component] = 1.0
    for _ in range(3):
        s = env.step(action)["ReacherBrain"].vector_observations[0].astype(np.float64)
    spin, axis, direction = (20, 2, -1) if component == 0 else (22, 0, +1)
    assert s[spin] > 0  # positive about +X (or +Z)
    elbow = s[0:3] * 7 / 4  # on the upper segment's line, 7 from the pivot
    assert np.sign(s[13 + axis] - elbow[axis]) == direction


def test_the_conversions_are_pure_and_refuse_bad_input():
    obs, _ = reacher_env.ReacherVectorEnv(2).reset(seed=1)
    kept = obs.copy()
    both = unity_observation(obs)
    np.testing.assert_array_equal(obs, kept)  # obs untouched
    np.testing.assert_array_equal(unity_observation(obs[1]), both[1])  # one row, alone, the same
    np.testing.assert_array_equal(unity_observation(obs.tolist()), both)
    np.testing.assert_array_equal(port_actions([[0.5, -1, 0.25, 2]]), [[-0.5, 1, -0.25, -2]])
    with pytest.raises(ValueError, match=r"shape \(N, 33\) or \(33,\), got shape \(2, 32\)"):
        unity_observation(obs[:, :32])
    with pytest.raises(ValueError, match="numbers"):
        unity_observation([["a"] * 33])
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\), got shape \(3,\)"):
        port_actions([1, 2, 3])
    with pytest.raises(ValueError, match="numbers"):
        port_actions(["a", "b", "c", "d"])


def test_reacher_env_hands_out_the_facade_lazily_and_neither_imports_torch():
    code = ("import sys, reacher_env; assert 'unity_env' not in sys.modules; "
            "from reacher_env import UnityEnvironment, BrainInfo, BrainParameters, UNITY_BRAIN_NAME; "
            "import unity_env; assert UnityEnvironment is unity_env.UnityEnvironment; "
            "assert 'UnityEnvironment' in dir(reacher_env); assert 'torch' not in sys.modules; "
            "import pytest\n"
            "with pytest.raises(AttributeError, match='no attribute'): reacher_env.NoSuchThing")
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
    subprocess.run([sys.executable, "-c", code], check=True, cwd=root, env=env)


def test_actions_come_in_the_courses_shapes_and_bad_ones_name_the_expected_shape():
    env = UnityEnvironment(num_agents=2)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros((2, 4)))
    env.reset()
    a = np.array([[0.5, -0.5, 1.0, 0.0], [0.1, 0.2, 0.3, 0.4]])
    for given in (a, a.ravel().tolist(), a.tolist(), {"ReacherBrain": a}):
        np.testing.assert_array_equal(env.step(given)["ReacherBrain"].previous_vector_actions, a)
    assert env.step(None)["ReacherBrain"].previous_vector_actions.tolist() == [[0.0] * 4] * 2
    with pytest.raises(ValueError, match=r"\(2, 4\) or 8 numbers.*got shape \(4,\)"):
        env.step(np.zeros(4))  # (4,) is one agent's action: two agents need two
    with pytest.raises(ValueError, match="got shape"):
        env.step(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="NaN"):
        env.step([[np.nan, 0, 0, 0], [0, 0, 0, 0]])
    with pytest.raises(ValueError, match="numbers"):
        env.step([["a", "b", "c", "d"]] * 2)
    with pytest.raises(ValueError, match="ReacherBrain"):
        env.step({"OtherBrain": a})
    one = UnityEnvironment(num_agents=1)
    one.reset()
    assert one.step([0.1, 0.2, 0.3, 0.4])["ReacherBrain"].previous_vector_actions.shape == (1, 4)
    with pytest.raises(ValueError, match="num_agents"):
        UnityEnvironment(num_agents=0)
    with pytest.raises(ValueError, match="dynamics"):
        UnityEnvironment(dynamics="bouncy")


def test_the_reset_parameters_change_the_goal_and_unknown_ones_are_refused():
    env = UnityEnvironment(num_agents=1)
    first = env.reset()["ReacherBrain"].vector_observations[0]
    assert first[UNITY_OBS["goal_speed"]] != 0
    still = env.reset(config={"goal_speed": 0.0})["ReacherBrain"].vector_observations[0]
    goal = UNITY_OBS["goal_pos"]
    assert still[UNITY_OBS["goal_speed"]] == 0
    np.testing.assert_array_equal(env.step(np.zeros(4))["ReacherBrain"].vector_observations[0][goal], still[goal])
    assert env.reset()["ReacherBrain"].vector_observations[0][UNITY_OBS["goal_speed"]] == 0  # it holds
    with pytest.raises(ValueError, match="not a reset option"):
        env.reset(config={"gravity": 0.0})
    with pytest.raises(ValueError, match="must be a number"):
        env.reset(config={"goal_size": "big"})


def test_print_shows_the_brain_and_academy_as_unityagents_did():
    env = UnityEnvironment(num_agents=20)
    brain = env.brains["ReacherBrain"]
    fields = dict(line.strip().split(": ", 1) for line in str(brain).splitlines() if ": " in line)
    assert fields["Unity brain name"] == "ReacherBrain"
    assert int(fields["Vector Observation space size (per agent)"]) == brain.vector_observation_space_size == 33
    assert int(fields["Vector Action space size (per agent)"]) == brain.vector_action_space_size == 4
    assert fields["Vector Action space type"] == "continuous"
    text = str(env)
    params = dict(line.strip().split(" -> ") for line in text.splitlines() if " -> " in line)
    assert {k: float(v) for k, v in params.items()} == {"goal_speed": reacher_env.GOAL_SPEED,
                                                         "goal_size": reacher_env.GOAL_SIZE}
    assert str(brain) in text
