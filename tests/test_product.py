"""Tests of the product as users meet it: the committed weights, notebook, report, README, CI, lint."""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import agent as A
import reacher_env
from model import Actor

ROOT = Path(__file__).resolve().parent.parent
RESULTS = json.loads((ROOT / "results.json").read_text())
NOTEBOOK_RUN = RESULTS["notebook"]
REPORT = (ROOT / "Report.md").read_text()
REPORT_TEXT = " ".join(REPORT.split())  # its words one space apart: prose figures wrap across lines


@pytest.mark.slow
def test_committed_actor_solves_unseen_seeds():
    """checkpoint_actor.pth, loaded with weights_only=True into a fresh Actor, averages >= 30."""
    units = NOTEBOOK_RUN["config"]["actor_units"]
    actor = Actor(33, 4, seed=123, fc1_units=units[0], fc2_units=units[1])
    A.load_weights(actor, ROOT / "checkpoint_actor.pth")
    envs = gym.make_vec(reacher_env.ENV_ID, num_envs=20, vectorization_mode="vector_entry_point")
    train_seeds_end = NOTEBOOK_RUN["seed"] + NOTEBOOK_RUN["episodes_run"]
    seed = 50_000  # training reset seed `seed` once; evaluation seeds are far from it
    assert seed > train_seeds_end
    scores = A.evaluate(envs, actor, n_episodes=100, seed=seed)
    assert scores.mean() >= 30.0, scores.mean()


