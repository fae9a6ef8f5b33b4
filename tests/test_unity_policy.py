"""benchmarks/unity_policy.py: its plumbing, on a fresh network of the Unity actor's shape (not the real one)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
import unity_policy

import reacher_env
import results
import unity_env


def saved_actor(tmp_path, seed: int = 0, drop=("bn1.num_batches_tracked",), change=None):
    """A fresh actor with made-up BatchNorm statistics, saved as the Unity checkpoint is (no num_batches_tracked)."""
    torch.manual_seed(seed)
    actor = unity_policy.UnityActor()
    with torch.no_grad():
        actor.bn1.running_mean.uniform_(-1, 1)
        actor.bn1.running_var.uniform_(0.5, 2)
    state = {k: v for k, v in actor.state_dict().items() if k not in drop}
    state.update(change or {})
    path = tmp_path / "actor.pth"
    torch.save(state, path)
    return actor.eval(), path


def test_the_actor_loads_strictly_tolerating_only_the_missing_batch_count(tmp_path):
    actor, path = saved_actor(tmp_path)
    loaded = unity_policy.load_actor(path)
    assert not loaded.training  # eval: the BatchNorm uses its running statistics
    states = torch.randn(20, 33)
    with torch.no_grad():
        torch.testing.assert_close(loaded(states), actor(states), rtol=0, atol=0)
        assert loaded(states[:1]).shape == (1, 4)  # one state alone: eval mode, no batch statistics
    _, path = saved_actor(tmp_path, drop=("bn1.num_batches_tracked", "fc1.bias"))
    with pytest.raises(ValueError, match=r"missing \['fc1.bias'\]"):
        unity_policy.load_actor(path)
    _, path = saved_actor(tmp_path, change={"fc4.weight": torch.zeros(1)})
    with pytest.raises(ValueError, match=r"unexpected \['fc4.weight'\]"):
        unity_policy.load_actor(path)
    _, path = saved_actor(tmp_path, change={"fc1.weight": torch.zeros(400, 34)})
    with pytest.raises(ValueError, match=r"fc1.weight \(400, 34\) \(expected \(400, 33\)\)"):
        unity_policy.load_actor(path)
    torch.save([1, 2], path)
    with pytest.raises(ValueError, match="expected a state_dict"):
        unity_policy.load_actor(path)


def test_the_benchmark_plays_through_the_facade_and_records_each_dynamics(tmp_path, capsys):
    _, path = saved_actor(tmp_path)
    out = tmp_path / "results.json"
    unity_policy.main(["--actor", str(path), "--results", str(out), "--arms", "2", "--episodes", "2"])
    data, printed = json.loads(out.read_text()), capsys.readouterr().out
    assert sorted(data) == [f"transfer/{d}" for d in sorted(reacher_env.DYNAMICS)]
    for dynamics in reacher_env.DYNAMICS:
        entry = data[f"transfer/{dynamics}"]
        assert entry["command"].startswith("python benchmarks/unity_policy.py --actor")
        assert results.kind_problems(entry) == [] and entry["kind"] == "transfer" and entry["map"] == "facade"
        scores = np.array(entry["scores"])
        assert scores.shape == (2, 2) and ((scores >= 0) & (scores <= reacher_env.MAX_EPISODE_REWARD)).all()
        assert entry["mean"] == pytest.approx(scores.mean(), abs=0.01)
        assert entry["actor_sha256"] == unity_policy.sha256(path) and entry["default"] == (
            dynamics == reacher_env.DEFAULT_DYNAMICS)
        assert f"transfer/{dynamics}: mean score {entry['mean']:.2f}" in printed
    # The same actor, seed and dynamics play the same episodes.
    actor = unity_policy.load_actor(path)
    np.testing.assert_array_equal(unity_policy.play(actor, "damped", arms=2, episodes=2).round(2),
                                  np.array(data["transfer/damped"]["scores"]))


def test_the_probes_reflection_is_the_facades_map_and_the_others_differ_from_it():
    envs = reacher_env.ReacherVectorEnv(4)
    obs, _ = envs.reset(seed=2)
    for _ in range(20):
        obs, *_ = envs.step(np.full((4, 4), 0.7))
    reflection = unity_policy.MAPS["reflection"]
    np.testing.assert_array_equal(unity_policy.convert(obs, reflection), unity_env.unity_observation(obs))
    actions = np.random.default_rng(0).uniform(-1, 1, (4, 4))
    np.testing.assert_array_equal(unity_policy.convert_actions(actions, reflection), unity_env.port_actions(actions))
    for name, frame in unity_policy.MAPS.items():
        if frame is not None and name != "reflection":
            assert not np.allclose(unity_policy.convert(obs, frame), unity_env.unity_observation(obs)), name


def test_the_map_probe_records_under_its_own_key(tmp_path):
    _, path = saved_actor(tmp_path)
    out = tmp_path / "results.json"
    unity_policy.main(["--actor", str(path), "--results", str(out), "--arms", "1", "--episodes", "1",
                       "--dynamics", "damped", "--map", "facade", "rotation"])
    data = json.loads(out.read_text())
    assert sorted(data) == ["transfer/damped", "transfer_map/rotation/damped"]
    assert data["transfer_map/rotation/damped"]["map"] == "rotation" and data["transfer/damped"]["map"] == "facade"
