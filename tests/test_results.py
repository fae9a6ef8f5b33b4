"""Tests of results.py (provenance, the results file) and of the sweep's summary."""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import course
import numpy as np
import pytest
import records
import report_rows

import agent as A
import results
import training as T

ROOT = Path(__file__).resolve().parent.parent


def test_provenance_names_command_commit_date_and_machine():
    import torch

    p = results.provenance("python x.py --seed 3")
    assert set(p) == set(results.PROVENANCE) and p["command"] == "python x.py --seed 3"
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", p["commit"])
    assert re.fullmatch(r"\d{4}-\d\d-\d\d", p["date"])
    assert p["cpu"] and p["cores"] >= 1 and p["threads"] == torch.get_num_threads() and p["torch"] == torch.__version__
    assert results.machine_info(p) == results.machine_info() == \
        f"{p['cpu']}, {p['cores']} cores, torch {p['torch']} with {p['threads']} threads"


def test_provenance_records_the_commit_the_process_started_on(monkeypatch):
    """A commit made while a run goes on must not become the run's recorded commit."""
    started = results.provenance("cmd")["commit"]
    monkeypatch.setattr(results, "git_commit", lambda root=results.ROOT: "0" * 40)  # HEAD moved on since
    assert results.provenance("cmd")["commit"] == started == results.LOADED_COMMIT


def probe_entry(**fields) -> dict:
    """An entry of the ``dynamics`` kind, with its provenance, ``fields`` over it."""
    return {"kind": "dynamics", "dynamics": "damped", "eval_seed": 0, "policies": {}, **results.provenance("cmd"),
            **fields}


def test_save_result_refuses_an_entry_not_of_its_kinds_fields_and_keeps_other_keys(tmp_path):
    path = tmp_path / "r.json"
    results.save_result(path, "a", probe_entry(eval_seed=1))
    bad = {"no provenance": ({k: v for k, v in probe_entry().items() if k != "commit"}, "lacks 'commit'"),
           "a field missing": ({k: v for k, v in probe_entry().items() if k != "policies"}, "lacks 'policies'"),
           "a field of no kind": (probe_entry(colour="red"), "'colour' is no field"),
           "no kind": ({k: v for k, v in probe_entry().items() if k != "kind"}, "kind None"),
           "an unknown kind": (probe_entry(kind="colours"), "kind 'colours'")}
    for name, (entry, message) in bad.items():
        with pytest.raises(ValueError, match=message):
            results.save_result(path, name, entry)
    results.save_result(path, "c", probe_entry(eval_seed=3))
    data = json.loads(path.read_text())
    assert set(data) == {"a", "c"} and data["a"]["eval_seed"] == 1
    assert not list(tmp_path.glob("*.tmp"))


def test_every_entry_of_a_kind_has_that_kinds_fields():
    """The audit's check (``results.kind_problems``) fails on an entry of any kind that lacks one of its fields."""
    result = T.TrainResult(scores=[1.0], means=[1.0], times=[1.0], wall_time=1.0)
    entries = {"run": results.run_entry(result, A.DDPGConfig(), seed=0, arms=1, budget=1, dynamics="damped",
                                        command="x")}
    for kind, fields in results.KINDS.items():
        entry = entries.get(kind) or {"kind": kind, **dict.fromkeys(fields, 0), **results.provenance("x")}
        assert results.kind_problems(entry) == [], kind
        for name in (*fields, *results.PROVENANCE):
            lacking = {k: v for k, v in entry.items() if k != name}
            assert results.kind_problems(lacking) == [f"a {kind} entry lacks {name!r}"], (kind, name)


def test_train_result_entry_is_plain_json():
    r = T.TrainResult(scores=[1.234, 2.0], means=[1.234, 1.617], times=[60.0, 120.0], solved_episode=None,
                      wall_time=120.0, selection=[(10, 3.456)])
    e = r.to_entry()
    assert e["scores"] == [1.23, 2.0] and e["minutes"] == [1.0, 2.0] and e["wall_minutes"] == 2.0
    assert e["solved_minutes"] is None and e["best_mean100"] == 1.62 and e["selection"] == [[10, 3.46]]
    json.dumps(e)


