"""Tests of the product as users meet it: the committed weights, notebook, report, README, CI, lint."""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import course
import gymnasium as gym
import numpy as np
import pytest
import records
import report_rows
import report_tables as rt

import agent as A
import reacher_env
import results
import training as T
from model import Actor

ROOT = Path(__file__).resolve().parent.parent
RESULTS = json.loads((ROOT / "results.json").read_text())
NOTEBOOK_RUN = RESULTS["notebook"]
REPORT = (ROOT / "Report.md").read_text()


@pytest.mark.slow
@pytest.mark.audit
def test_committed_actor_solves_unseen_seeds():
    """checkpoint_actor.pth, loaded with weights_only=True into a fresh Actor, averages >= 30."""
    units = NOTEBOOK_RUN["config"]["actor_units"]
    actor = Actor(33, 4, seed=123, fc1_units=units[0], fc2_units=units[1])
    A.load_weights(actor, ROOT / "checkpoint_actor.pth")
    envs = gym.make_vec(reacher_env.ENV_ID, num_envs=20, vectorization_mode="vector_entry_point")
    train_seeds_end = NOTEBOOK_RUN["seed"] + NOTEBOOK_RUN["episodes_run"]
    seed = 50_000  # training reset seed `seed` once; evaluation seeds are far from it
    assert seed > train_seeds_end
    scores = T.evaluate(envs, actor, n_episodes=100, seed=seed)
    assert scores.mean() >= 30.0, scores.mean()


@pytest.mark.audit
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
    assert T.solved_at(NOTEBOOK_RUN["scores"]) == NOTEBOOK_RUN["solved_episode"]


@pytest.mark.audit
def test_the_notebooks_test_fails_unless_its_run_solved():
    """Under pytest the notebook's training cell may run its whole budget, then fails unless the run solved.

    nbval interrupts a cell past its timeout (``train`` then returns the run so far) and marks every later cell
    as expected to fail, so the check must sit in the training cell itself, and the timeout must cover the
    budget at the recorded run's pace, with room for a slower machine.
    """
    import tomllib

    nb = json.loads((ROOT / "Continuous_Control.ipynb").read_text())
    cells = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]
    training_cell = next(c for c in cells if "training.train(" in c)
    assert re.search(r"^result = training\.train\(.*\n\s*result\.require_solved\(\)", training_cell, re.M)
    budget = int(re.search(r"^N_EPISODES = (\d+)", "\n".join(cells), re.M).group(1))
    addopts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]["addopts"]
    timeout = float(re.search(r"--nbval-cell-timeout[= ](\d+)", addopts).group(1))
    seconds_an_episode = NOTEBOOK_RUN["wall_minutes"] * 60 / NOTEBOOK_RUN["episodes_run"]
    assert timeout >= 2 * budget * seconds_an_episode, (timeout, budget, seconds_an_episode)


@pytest.mark.audit
def test_report_blocks_are_what_the_script_makes_now():
    """Every table and every marked figure in Report.md is what report_tables.py writes from results.json."""
    generated = rt.tables(RESULTS)
    found = {m.group(3): m.group(4) for m in rt.BLOCK.finditer(REPORT)}
    assert set(found) == set(generated), "Report.md lacks a generated table, or names an unknown one"
    for name, text in found.items():
        assert text == generated[name] + "\n", f"block {name!r} is stale: python benchmarks/report_tables.py --write"
    figs = rt.figures(RESULTS)
    for m in rt.FIGURE.finditer(REPORT):  # every figure a sentence quotes
        assert m.group(2) in figs, f"Report.md marks figure {m.group(2)!r}, which report_tables.figures lacks"
        assert m.group(3) == figs[m.group(2)], f"figure {m.group(2)!r} is stale: report_tables.py --write"
    images = set(re.findall(r"!\[[^]]*\]\(([^)]+)\)", REPORT))
    assert {"scores.png", "trained_arm.gif", "seeds.png"} <= images and all((ROOT / i).exists() for i in images)


def _as_recorded(cfg: A.DDPGConfig) -> dict:
    """A config as results.json holds it: through JSON, so tuples come back as lists."""
    return json.loads(json.dumps(dataclasses.asdict(cfg)))


REMOVED_FIELDS = {"n_step": 1, "saturation_penalty": 0.0, "saturation_bound": 2.0}
"""Config fields that runs recorded and the code no longer has, with the one value today's code behaves as."""