def test_notebook_committed_with_outputs_of_a_full_run():
    nb = json.loads((ROOT / "Continuous_Control.ipynb").read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert all(c.get("execution_count") for c in code), "every code cell was run"
    text = "\n".join("".join(o.get("text", "")) for c in code for o in c.get("outputs", []))
    solved = re.search(r"Solved in (\d+) episodes", text)
    assert solved, "the training cell printed its result"
    assert int(solved.group(1)) == NOTEBOOK_RUN["solved_episode"]
    assert f"mean {NOTEBOOK_RUN['eval_mean']:.2f}" in text
    assert (ROOT / "Continuous_Control.ipynb").stat().st_size < 5e6
    assert A.solved_at(NOTEBOOK_RUN["scores"]) == NOTEBOOK_RUN["solved_episode"]


def test_report_numbers_match_the_results_file():
    nb = NOTEBOOK_RUN
    assert f"a random policy scores {nb['random_mean']:.2f}" in REPORT
    assert f"controller {nb['controller_mean']:.2f}" in REPORT
    assert f"solved at **{nb['solved_episode']} episodes**" in REPORT
    assert f"{nb['solved_minutes']:.2f} minutes" in REPORT
    assert f"**{nb['eval_mean']:.2f}**" in REPORT
    assert f"those of episode {nb['checkpoint_episode']} " in REPORT


def test_report_tables_are_what_the_script_makes_now():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import report_tables

    generated = report_tables.tables(RESULTS)
    blocks = dict((m.group(2), m.group(3)) for m in report_tables.BLOCK.finditer(REPORT))
    assert {"config", "headline", "seeds_1arm", "ablation", "sb3", "speed"} <= set(blocks)
    for name, text in blocks.items():
        assert text == generated[name] + "\n", f"table {name!r} is stale: python benchmarks/report_tables.py --write"
    assert A.DDPGConfig().to_markdown() in REPORT
    assert "![" in REPORT and "scores.png" in REPORT and "trained_arm.gif" in REPORT and "seeds.png" in REPORT


def test_headline_states_the_sweep_summary():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import report_tables
    import sweep

    keys = report_tables.FINAL_1ARM[1]
    s = sweep.summarise(sweep.load_entries(RESULTS, keys))  # raises if a listed seed did not run
    headline = REPORT.split("\n\n")[1]
    assert headline.startswith("**Headline.**")
    assert f"**{s['solved']} of {s['runs']} seeds** within {s['budget']} episodes" in headline
    assert f"median of **{sweep._fmt(s['median_episodes'])} episodes**" in headline
    assert f"took {sweep._fmt(s['median_minutes'], 1)} minutes" in headline
    cpus = [report_tables.cpu_name(RESULTS[k]["machine"]) for k in keys]
    assert f"minutes on 2 CPU cores ({cpus.count('AMD EPYC')} of the {len(keys)} on an AMD EPYC)" in headline
    keys = [k for k in report_tables.FINAL_20ARM[1] if report_tables._has(RESULTS, k)]
    s20 = sweep.summarise(sweep.load_entries(RESULTS, keys))
    assert f"solved {s20['solved']} of {s20['runs']} seeds within {s20['budget']} episodes" in headline
    # The seeds run after the ten: how many solved, and each unsolved one named with its best trailing mean.
    further = sweep.load_entries(RESULTS, report_tables.FURTHER_1ARM[1])
    assert sorted(e["seed"] for e in further) == [10, 11, 12, 13]
    sf = sweep.summarise(further)
    unsolved = sorted((e for e in further if e["solved_episode"] is None), key=lambda e: e["seed"])
    assert f"of {sf['runs']} seeds run after, {sf['solved']} solved" + "".join(
        f", **seed {e['seed']} stalled** (best trailing mean {e['best_mean100']:.2f})" for e in unsolved) in headline
    by_seed = {e["seed"]: e for e in further}
    assert by_seed[10]["solved_episode"] is not None and RESULTS["sweep/1arm/seed10"]["solved_episode"] is None
    assert "seed 10 too, which the previous default lost" in headline
    # "How it compares": the median against the original report's 264 and the best public one-arm run's 197.
    assert f"Our one-arm median of {s['median_episodes']:.0f} episodes over {s['runs']} seeds is " \
           f"{1 - s['median_episodes'] / 264:.0%} below the original report's 264" in REPORT_TEXT
    assert s["worst_episodes"] < 197 and f"each of the {s['runs']} solved before the best public one-arm " \
           "result (197)" in REPORT_TEXT


def _as_recorded(cfg: A.DDPGConfig) -> dict:
    """A config as results.json holds it: through JSON, so tuples come back as lists."""
    return json.loads(json.dumps(dataclasses.asdict(cfg)))


def _updates_an_episode(cfg: A.DDPGConfig) -> int:
    """Learning updates in one full episode: a phase of learn_updates every learn_every steps."""
    return reacher_env.MAX_EPISODE_STEPS // cfg.learn_every * cfg.learn_updates


def _seconds_an_episode(entries: list[dict]) -> float:
    """Wall seconds an episode over recorded runs, each weighted by its episodes."""
    return 60 * sum(e["wall_minutes"] for e in entries) / sum(e["episodes_run"] for e in entries)


def test_headline_runs_used_todays_default_config():
    """The runs behind the headline rows trained with what DDPGConfig.for_arms gives now, field by field."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import report_tables
    import sweep

    for _, keys in (report_tables.FINAL_1ARM, report_tables.FURTHER_1ARM, report_tables.FINAL_20ARM):
        for entry in sweep.load_entries(RESULTS, keys):  # raises if a listed seed did not run
            today = _as_recorded(A.DDPGConfig.for_arms(entry["arms"], seed=entry["seed"]))
            assert entry["config"] == today, f"{entry['key']} ran another config than today's default"
            assert entry["critic"] == "paper" and not entry["layer_norm"] and entry["final_init"] == 3e-3, entry["key"]
            assert not entry["stopped"], entry["key"]


# What each one-arm ablation row takes away from today's default, by the start of its name.
ABLATED = {"without twin critics": {"twin_critics": False},
           "without goals near the hand": {"relabel_achieved": 0.0},
           "without either": {"twin_critics": False, "relabel_achieved": 0.0},
           "without relabelling": {"relabel_share": 0.0, "relabel_achieved": 0.0},
           "without any addition": A.PRESETS["ddpg"]}


def test_one_arm_ablation_rows_ran_the_default_with_only_their_additions_off():
    """Each one-arm ablation row ran today's default on seeds 0-4 with its additions off and nothing else changed."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import report_tables
    import sweep

    # Each row's runs by its short name; load_entries raises if a listed seed did not run.
    runs = {name.split(" (")[0]: sweep.load_entries(RESULTS, keys) for name, keys in report_tables.ABLATIONS}
    assert list(runs) == list(ABLATED)
    for name, off in ABLATED.items():
        assert sorted(e["seed"] for e in runs[name]) == list(range(5)), name
        for e in runs[name]:
            preset = e.get("preset", "default")  # the earliest runs predate presets: their config says the rest
            assert not e["stopped"] and preset == ("ddpg" if off is A.PRESETS["ddpg"] else "default"), e["key"]
            assert e["config_episodes"] == 200 or e["solved_episode"] is not None, e["key"]  # unsolved: in 200
            assert e["config"] == _as_recorded(A.DDPGConfig(seed=e["seed"], **off)), e["key"]
    assert "`relabel_achieved` 0" in report_tables.ABLATIONS[1][0] and "`ddpg` preset" in report_tables.ABLATIONS[-1][0]
    # The prose's reading: twin critics and goals near the hand stand in for each other on these seeds.
    default = sweep.load_entries(RESULTS, report_tables.of_seeds(report_tables.FINAL_1ARM[1], range(5)))
    solved = {name: sweep.summarise(r)["solved"] for name, r in runs.items()}
    assert sweep.summarise(default)["solved"] == solved["without twin critics"] == \
        solved["without goals near the hand"] == 5 > solved["without either"]
    worst = min(runs["without either"], key=lambda e: e["best_mean100"])
    assert f"with either alone all 5 solved, without either {solved['without either']} (seed {worst['seed']} " \
           f"stalled at {worst['best_mean100']:.2f})" in REPORT_TEXT
    assert f"Without relabelling {solved['without relabelling']} of 5 solved, without any addition " \
           f"{solved['without any addition']}" in REPORT_TEXT


def test_report_speed_prose_matches_the_speed_records():
    """Appendix A's sentences on the learner: ms an update against the template, fused Adam, torch.compile."""
    two = {r["what"].split("(baseline: ")[1]: r for r in RESULTS["speed/learner"]["rows"]}
    one = {r["what"].split("(baseline: ")[1]: r for r in RESULTS["speed/learner_1thread"]["rows"]}
    template, lean = two["the course template's style)"], two["ours with the private fused Adam)"]
    compiled_name = "ours with each network torch.compile'd)"
    compiled, compiled_1 = two[compiled_name], one[compiled_name]
    assert f"an update costs {template['ours']} ms against the course template's {template['baseline']} " \
           f"({template['ratio']}x)" in REPORT_TEXT
    assert f"which takes {lean['ratio']}x the time here ({1 - lean['ratio']:.0%} less" in REPORT_TEXT
    assert compiled["baseline"] > compiled["ours"] and compiled_1["baseline"] > compiled_1["ours"]
    assert f"made an update slower: {compiled['baseline']} ms ({compiled_1['baseline']} on one thread, " \
           f"against {compiled_1['ours']})" in REPORT_TEXT
    ours_1, ours_2 = one["the course template's style)"]["ours"], template["ours"]  # eager, one and two threads
    assert f"speeds one update only {ours_1 / ours_2:.2f}x ({ours_1} to {ours_2} ms" in REPORT_TEXT


def test_report_minutes_floor_matches_the_speed_record_and_the_schedule():
    """The matrix products alone of the median one-arm run: floor ms x updates an episode x median episodes."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import report_tables
    import sweep

    record = RESULTS["speed/learner_1thread"]
    rows = {r["what"]: r for r in record["rows"]}
    row = rows["ms per update (baseline: the matrix products alone, a floor)"]
    ours, floor = row["ours"], row["baseline"]
    cfg = A.DDPGConfig()
    updates = _updates_an_episode(cfg)
    median = sweep.summarise(sweep.load_entries(RESULTS, report_tables.FINAL_1ARM[1]))["median_episodes"]
    minutes = floor * updates * median / 60_000
    assert report_tables.cpu_name(record["machine"]) == "Intel Xeon" and "On the Xeon, on one torch thread" in REPORT
    assert f"an update of one critic costs {ours} ms and its matrix products alone {floor} ms" in REPORT_TEXT
    assert f"The default's {updates:,} updates an episode over the median run's {median:.0f} episodes are " \
           f"{minutes:.1f} minutes of matrix products alone (of one critic; the default has two)" in REPORT_TEXT
    assert cfg.twin_critics and minutes < 8


def _multiply_adds(cfg: A.DDPGConfig) -> int:
    """Multiply-adds of one forward pass of the actor and the critic(s) over a batch (an update's GEMMs scale so)."""
    (a1, a2), (c1, c2), s, a = cfg.actor_units, cfg.critic_units, 33, 4
    critics = 2 if cfg.twin_critics else 1
    return cfg.batch_size * (s * a1 + a1 * a2 + a2 * a + critics * (s * c1 + (c1 + a) * c2 + c2))


def test_budget_records_timed_todays_variants_and_the_report_quotes_them():
    """bench_budget's records: today's default and its VARIANTS, the updates it counted; the Report's figures."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_budget
    import report_tables
    import sweep

    budget = {}
    for arms in (1, 20):
        entry = RESULTS[f"budget/{arms}arm"]
        assert entry["default_config"] == _as_recorded(A.DDPGConfig.for_arms(arms, seed=0))
        assert entry["target_minutes"] == bench_budget.TARGET_MINUTES[arms] and entry["threads"] == 1
        rows = budget[arms] = {r["variant"]: r for r in entry["rows"]}
        assert list(rows) == list(bench_budget.VARIANTS)
        for name, row in rows.items():
            cfg = A.DDPGConfig.for_arms(arms, **bench_budget.VARIANTS[name])
            assert row["overrides"] == json.loads(json.dumps(bench_budget.VARIANTS[name])), name
            learns = not name.startswith("no learning")
            assert row["updates_an_episode"] == (_updates_an_episode(cfg) if learns else 0), name
            assert row["seconds"] == min(row["seconds_all"]) and len(row["seconds_all"]) == entry["rounds"]
            # from the unrounded seconds: within what rounding to 0.01 s allows
            fewest, most = (bench_budget.affordable(row["seconds"] + d, entry["target_minutes"]) for d in (5e-3, -5e-3))
            assert fewest <= row["affordable_episodes"] <= most, name
    one, twenty = budget[1], budget[20]
    rounds = {RESULTS[f"budget/{arms}arm"]["rounds"] for arms in (1, 20)}
    assert f"alone, one torch thread, the fastest of {rounds.pop()} episodes" in REPORT_TEXT and not rounds
    tiny, cheap = one["networks 64/64, batch 32"], one["networks 128/64, batch 64, 10 updates every 10 steps"]
    median = sweep.summarise(sweep.load_entries(RESULTS, report_tables.FINAL_1ARM[1]))["median_episodes"]
    assert {report_tables.cpu_name(RESULTS[f"budget/{arms}arm"]["machine"]) for arms in (1, 20)} == {"Intel Xeon"}
    default = one["the default"]
    assert default["affordable_episodes"] < median < tiny["affordable_episodes"]  # "not the median", "if they learn"
    assert f"On the Xeon, alone on one thread, an episode of the default costs {default['seconds']:.2f} s: " \
           f"8 minutes afford {default['affordable_episodes']} episodes, not the median {median:.0f} " \
           f"(`budget/1arm`). Networks of 64/64, batches of 32, would afford {tiny['affordable_episodes']}, " \
           "if they learn" in REPORT_TEXT
    ratio = _multiply_adds(A.DDPGConfig()) / _multiply_adds(A.DDPGConfig(**bench_budget.VARIANTS[tiny["variant"]]))
    assert f"do {ratio:.0f} times fewer multiply-adds than the default, and an episode takes " \
           f"{tiny['seconds'] / one['the default']['seconds']:.2f}x its time" in REPORT_TEXT
    median_20 = sweep.summarise(sweep.load_entries(RESULTS, report_tables.FINAL_20ARM[1]))["median_episodes"]
    idle = twenty["no learning (env, acting, storing)"]
    assert f"Twenty arms' 3 minutes afford {twenty[tiny['variant']]['affordable_episodes']} episodes even then, " \
           f"against a median of {median_20:.0f}, and {idle['affordable_episodes']} with no learning at all" \
           in REPORT_TEXT
    # The cheapest variant that might learn, run as a probe: the benchmarked settings, its two seeds unsolved.
    (probe_keys,) = [keys for name, keys in report_tables.PROBES if "128/64" in name]
    probes = sweep.load_entries(RESULTS, probe_keys)
    overrides = json.loads(json.dumps(bench_budget.VARIANTS[cheap["variant"]]))
    assert all(e["overrides"] == overrides and not e["stopped"] and e["solved_episode"] is None for e in probes)
    bests = " and ".join(f"{e['best_mean100']:.2f}" for e in sorted(probes, key=lambda e: e["seed"]))
    assert f"10 updates every 10 steps, {cheap['seconds']:.2f} s an episode alone on the Xeon " \
           f"({cheap['affordable_episodes']} " \
           f"episodes in 8 minutes), left the two hardest seeds unsolved in 200 episodes (best trailing means " \
           f"{bests};" in REPORT_TEXT


def test_report_preset_figures_are_the_recorded_ones():
    """Section 5 and appendix A on the report preset: the full 300-episode budget, its bests, its minutes."""
    runs = [RESULTS[f"sweep/1arm_report/seed{seed}"] for seed in (0, 1)]
    assert all(not r["stopped"] and r["preset"] == "report" for r in runs)
    assert all(r["solved_episode"] is None and r["episodes_run"] == r["budget"] == 300 for r in runs)
    assert "solved neither seed 0 nor 1 in 300 episodes" in REPORT_TEXT
    assert f"best trailing means of {runs[0]['best_mean100']:.2f} and {runs[1]['best_mean100']:.2f}" in REPORT_TEXT
    assert f"4,000 an episode, {_seconds_an_episode(runs):.1f} s an episode on the AMD EPYC" in REPORT_TEXT
    assert f"took {runs[0]['wall_minutes']:.0f} and {runs[1]['wall_minutes']:.0f} minutes" in REPORT_TEXT
    assert runs[0]["config"] == _as_recorded(A.DDPGConfig.report(seed=0))
    assert _updates_an_episode(A.DDPGConfig.report()) == 4000


def test_report_preset_probes_each_take_one_ddpg_setting_and_the_prose_quotes_them():
    """Idea 5's probes: the report preset on seed 0 with one of the ddpg preset's settings; appendix A's means."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import report_tables

    ddpg, report = (dataclasses.asdict(c) for c in (A.DDPGConfig.for_arms(1, "ddpg"), A.DDPGConfig.report()))
    differ = {k for k in report if report[k] != ddpg[k]}
    # four settings: the schedule, raw observations, constant noise (two fields), no warmup
    assert differ == {"learn_every", "learn_updates", "normalize_obs", "ou_sigma_decay", "ou_sigma_min", "warmup"}
    (_, (obs_key,)), (_, (schedule_key,)), (_, (noise_key,)), (_, (warmup_key,)), (_, ddpg_keys) = \
        report_tables.REPORT_PRESET_PROBES
    for key, fields in ((schedule_key, {"learn_every", "learn_updates"}), (obs_key, {"normalize_obs"}),
                        (noise_key, {"ou_sigma_decay", "ou_sigma_min"}), (warmup_key, {"warmup"})):
        entry = RESULTS[key]
        assert entry["preset"] == "report" and not entry["stopped"] and entry["seed"] == 0, key
        assert set(entry["overrides"]) == fields and all(entry["overrides"][k] == ddpg[k] for k in fields), key
        assert entry["config"] == _as_recorded(A.DDPGConfig.report(seed=0, **entry["overrides"])), key
    report_seed0 = report_tables.REPORT_PRESET[1][0]
    ddpg_seed0, ddpg_seed1 = ddpg_keys
    assert RESULTS[report_seed0]["seed"] == RESULTS[ddpg_seed0]["seed"] == 0 and RESULTS[ddpg_seed1]["seed"] == 1

    def at_100(key: str) -> str:
        return f"{report_tables.trailing_means(RESULTS[key]['scores'])[99]:.2f}"

    assert f"On seed 0 its schedule alone took the `report` preset from {at_100(report_seed0)} " \
           f"to {at_100(schedule_key)} at episode 100, its normalised observations alone to {at_100(obs_key)}, " \
           f"its decaying noise alone to {at_100(noise_key)}, its warmup alone to {at_100(warmup_key)}, " \
           f"and all four (the `ddpg` preset) to {at_100(ddpg_seed0)}: none of the four explains" in REPORT_TEXT
    # "none of the four explains the stall alone": each probe ends below the ddpg preset, unsolved
    ddpg_at_100 = report_tables.trailing_means(RESULTS[ddpg_seed0]["scores"])[99]
    for key in (schedule_key, obs_key, noise_key, warmup_key):
        assert RESULTS[key]["solved_episode"] is None and float(at_100(key)) < ddpg_at_100 / 2, key
    assert RESULTS[ddpg_seed1]["solved_episode"] is None  # "Seed 1 stalls under the ddpg preset too"


def test_twenty_arm_figures_are_the_recorded_ones():
    """Section 5's twenty-arm prose: the sweep's median and worst, the seconds an episode, the probe's bests."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import report_tables
    import sweep

    final, without = report_tables.FINAL_20ARM[1], report_tables.ABLATIONS_20ARM[0][1]
    s = sweep.summarise(sweep.load_entries(RESULTS, final))
    assert f"at a median of {s['median_episodes']:.0f} (worst {s['worst_episodes']:.0f})" in REPORT_TEXT
    assert f"({_seconds_an_episode([RESULTS[k] for k in final]):.1f} s an episode, " \
           f"not {_seconds_an_episode([RESULTS[k] for k in without]):.1f}): " \
           f"{s['median_minutes']:.1f} minutes, not 3" in REPORT_TEXT
    w = sweep.summarise(sweep.load_entries(RESULTS, without))
    assert f"at a median of {s['median_episodes']:.0f} (without the tricks: {w['solved']} of {w['runs']})" \
        in REPORT_TEXT
    probe = [RESULTS[k] for k in report_tables.PROBES[-1][1]]
    assert all(e["config"]["lr_critic"] == 1e-3 and not e["config"]["twin_critics"] for e in probe)
    assert f"best trailing means {probe[0]['best_mean100']:.2f} and {probe[1]['best_mean100']:.2f}" in REPORT_TEXT
    probes = dict(report_tables.PROBES)
    td3_keys = probes["one arm with TD3's tricks (twenty arms' default)"]
    one_arm = [RESULTS[k] for k in td3_keys]
    default = {RESULTS[k]["seed"]: RESULTS[k] for k in probes["previous default, one arm, the same seeds"]}
    assert all(e["config"] == _as_recorded(A.DDPGConfig(seed=e["seed"], **A.MANY_ARMS_TD3)) for e in one_arm)
    assert sorted(default) == sorted(e["seed"] for e in one_arm) == report_tables.TD3_1ARM_SEEDS
    assert all(e["solved_episode"] is not None for e in default.values())
    solved = sweep.summarise(sweep.load_entries(RESULTS, td3_keys))["solved"]
    worst = min(one_arm, key=lambda e: e["best_mean100"])
    assert f"TD3's tricks solved {solved} of {len(one_arm)} seeds (0-4 and 9; the previous default all " \
           f"{len(default)}): seed {worst['seed']} never learnt (best trailing mean {worst['best_mean100']:.2f}, " \
           f"against {default[worst['seed']]['solved_episode']} by the previous default)" in REPORT_TEXT


def _ten_episode_means(key: str) -> np.ndarray:
    """A recorded run's scores averaged over consecutive blocks of 10 episodes."""
    return np.asarray(RESULTS[key]["scores"]).reshape(-1, 10).mean(axis=1)


def test_twenty_arm_stalls_without_td3_are_the_recorded_ones():
    """Appendix A: seeds 0 and 5 of twenty arms without TD3's tricks, by their 10-episode means."""
    means = {seed: _ten_episode_means(f"tuning/20arm_learn10x15/seed{seed}") for seed in (0, 5)}
    late = means[0][6:]  # episodes 61 on
    assert RESULTS["tuning/20arm_learn10x15/seed0"]["solved_episode"] is None
    assert f"its 10-episode means stayed between {late.min():.1f} and {late.max():.1f} from episode 61 on; " \
           f"seed 5 reached {means[5][-1]:.1f} in episodes 141-150" in REPORT_TEXT
    assert len(means[5]) == 15


def test_twin_critic_probe_ran_todays_default_and_the_prose_quotes_it():
    """Appendix A's twin critics: today's default against the previous one, seed 10's plateau, counts, costs."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import report_tables
    import sweep

    twin = sweep.load_entries(RESULTS, report_tables.TWIN_1ARM[1])  # raises if a listed seed did not run
    default = {e["seed"]: e for e in sweep.load_entries(RESULTS, report_tables.TWIN_DEFAULT[1])}
    assert sorted(e["seed"] for e in twin) == sorted(default), "the two defaults must pair seed by seed"
    for e in twin:
        assert not e["stopped"] and e["preset"] == "default" and e["budget"] == 200, e["seed"]
        assert e["config"] == _as_recorded(A.DDPGConfig(seed=e["seed"])), e["seed"]  # today's default
    for e in default.values():
        assert e["config"] == _as_recorded(A.DDPGConfig(seed=e["seed"], twin_critics=False)), e["seed"]
    plateau = _ten_episode_means("sweep/1arm/seed10")[13:]  # episodes 131-200
    assert default[10]["solved_episode"] is None and default[10]["episodes_run"] == 200
    assert f"(`sweep/1arm/seed10`: 10-episode means of {plateau.min():.1f} to {plateau.max():.1f} from " \
           "episode 131 to 200)" in REPORT_TEXT
    by_seed = {e["seed"]: e for e in twin}
    s = sweep.summarise(twin)
    assert f"Twin critics solved {s['solved']} of {s['runs']} seeds, seed 10 at " \
           f"{by_seed[10]['solved_episode']} episodes" in REPORT_TEXT
    both = sorted(seed for seed, e in default.items() if e["solved_episode"] is not None)
    assert all(by_seed[seed]["solved_episode"] is not None for seed in both)
    slower = [seed for seed in both if by_seed[seed]["solved_episode"] > default[seed]["solved_episode"]]
    faster = [seed for seed in both if by_seed[seed]["solved_episode"] < default[seed]["solved_episode"]]
    assert f"of the {len(both)} seeds the previous default also solved, they took fewer episodes on " \
           f"{len(faster)} and more on {len(slower)} (seeds {', '.join(map(str, slower))})" in REPORT_TEXT
    # Costs on one machine: the AMD EPYC, where both defaults ran the same seeds.
    amd = [e for e in twin if report_tables.cpu_name(e["machine"]) == "AMD EPYC"]
    amd_default = [default[e["seed"]] for e in amd]
    assert {report_tables.cpu_name(e["machine"]) for e in amd_default} == {"AMD EPYC"}
    xeon = [e for e in twin if report_tables.cpu_name(e["machine"]) == "Intel Xeon"]
    assert len(amd) + len(xeon) == len(twin)
    assert f"On the AMD EPYC a second critic makes an episode dearer ({_seconds_an_episode(amd):.2f} s against " \
           f"{_seconds_an_episode(amd_default):.2f} with two seeds side by side): the median run took " \
           f"{sweep.summarise(amd)['median_minutes']:.1f} minutes against " \
           f"{sweep.summarise(amd_default)['median_minutes']:.1f}" in REPORT_TEXT
    assert f"On an Intel Xeon an episode of the default took {_seconds_an_episode(xeon):.2f} s, on " \
           f"the AMD EPYC of earlier sessions {_seconds_an_episode(amd):.2f}" in REPORT_TEXT


def test_goal_speed_diagnostic_scored_the_committed_actor_and_the_prose_quotes_it():
    """Appendix D: the record is of today's checkpoint (its mean is the notebook's evaluation, same seeds)."""
    record = RESULTS["by_goal_speed/checkpoint_actor.pth"]
    assert record["seed"] == NOTEBOOK_RUN["eval_seed"] and record["episodes"] == 100
    assert record["mean"] == NOTEBOOK_RUN["eval_mean"], "rerun benchmarks/score_by_goal.py checkpoint_actor.pth"
    weights = [b["weights"] for b in record["bins"]]
    assert f"its mean of {record['mean']:.2f} is the notebook's evaluation) holds {min(weights):.1f} to " \
           f"{max(weights):.1f} at every goal speed" in REPORT_TEXT


def test_main_report_fits_a_sitting_and_has_no_placeholder_left():
    main, appendix = REPORT.split("\n# Appendix\n")
    assert len(main) <= 12_000, len(main)
    assert not re.search(r"\b[A-Z][A-Z_]{5,}\b(?!`)", REPORT.replace("README", "")), "a placeholder is left"


def test_results_entries_carry_their_provenance():
    for key, entry in RESULTS.items():
        if key == "archive":
            assert entry["note"] and all("added_in_commit" in e and "typed_in" in e for e in entry["runs"].values())
            continue
        for name in ("command", "commit", "date", "machine"):
            assert entry.get(name), f"{key} lacks {name}"
        assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", entry["commit"]), (key, entry["commit"])


def test_docs_quote_the_env_and_config_constants():
    readme = (ROOT / "README.md").read_text()
    assert reacher_env.ENV_ID in readme and reacher_env.ENV_ID in REPORT
    R = reacher_env
    for text in (f"{R.OBS_SIZE} numbers", f"{R.ACTION_SIZE} numbers in [-1, 1], each times {R.TORQUE_SCALE:g}",
                 f"{R.REWARD_PER_TICK:g} for every physics tick", f"{R.TICKS_PER_STEP} ticks a step",
                 f"at most {R.MAX_STEP_REWARD:g} a step and {R.MAX_EPISODE_REWARD:g} an episode of "
                 f"{R.MAX_EPISODE_STEPS} steps", f"radius {5.0 * R.UNIT_SPHERE_RADIUS:g}",
                 f"radius {R.GOAL_ORBIT_RADIUS:g}", f"reaches {A.SOLVED_SCORE:g}", f"{A.SOLVED_WINDOW} consecutive"):
        assert text in REPORT, text
    cfg = A.DDPGConfig()
    for text in (f"every {cfg.learn_every} steps, {cfg.learn_updates} times", f"a batch of {cfg.batch_size}",
                 f"relabel {cfg.relabel_share:.0%} of it", f"decays by {cfg.ou_sigma_decay:g} an episode, to "
                 f"{cfg.ou_sigma_min:g}", f"gradient norm clipped at {cfg.critic_grad_clip:g}"):
        assert text in REPORT, text
    assert cfg.relabel_achieved == 0.5 and "half of them near the hand" in REPORT
    many = A.DDPGConfig.for_arms(20)
    assert many.twin_critics and "twin critics, the target taking the smaller" in REPORT_TEXT
    assert f"noise of std {many.target_noise:g}, clipped at {many.target_noise_clip:g}" in REPORT_TEXT
    assert many.policy_delay == 2 and "updated every second critic update" in REPORT_TEXT
    assert f"grows the buffer to {many.buffer_size:.0e}".replace("e+0", "e") in REPORT_TEXT
    import inspect

    spread = inspect.signature(reacher_env.relabel_goals).parameters["achieved_spread"].default
    assert f"Gaussian offset of {spread:g} rad" in REPORT


def test_sweep_uses_the_agents_bar():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import sweep

    assert (sweep.SOLVED_SCORE, sweep.SOLVED_WINDOW) == (A.SOLVED_SCORE, A.SOLVED_WINDOW)


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pytest --nbval-lax" in readme
    assert re.search(r"^pytest --nbval-lax$", ci, re.M)
    assert "pip install -r requirements.txt" in readme and "-r requirements.txt" in ci
    reqs = (ROOT / "requirements.txt").read_text()
    for pkg in ("torch==2.13.0", "gymnasium==", "mujoco==", "numpy==", "matplotlib==", "jupyter==",
                "nbval==", "pytest==", "tqdm==", "imageio=="):
        assert pkg in reqs


def test_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")
    if not Path(ruff).exists():
        pytest.fail("ruff is not installed: it is in requirements.txt")
    out = subprocess.run([ruff, "check", str(ROOT)], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