def run(seed, solved, minutes=None):
    return {"seed": seed, "solved_episode": solved, "solved_minutes": minutes, "eval_mean": 30.0 + seed,
            "wall_minutes": 10.0, "budget": 200}


def test_sweep_counts_an_unsolved_run_as_beyond_the_budget():
    s = records.summarise([run(0, 120, 8.0), run(1, 130, 9.0), run(2, None), run(3, None), run(4, None)])
    assert s["solved"] == 2 and s["runs"] == 5
    assert math.isinf(s["median_episodes"]) and math.isinf(s["worst_episodes"]) and math.isinf(s["median_minutes"])
    row = records.summary_row("x", s)
    assert row == "| x | 2/5 | > budget | > budget | > budget | 32.00 |"
    s = records.summarise([run(0, 120, 8.0), run(1, 130, 9.0), run(2, None)])
    assert s["median_episodes"] == 130 and s["median_minutes"] == 9.0 and math.isinf(s["worst_episodes"])


FAKE_SEED_RUN = """
import signal, sys, time
seed = sys.argv[sys.argv.index("--seeds") + 1]
out = sys.argv[sys.argv.index("--out") + 1]
def stop(*_):
    open(f"{out}/stopped{seed}", "w").close()
    sys.exit(1)
signal.signal(signal.SIGTERM, stop)
open(f"{out}/started{seed}", "w").close()
time.sleep(60)
"""


def test_a_killed_sweep_stops_its_running_seeds_and_starts_no_more(tmp_path):
    """SIGTERM to the sweep reaches the seeds still running (they record what they have), none is orphaned."""
    import signal
    import subprocess
    import time

    script = tmp_path / "fake_bench.py"
    script.write_text(FAKE_SEED_RUN)
    code = ("import sweep; "
            f"sweep.run_seeds([0, 1, 2], 2, ['--out', {str(tmp_path)!r}], script={str(script)!r})")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT / "benchmarks")  # -c imports from its cwd
    deadline = time.monotonic() + 30
    while not all((tmp_path / f"started{s}").exists() for s in (0, 1)):
        assert time.monotonic() < deadline, "the sweep did not start two seeds"
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) != 0
    assert (tmp_path / "stopped0").exists() and (tmp_path / "stopped1").exists()
    assert not (tmp_path / "started2").exists()


def test_the_reproduction_table_gives_the_trailing_mean_at_an_episode_or_a_dash():
    import report_tables as rt

    # the trailing mean at an episode, "-" where the run stopped before it (solved or short)
    assert rt._mean_at(T.trailing_means([0.0] * 50 + [3.0] * 150), 200) == "3.00"
    assert rt._mean_at(T.trailing_means([3.0] * 150), 200) == "-"


def test_paired_table_puts_each_seed_in_one_row_and_marks_a_seed_a_configuration_did_not_run():
    import report_tables

    data = {"a/seed10": dict(run(10, 110), episodes_run=110, best_mean100=30.1),
            "a/seed2": dict(run(2, 120), episodes_run=120, best_mean100=30.0),
            "b/seed10": dict(run(10, None), episodes_run=200, best_mean100=15.52),
            "b/seed2": dict(run(2, 121), episodes_run=121, best_mean100=30.0)}
    Row = report_tables.Row
    table = report_tables.paired_table(data, [Row("A", ["a/seed10", "a/seed2"]), Row("B", ["b/seed2", "b/seed10"]),
                                              Row("C", ["c/seed2"])])
    assert table.splitlines() == [
        "| seed | A | B | C |", "|---|---|---|---|",
        "| 2 | solved at 120 | solved at 121 | - |",
        "| 10 | solved at 110 | not in 200 (best trailing mean 15.52) | - |"]