def config_mismatches(recorded: dict, want: dict) -> list[str]:
    """The fields where a run's recorded config differs from ``want`` (a config as results.json holds it).

    Every field of ``want`` must be recorded; a field removed since must have held the value today's code
    behaves as (:data:`REMOVED_FIELDS`).
    """
    mismatches = [f"{name} was not recorded" for name in want if name not in recorded]
    for name, value in recorded.items():
        expected = want[name] if name in want else REMOVED_FIELDS[name]
        if value != expected:
            mismatches.append(f"{name} was {value!r}, expected {expected!r}")
    return mismatches


ENV_DEFAULTS = {"hand_obs": "shoulder", "goal_size": reacher_env.GOAL_SIZE, "goal_speed": reacher_env.GOAL_SPEED}
"""The env settings reproduce_report's probes change, as a run that changed none trained with."""


@pytest.mark.audit
def test_every_report_row_ran_the_config_it_names():
    """Each run a report row quotes trained with the config the row names, field by field as the run recorded it.

    A field removed since a run must have held the value today's code behaves as. The rows naming today's
    defaults name them with no field changed.
    """


    so_far = [row.seeds(*(int(k.rsplit("seed", 1)[1]) for k in row.keys if k in RESULTS))
              for row in report_rows.CHOICES]  # issue 36's candidates: the runs so far
    so_far = [row for row in so_far if row.keys]
    for row in report_rows.ROWS + so_far:
        entries = records.load_entries(RESULTS, row.keys)  # raises if a listed run is missing
        assert entries, row.name
        for e in entries:
            assert not config_mismatches(e["config"], row.config(e["seed"])), (e["key"], row.name)
            assert e["arms"] == row.arms and e["dynamics"] == row.dynamics, e["key"]
            assert e["achieved_at"] == row.achieved_at, e["key"]
            assert {k: e[k] for k in ENV_DEFAULTS} == {**ENV_DEFAULTS, **row.probe}, e["key"]
            assert e["critic"] == "paper" and not e["layer_norm"] and e["final_init"] == 3e-3, e["key"]
    headline = (report_rows.EVAL_1ARM, report_rows.EVAL_20ARM, report_rows.DEFAULT_1ARM, report_rows.FINAL_20ARM)
    for row in headline:  # the headline's rows: today's defaults
        assert row.preset == "default" and not row.fields, row.name
        assert all(not e["stopped"] for e in records.load_entries(RESULTS, row.keys)), row.name
    today = _as_recorded(A.DDPGConfig.for_arms(1, seed=NOTEBOOK_RUN["seed"]))
    assert not config_mismatches(NOTEBOOK_RUN["config"], today), \
        "the notebook's recorded run is of another config than today's default: rerun it"


@pytest.mark.audit
def test_every_course_recipe_run_ran_its_recipe():
    """Section 5's course rows: each run trained the recipe its variant names, on the arms and dynamics it names."""
    rows = report_rows.course_rows(RESULTS)
    for row in rows:
        for e in records.load_entries(RESULTS, row.keys):
            variant = e["key"].split("/")[1]
            assert e["variant"] == variant and row.arms == course.COURSE_RECIPES[variant].arms == e["arms"], e["key"]
            assert not config_mismatches(e["config"], row.config(e["seed"])), e["key"]
            assert e["dynamics"] == row.dynamics == e["key"].split("/")[2], e["key"]
            assert e["quirks"][0].startswith("Gaussian") == (variant == "benchmark"), e["key"]


EVAL_BUDGETS = {1: 200, 20: 150}
"""The episodes each evaluation run was given, by arms."""


@pytest.mark.audit
def test_evaluation_seeds_chose_nothing_and_ran_once_on_one_machine():
    """The headline's evaluation runs: every listed seed, none used by a row the choice rested on, one CPU each."""


    evaluation = {1: report_rows.EVAL_1ARM, 20: report_rows.EVAL_20ARM}
    tuned = {int(k.rsplit("/seed", 1)[1]) for r in report_rows.ROWS if r not in evaluation.values() for k in r.keys}
    assert tuned <= set(report_rows.TUNING_SEEDS), sorted(tuned - set(report_rows.TUNING_SEEDS))
    for arms, row in evaluation.items():
        entries = records.load_entries(RESULTS, row.keys)
        assert sorted(e["seed"] for e in entries) == list(report_rows.EVAL_SEEDS[arms]), row.name
        assert not tuned & set(report_rows.EVAL_SEEDS[arms]), row.name
        assert all(e["budget"] == EVAL_BUDGETS[arms] and not e["stopped"] for e in entries), row.name
        machines = {tuple(e[name] for name in results.MACHINE) for e in entries}
        assert len(machines) == 1, f"{row.name}: minutes compare within one machine"
        assert all(e["key"].startswith("eval/") for e in entries)


