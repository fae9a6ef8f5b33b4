"""reacher_env.UnityEnvironment: the course's unityagents API on the MuJoCo arm."""

import gymnasium as gym
import numpy as np
import pytest

import reacher_env
from reacher_env import UnityEnvironment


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
    rng = np.random.default_rng(3)
    actions = np.clip(rng.standard_normal((1200, 3, 4)), -1, 1).astype(np.float32)
    one, single = UnityEnvironment(num_agents=1, seed=7), gym.make(reacher_env.ENV_ID)
    many = UnityEnvironment(num_agents=3, seed=7)
    vec = gym.make_vec(reacher_env.ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    for episode in range(2):  # the second reset continues each generator, in both
        seed = 7 if episode == 0 else None
        info, obs = one.reset()["ReacherBrain"], single.reset(seed=seed)[0]
        infos, vobs = many.reset()["ReacherBrain"], vec.reset(seed=seed)[0]
        np.testing.assert_array_equal(info.vector_observations[0], obs)
        np.testing.assert_array_equal(infos.vector_observations, vobs)
        for t in range(300):
            a = actions[t + 300 * episode]
            info, (obs, reward, *_) = one.step(a[0])["ReacherBrain"], single.step(a[0])
            infos, (vobs, rewards, *_) = many.step(a)["ReacherBrain"], vec.step(a)
            np.testing.assert_array_equal(info.vector_observations[0], obs)
            assert info.rewards == [reward]
            np.testing.assert_array_equal(infos.vector_observations, vobs)
            assert infos.rewards == rewards.tolist()
            np.testing.assert_array_equal(infos.previous_vector_actions, a)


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
    assert first[reacher_env.OBS["goal_speed"]] != 0
    still = env.reset(config={"goal_speed": 0.0})["ReacherBrain"].vector_observations[0]
    goal = reacher_env.OBS["goal_pos"]
    assert still[reacher_env.OBS["goal_speed"]] == 0
    np.testing.assert_array_equal(env.step(np.zeros(4))["ReacherBrain"].vector_observations[0][goal], still[goal])
    assert env.reset()["ReacherBrain"].vector_observations[0][reacher_env.OBS["goal_speed"]] == 0  # it holds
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