def test_budget_affords_whole_episodes_and_its_variants_are_valid_configs():
    import speed

    assert speed.affordable(3.75, 8.0) == 128 and speed.affordable(3.76, 8.0) == 127
    with pytest.raises(ValueError, match="seconds an episode must be > 0"):
        speed.affordable(0.0, 8.0)
    assert speed.VARIANTS["the default"] == {}
    for arms in (1, 20):
        default = A.DDPGConfig.for_arms(arms)
        configs = {name: A.DDPGConfig.for_arms(arms, **fields) for name, fields in speed.VARIANTS.items()}
        # a misspelt field or a bad value raises above; a variant's name says what its config is
        assert configs["the default"] == default
        for name, cfg in configs.items():
            schedule = re.search(r"(\d+) updates of batch (\d+) every (\d+) steps", name)
            if schedule:
                assert (cfg.learn_updates, cfg.batch_size, cfg.learn_every) == tuple(map(int, schedule.groups())), name
            units = re.search(r"networks (\d+)/(\d+)", name)
            expected = tuple(map(int, units.groups())) if units else default.actor_units
            assert cfg.actor_units == cfg.critic_units == expected, name
    one = A.DDPGConfig()
    assert speed.VARIANTS["15 updates of batch 128 every 10 steps"] == dict(
        learn_updates=one.learn_updates, batch_size=one.batch_size)


def test_sweep_table_names_the_cpu_of_each_row_and_counts_runs_per_cpu_where_they_differ():
    import report_tables

    amd, xeon = "AMD EPYC", "Intel(R) Xeon(R) Processor"
    assert report_tables.cpu_name(amd) == "AMD EPYC" and report_tables.cpu_name(xeon) == "Intel Xeon"
    data = {f"a/seed{i}": dict(run(i, 120 + i, 10.0), cpu=amd) for i in range(2)}
    data.update({"b/seed0": dict(run(0, 130, 5.0), cpu=xeon), "b/seed1": dict(run(1, 140, 6.0), cpu=amd),
                 "b/seed2": dict(run(2, 150, 7.0), cpu=amd)})
    Row = report_tables.Row
    rows = report_tables.sweep_table(data, [Row("A", ["a/seed0", "a/seed1"]),
                                            Row("B", ["b/seed0", "b/seed1", "b/seed2"])]).splitlines()
    assert rows[0].endswith("| greedy eval | machine |") and rows[1].count("|") == rows[0].count("|")
    assert rows[2].endswith("| AMD EPYC |") and rows[2].count("|") == rows[0].count("|")
    assert rows[3].endswith("| AMD EPYC (2), Intel Xeon (1) |")


def test_the_report_reproduction_puts_the_templates_quirks_back():
    """reproduce_report's agent: uniform OU increments, fan-out init, the time limit terminal, the report's settings."""
    import gymnasium as gym
    import numpy as np
    import reproduce_report as rr
    import torch

    import reacher_env

    agent = rr.template_agent("table", seed=3)
    cfg = agent.config
    assert (cfg.learn_every, cfg.ou_sigma) == (4, 0.01) and cfg.learn_updates == 20 and not cfg.normalize_obs
    assert cfg == A.DDPGConfig.report(seed=3, learn_every=4, ou_sigma=0.01)
    noise = rr.UniformOUNoise((4,), seed=0, sigma=0.2)
    draws = np.array([noise.sample() for _ in range(2000)])
    assert draws[500:].mean() > 0.5  # increments in [0, 1): the mean drifts to sigma * 0.5 / theta, about 0.67
    fc2 = agent.actor.fc2  # 256 -> 128: the template's bound is 1/sqrt(128), not 1/sqrt(256)
    assert fc2.weight.abs().max() > 1 / np.sqrt(256) and fc2.weight.abs().max() <= 1 / np.sqrt(128)
    assert torch.equal(agent.actor.fc1.weight, agent.actor_target.fc1.weight)
    assert torch.equal(agent.critics.w2s, agent.critic_targets.w2s)
    env = rr.TimeLimitIsTerminal(gym.make(reacher_env.ENV_ID, max_episode_steps=3))
    env.reset(seed=0)
    ends = [env.step(np.zeros(4, np.float32))[2:4] for _ in range(3)]
    assert ends == [(False, False), (False, False), (True, False)]  # the cut reported as a termination


