"""The learner's probe (benchmarks/diagnose.py): it only reads, and its figures are what they say."""

from __future__ import annotations

import json

import diagnose
import gymnasium as gym
import numpy as np
import pytest

import agent as A
import reacher_env
import relabel as L
import training as T


def short_env(arms: int = 1, steps: int = 60) -> gym.Env | gym.vector.VectorEnv:
    if arms == 1:
        return gym.make(reacher_env.ENV_ID, max_episode_steps=steps)
    return reacher_env.ReacherVectorEnv(num_envs=arms, max_episode_steps=steps)


def small_agent(env, arms: int = 1, **overrides) -> A.Agent:
    cfg = A.DDPGConfig.for_arms(arms, seed=3, warmup=64, batch_size=32, learn_every=5, learn_updates=2,
                                actor_units=(32, 16), critic_units=(32, 16), **overrides)
    return A.Agent(33, 4, cfg, num_arms=arms, relabel=L.goal_relabeller(env))


@pytest.mark.parametrize("arms", [1, 3])
def test_the_probe_changes_nothing_in_the_run(monkeypatch, arms):
    monkeypatch.setattr(diagnose, "FIXED_AFTER", 100)
    env = short_env(arms)
    plain = T.train(env, small_agent(env, arms), 6, checkpoint_dir=None, progress=False)
    env = short_env(arms)
    watched, probe = diagnose.diagnosed_train(env, small_agent(env, arms), 6, checkpoint_dir=None, progress=False)
    assert watched.scores == plain.scores
    assert all(len(v) == 6 for v in probe.figures.values())


def test_the_figures_are_what_they_say(monkeypatch):
    monkeypatch.setattr(diagnose, "FIXED_AFTER", 100)
    env = short_env()
    result, probe = diagnose.diagnosed_train(env, small_agent(env), 5, checkpoint_dir=None, progress=False)
    f = probe.figures
    # An episode paid something exactly when its score is above 0; the paid share is the score's ticks.
    assert f["any_reward"] == [float(s > 0) for s in result.scores]
    for share, score in zip(f["reward_steps"], result.scores, strict=True):
        assert share <= score / reacher_env.REWARD_PER_TICK / 60 + 1e-9  # a paid step pays at least one tick
        assert (share > 0) == (score > 0)
    for name in ("actor_at_bounds", "played_at_bounds", "reward_steps"):
        assert all(0.0 <= v <= 1.0 for v in f[name])
    # The hand moves above and below nothing in particular, but it stays within the arm's reach of the pivot.
    assert all(abs(h - reacher_env.GOAL_HEIGHT) < 2 * reacher_env.GOAL_ORBIT_RADIUS for h in f["hand_height"])
    # Before FIXED_AFTER rows the fixed-batch figures are undefined; after, finite, one critic each of two.
    first = next(i for i, n in enumerate(np.cumsum([60] * 5)) if n >= 100)
    assert all(np.isnan(f["q1_stored"][: first]))
    assert np.isfinite(f["q1_stored"][first:]).all() and np.isfinite(f["q2_policy"][first:]).all()
    assert (np.array(f["grad_critic"][first:]) > 0).all() and (np.array(f["grad_actor"][first:]) > 0).all()
    # Relabelled rows are counted once learning starts (warmup 64 rows: within the second episode).
    assert np.isnan(f["relabel_reward_rate"][0]) and np.isfinite(f["relabel_reward_rate"][1:]).all()
    json.dumps(probe.entry(), allow_nan=False)  # NaN becomes None: the entry is plain JSON


def test_the_fixed_batch_is_drawn_once(monkeypatch):
    monkeypatch.setattr(diagnose, "FIXED_AFTER", 100)
    env = short_env()
    _, probe = diagnose.diagnosed_train(env, small_agent(env), 4, checkpoint_dir=None, progress=False)
    fixed = probe.fixed
    probe.close_episode()
    assert probe.fixed is fixed


def test_window_shares():
    assert diagnose.window_shares([0, 1, 1, 0], window=2) == [0.0, 0.5, 1.0, 0.5]


def test_a_run_lands_with_its_figures(tmp_path, monkeypatch):
    monkeypatch.setattr(diagnose, "FIXED_AFTER", 100)
    path = tmp_path / "results.json"
    diagnose.main(["--seeds", "4", "--episodes", "3", "--label", "_t", "--results", str(path),
                   "--set", "batch_size=32", "warmup=64", "actor_units=(32, 16)", "critic_units=(32, 16)"],
                  make=lambda arms, dynamics: short_env(arms, steps=50))
    entry = json.loads(path.read_text())["diagnose/1arm_t/seed4"]
    assert entry["episodes_run"] == 3 and entry["seed"] == 4
    assert sorted(entry["diagnostics"]) == sorted(diagnose.FIGURES)
    assert all(len(v) == 3 for v in entry["diagnostics"].values())
    assert entry["overrides"]["critic_units"] == [32, 16]


def test_the_summary_averages_each_window():
    entry = {"seed": 7, "solved_episode": None, "scores": [1.0, 3.0, 5.0],
             "diagnostics": {name: [0.5, None, 1.0] for name in diagnose.FIGURES}}
    table = diagnose.summary_table([entry], windows=((1, 2), (3, 10), (11, 20)))
    rows = [line.split(" | ") for line in table.splitlines()[2:]]
    assert len(rows) == 2  # the window past the run's end is left out
    assert rows[0][1] == "1-2" and rows[0][2] == "2.00"  # scores 1 and 3
    columns = list(diagnose.SUMMARY)
    assert rows[0][2 + columns.index("any_reward")] == "50%"  # None is left out of the mean
    assert rows[1][1] == "3-3" and rows[1][2 + columns.index("q1_policy")] == "1"