def test_aggregates_order_an_unsolved_run_after_every_solved_one():
    """rliable's median and IQM over runs where one did not solve: it counts as beyond the budget, never a number."""
    runs = [{"solved_episode": x} for x in (120, 130, 140, 150, 160, 170, 180, 190, 200, None)]
    a = records.aggregates(runs, reps=2_000)
    assert (a["runs"], a["solved"], a["worst"]) == (10, 9, float("inf"))
    assert a["median"] == 165 and a["iqm"] == pytest.approx(165)  # the middle half: 140-190
    assert a["median_ci"][0] <= 165 <= a["median_ci"][1] and a["iqm_ci"][0] < 165 < a["iqm_ci"][1]
    half_unsolved = records.aggregates([{"solved_episode": x} for x in (100, 110, None, None)], reps=2_000)
    assert half_unsolved["iqm"] == float("inf") and half_unsolved["median_ci"][1] == float("inf")
    assert "> budget" in records.interval_text(half_unsolved["median_ci"])



def test_aggregates_repeat_whatever_numpys_global_generator_holds():
    """rliable resamples from numpy's global generator: the intervals must not move with it, nor move it."""
    episodes = (120.0, 135.0, 150.0, 151.0, 170.0, 199.0, float("inf"))
    intervals = []
    for state in (1, 2):
        np.random.seed(state)
        records._aggregates.cache_clear()
        intervals.append(records._aggregates(episodes, 500, 0)["iqm_ci"])
        after = np.random.rand()
        np.random.seed(state)
        assert after == np.random.rand(), "the caller's global generator was moved"
    assert intervals[0] == intervals[1]

@pytest.mark.audit
def test_budget_records_timed_todays_variants():
    """speed.py budget's records: today's default and its VARIANTS, and the updates it counted of each."""
    import speed

    for arms in (1, 20):
        entry = RESULTS[f"budget/{arms}arm"]
        assert not config_mismatches(entry["default_config"], _as_recorded(A.DDPGConfig.for_arms(arms, seed=0))), \
            "rerun benchmarks/speed.py budget"
        assert entry["target_minutes"] == speed.TARGET_MINUTES[arms] and entry["threads"] == 1
        rows = {r["variant"]: r for r in entry["rows"]}
        assert list(rows) == list(speed.VARIANTS)
        for name, row in rows.items():
            cfg = A.DDPGConfig.for_arms(arms, **speed.VARIANTS[name])
            learns = not name.startswith("no learning")
            updates = reacher_env.MAX_EPISODE_STEPS // cfg.learn_every * cfg.learn_updates
            assert row["updates_an_episode"] == (updates if learns else 0), name
            assert row["seconds"] == min(row["seconds_all"]) and len(row["seconds_all"]) == entry["rounds"]


@pytest.mark.audit
def test_main_report_fits_a_sitting_and_has_no_placeholder_left():
    main, appendix = REPORT.split("\n# Appendix\n")
    read = re.sub(r"<!--.*?-->", "", main)  # what a reviewer reads: the generator's markers are invisible
    assert len(read) <= 12_000, len(read)
    # The appendix holds what a reviewer checks; the lab notebook stays in results.json.
    assert len(re.sub(r"<!--.*?-->", "", appendix)) <= 20_000
    assert not re.search(r"\b[A-Z][A-Z_]{5,}\b(?!`)", REPORT.replace("README", "")), "a placeholder is left"


@pytest.mark.audit
def test_results_entries_are_of_their_kinds_fields_with_their_provenance():
    """Every entry has its kind's fields (``results.KINDS``) and provenance, and no other: no reader fills one in."""
    for key, entry in RESULTS.items():
        if key == "archive":  # earlier sessions' runs, in the shapes those sessions left
            assert entry["note"] and all("added_in_commit" in e and "typed_in" in e for e in entry["runs"].values())
            continue
        assert results.kind_problems(entry) == [], key
        assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", entry["commit"]), (key, entry["commit"])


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