def test_the_reproductions_probes_change_one_thing_each_and_name_it_in_the_key():
    """reproduce_report's probes: the original's constant hand columns, another touch radius or goal motion."""
    import numpy as np
    import reproduce_report as rr

    import reacher_env

    assert rr.run_key("text", 0) == "reproduce/text/seed0"
    assert rr.run_key("text", 1, dynamics="unity") == "reproduce/text_unity/seed1"
    assert rr.run_key("table", 2, hand_obs="segment") == "reproduce/table_hand_segment/seed2"
    assert rr.run_key("text", 0, goal_size=10.0, goal_speed=0.0) == "reproduce/text_goal_size10_goal_speed0/seed0"
    hand = reacher_env.OBS["hand_pos"]
    rest = np.r_[0:hand.start, hand.stop:reacher_env.OBS_SIZE]
    ours, original = rr.template_env(), rr.template_env(hand_obs="segment")
    a, b = ours.reset(seed=4)[0], original.reset(seed=4)[0]
    action = np.full(4, 0.7, np.float32)
    for _ in range(5):
        np.testing.assert_array_equal(a[rest], b[rest])  # the same arm and goal: only the hand's columns differ
        assert b[hand].tolist() == [0.0, 1.0, 0.0] and np.linalg.norm(a[hand]) > 1
        a, b = ours.step(action)[0], original.step(action)[0]
    still = rr.template_env(goal_size=10.0, goal_speed=0.0)
    first = still.reset(seed=4)[0]
    assert still.unwrapped.task.goal_size == 10.0 and first[reacher_env.OBS["goal_speed"]] == 0.0
    goal = reacher_env.OBS["goal_pos"]
    np.testing.assert_array_equal(still.step(action)[0][goal], first[goal])  # a goal that does not move
    with pytest.raises(ValueError, match="hand_obs must be"):
        rr.template_env(hand_obs="elbow")


def test_the_course_recipes_are_the_template_with_the_benchmark_pages_amendments():
    """reproduce_report's course recipes: the template's fields, 20 arms for the benchmark, and each noise."""
    import numpy as np
    import reproduce_report as rr

    template = rr.template_agent("template", seed=1)
    cfg = template.config
    assert (cfg.actor_units, cfg.critic_units, cfg.lr_actor, cfg.lr_critic) == ((400, 300), (400, 300), 1e-4, 1e-3)
    assert (cfg.learn_every, cfg.learn_updates, cfg.critic_grad_clip, cfg.ou_sigma) == (1, 1, 0.0, 0.2)
    assert template.num_arms == 1 and isinstance(template.noise, rr.UniformOUNoise)
    bench = rr.template_agent("benchmark", seed=1)
    assert bench.num_arms == 20 and (bench.config.learn_every, bench.config.learn_updates) == (20, 10)
    assert bench.config.critic_grad_clip == 1.0 and bench.config.buffer_size == 100_000
    assert bench.config == A.DDPGConfig(**{**course.TEMPLATE, "learn_every": 20, "learn_updates": 10,
                                           "critic_grad_clip": 1.0}, seed=1)
    per_arm = np.array([bench.noise.sample() for _ in range(300)])  # (T, 20, 4): Gaussian, one process an arm
    assert per_arm.shape == (300, 20, 4) and abs(per_arm[100:].mean()) < 0.05 and per_arm[-1].std() > 0.1
    shared = rr.template_agent("benchmark_template_noise", seed=1)
    draws = np.array([shared.noise.sample() for _ in range(300)])
    assert (draws == draws[:, :1]).all()  # one draw added to every arm alike
    assert draws[100:].mean() > 0.5  # the template's uniform increments drift up, to about 0.67
    states = np.zeros((20, 33), np.float32)
    acts = shared.act(states)
    assert acts.shape == (20, 4) and (acts == acts[:1]).all()
    assert rr.run_key("benchmark_template_noise", 2, dynamics="unity") == \
        "reproduce/benchmark_template_noise/unity/seed2"
    assert rr.quirks("benchmark")[0].startswith("Gaussian") and rr.quirks("template")[0].startswith("uniform")


def test_the_per_arm_recipe_with_unity_numbers_meets_the_arm_as_the_facade_sends_it():
    """``--variant benchmark_per_arm --numbers unity``: 200 updates a phase, and the facade's observations."""
    import numpy as np
    import reproduce_report as rr

    import unity_env

    per_arm = rr.template_agent("benchmark_per_arm", seed=1).config
    assert (per_arm.learn_every, per_arm.learn_updates) == (20, 10 * 20)  # 10 updates for each of 20 arms
    assert rr.run_key("benchmark_per_arm", 0, dynamics="physx", numbers="unity") == \
        "reproduce/benchmark_per_arm_unity_numbers/physx/seed0"
    wrapped = rr.template_env(arms=20, numbers="unity", dynamics="physx")
    facade = unity_env.UnityEnvironment(num_agents=20, seed=3, dynamics="physx")
    obs = wrapped.reset(seed=3)[0]
    info = facade.reset()["ReacherBrain"]
    actions = np.random.default_rng(0).uniform(-1, 1, (20, 4))
    for _ in range(3):  # Unity's actions in, Unity's numbers out: the same arms, step by step
        np.testing.assert_array_equal(obs, info.vector_observations)
        obs, rewards, *_ = wrapped.step(actions)
        info = facade.step(actions)["ReacherBrain"]
        np.testing.assert_array_equal(rewards, info.rewards)
    np.testing.assert_array_equal(obs, info.vector_observations)
    with pytest.raises(ValueError, match="numbers must be"):
        rr.template_env(arms=20, numbers="mirror")
    with pytest.raises(ValueError, match="runs 20 arms"):
        rr.template_env(numbers="unity")
    with pytest.raises(ValueError, match="unknown variant"):
        rr.template_agent("pendulum", seed=0)


def test_the_vector_reproduction_reports_each_arms_time_limit_as_terminal():
    import numpy as np
    import reproduce_report as rr

    import reacher_env

    envs = rr.template_env(arms=3)
    envs.reset(seed=0)
    for _ in range(reacher_env.MAX_EPISODE_STEPS - 1):
        _, _, terminated, truncated, _ = envs.step(np.zeros((3, 4), np.float32))
        assert not terminated.any() and not truncated.any()
    _, _, terminated, truncated, _ = envs.step(np.zeros((3, 4), np.float32))
    assert terminated.all() and not truncated.any()


def test_run_entry_is_the_one_writer_of_a_runs_record():
    result = T.TrainResult(scores=[1.0, 2.0], means=[1.0, 1.5], times=[1.0, 2.0], wall_time=2.0)
    cfg = A.DDPGConfig(seed=3)
    entry = results.run_entry(result, cfg, seed=3, arms=1, budget=200, dynamics="damped", command="python x.py",
                              evaluation=np.array([30.0, 32.0]), eval_weights="final", eval_seed=10_000, preset="ddpg")
    assert (entry["seed"], entry["arms"], entry["budget"], entry["dynamics"], entry["preset"]) == (3, 1, 200, "damped",
                                                                                                "ddpg")
    assert entry["config"]["seed"] == 3 and entry["scores"] == [1.0, 2.0] and entry["command"] == "python x.py"
    assert (entry["eval_mean"], entry["eval_std"], entry["eval_episodes"], entry["eval_weights"]) == (31.0, 1.0, 2,
                                                                                                    "final")
    assert all(entry[name] for name in results.PROVENANCE) and results.kind_problems(entry) == []
    json.dumps(entry)  # plain JSON
    with pytest.raises(ValueError, match="eval_weights"):
        results.run_entry(result, cfg, seed=3, arms=1, budget=200, dynamics="damped", command="x",
                          evaluation=np.array([1.0]), eval_weights="best", eval_seed=0)
    no_eval = results.run_entry(result, cfg, seed=3, arms=1, budget=200, dynamics="damped", command="x")
    assert set(no_eval) == set(entry) and no_eval["eval_mean"] is None and no_eval["eval_weights"] is None
    with pytest.raises(TypeError, match="colour"):  # a field of no kind: the record is closed
        results.run_entry(result, cfg, seed=3, arms=1, budget=200, dynamics="damped", command="x", colour="red")


@pytest.mark.audit
def test_every_greedy_evaluation_names_the_weights_it_scored():
    data = json.loads((ROOT / "results.json").read_text())
    evaluated = {k: e for k, e in data.items() if k != "archive" and e["kind"] == "run" and e["eval_mean"] is not None}
    assert evaluated and all(e["eval_weights"] in results.EVAL_WEIGHTS for e in evaluated.values())
    assert evaluated["notebook"]["eval_weights"] == "checkpoint"
    assert all(e["eval_weights"] == "final" for k, e in evaluated.items() if "bench_solve" in e["command"])


def test_the_choice_rule_counts_unsolved_runs_at_the_budget_and_needs_the_share_and_the_seeds():

    def entry(seed, solved, minutes, episodes=200):
        return dict(run(seed, solved, minutes), episodes_run=episodes, wall_minutes=episodes * 0.05,
                    cpu="AMD EPYC", eval_mean=30.0)

    # unsolved at the whole budget: its own minutes when it ran out, scaled up when it stopped early
    assert list(records.minutes_to_solve([entry(0, 150, 7.0), entry(1, None, None), entry(2, None, None, 100)])) \
        == [7.0, 10.0, 10.0]
    rows = [report_rows.Row(name, [f"{name}/seed{s}" for s in range(20)]) for name in ("slow", "fast", "flaky", "few")]
    data = {}
    for s in range(20):
        data[f"slow/seed{s}"] = entry(s, 150, 12.0 + s * 0.1)  # all solve, slowly
        data[f"fast/seed{s}"] = entry(s, 150, 6.0 + s * 0.1) if s else entry(s, None, None)  # 19 of 20 solve
        data[f"flaky/seed{s}"] = entry(s, 100, 3.0) if s > 1 else entry(s, None, None)  # 18 of 20: under 95%
    data.update({f"few/seed{s}": entry(s, 100, 1.0) for s in range(4)})  # fast, but 4 seeds only
    picked = {c["row"].name: c for c in report_rows.choice(data, rows)}
    assert [picked[n]["eligible"] for n in ("slow", "fast", "flaky", "few")] == [True, True, False, False]
    assert picked["fast"]["chosen"] and not picked["slow"]["chosen"]
    assert picked["fast"]["share"] == 0.95 and len(picked["few"]["runs"]) == 4
    # the fast row's 90th percentile reaches its unsolved run's budget minutes (10.0) only through the top 10%
    assert picked["fast"]["minutes"] == pytest.approx(np.percentile([10.0] + [6.0 + s * 0.1 for s in range(1, 20)], 90))


def test_unsolved_runs_split_into_never_learnt_and_cut_off_at_the_threshold():
    runs = [{"solved_episode": 150, "best_mean100": 30.2},
            {"solved_episode": None, "best_mean100": records.NEVER_LEARNT_BELOW - 0.01},
            {"solved_episode": None, "best_mean100": records.NEVER_LEARNT_BELOW},
            {"solved_episode": None, "best_mean100": 0.5},
            {"solved_episode": None, "best_mean100": 29.9}]
    assert records.unsolved_kinds(runs) == (2, 2)
    assert records.unsolved_kinds(runs[:1]) == (0, 0)


def test_seeds_read_as_ranges_where_three_or_more_run_on():

    def text(*seeds: int) -> str:
        return records.seeds_text([{"seed": s} for s in seeds])

    assert text(4, 0, 1, 2, 3) == "0-4"
    assert text(0, 1) == "0, 1"
    assert text(*range(14), *range(100, 120)) == "0-13, 100-119"
    assert text(100, 101, 102, 103, 107) == "100-103, 107"
    assert text(0, 1, 3, 5, 6, 7) == "0, 1, 3, 5-7"


def test_thread_counts_read_as_a_sentence_says_them():
    import report_tables as rt

    assert rt._threads(1) == "1 thread" and rt._threads(2) == "2 threads"


def test_the_headline_gives_a_row_on_several_machines_its_cost_on_each():
    """Minutes compare only within one machine: a row mixing CPUs gets seconds and minutes per CPU, not pooled."""
    import report_tables as rt

    def entry(seed, cpu, minutes):
        return dict(run(seed, 100, minutes), episodes_run=100, wall_minutes=minutes, best_mean100=30.1,
                    cpu=cpu)

    data = {f"r/seed{s}": entry(s, "AMD EPYC", 20.0) for s in range(3)}
    data.update({f"r/seed{s}": entry(s, "Intel(R) Xeon(R) Processor", 10.0) for s in range(3, 5)})
    one = {k: v for k, v in data.items() if "EPYC" in v["cpu"]}
    mixed, single = report_rows.Row("mixed", list(data)), report_rows.Row("one", list(one))
    cells = [line.split(" | ") for line in rt.aggregate_table(data, [mixed, single]).splitlines()[2:]]
    assert cells[0][-3:] == ["12.00; 6.00", "20.0; 10.0", "AMD EPYC (3 runs); Intel Xeon (2 runs) |"]
    assert cells[1][-3:] == ["12.00", "20.0", "AMD EPYC |"]


def test_criterion_b_compares_the_window_seed_by_seed_and_skips_runs_cut_before_its_end():
    """Issue 48's (b): physx beats damped on episodes 41-60's mean, seed by seed; a stopped run counts for neither."""
    import report_tables as rt

    def run(seed: int, level: float, episodes: int = 60) -> dict:
        return {"seed": seed, "scores": [0.0] * 40 + [level] * (episodes - 40), "commit": "0" * 40}

    key = "reproduce/benchmark_per_arm_unity_numbers/{}/seed{}"
    data = {key.format("damped", 0): run(0, 1.0), key.format("physx", 0): run(0, 2.0),
            key.format("damped", 1): run(1, 3.0), key.format("physx", 1): run(1, 2.5),
            key.format("damped", 2): run(2, 1.0), key.format("physx", 2): run(2, 9.0, episodes=55)}
    assert rt.criterion_b(data) == ([0, 1], [0])
    assert rt.window_mean(data[key.format("physx", 0)]) == 2.0
    assert rt.window_mean(data[key.format("physx", 2)]) is None
    table = rt.facade_table(data)
    assert "| per arm | `physx` | 2 |" in table and table.count("\n") == 2 + 6


def test_the_default_rule_needs_all_three_criteria_and_both_seeds():
    """Issue 48's rule: (a) the transfer, (b) criterion (b) on two seeds, (c) the controller; a loss fails (b)."""
    import report_tables as rt

    def run(seed: int, level: float) -> dict:
        return {"seed": seed, "scores": [level] * 60, "commit": "0" * 40}

    key = "reproduce/benchmark_per_arm_unity_numbers/{}/seed{}"
    data = {"transfer/physx": {"mean": 37.0}, "dynamics/physx": {"policies": {"controller": {"mean": 38.0}}},
            key.format("damped", 0): run(0, 1.0), key.format("physx", 0): run(0, 2.0)}
    assert rt.default_rule(data) == {"a": True, "b": None, "c": True, "met": False}
    assert "(b) not yet measured" in rt.default_verdict(data)
    data.update({key.format("damped", 1): run(1, 1.0), key.format("physx", 1): run(1, 2.0)})
    assert rt.default_rule(data)["met"] and "`physx` becomes the default once" in rt.default_verdict(data)
    # The check of our learner on physx: solved tuning seeds so far, a run stopped early not counted yet.
    data.update({"tuning/1arm_physx/seed0": {"solved_episode": 120, "stopped": False},
                 "tuning/1arm_physx/seed1": {"solved_episode": None, "stopped": False},
                 "tuning/1arm_physx/seed2": {"solved_episode": None, "stopped": True},
                 "tuning/20arm_physx/seed0": {"solved_episode": 101, "stopped": False},
                 "tuning/1arm_physx/seed9": {"solved_episode": 99, "stopped": False}})  # not a check seed
    assert rt.physx_check(data) == {1: (1, 2), 20: (1, 1)}
    assert "solved 1 of 2 one-arm and 1 of 1 twenty-arm tuning seeds, so it is to be tuned" in rt.default_verdict(data)
    del data["tuning/1arm_physx/seed1"]
    assert "every tuning seed there (so far 1 of 1 one-arm and 1 of 1 twenty-arm" in rt.default_verdict(data)
    data[key.format("physx", 1)] = run(1, 0.5)
    assert rt.default_rule(data)["b"] is False and "(b) failed" in rt.default_verdict(data)
    data.update({key.format("physx", 1): run(1, 2.0), "transfer/physx": {"mean": 34.9}})
    assert rt.default_rule(data) == {"a": False, "b": True, "c": True, "met": False}
