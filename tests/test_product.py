"""Tests of the product as users meet it: the committed weights, notebook, report, README, CI, lint."""

from __future__ import annotations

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
    assert f"solved in **{NOTEBOOK_RUN['solved_episode']} episodes**" in REPORT
    assert f"{NOTEBOOK_RUN['solved_minutes']:.1f} minutes" in REPORT
    assert f"**{NOTEBOOK_RUN['eval_mean']:.2f}**" in REPORT
    assert f"random policy scores {NOTEBOOK_RUN['random_mean']:.2f}" in REPORT
    assert f"gravity compensation scores {NOTEBOOK_RUN['controller_mean']:.2f}" in REPORT
    assert f"those of episode {NOTEBOOK_RUN['checkpoint_episode']} " in REPORT
    for key, run in RESULTS.items():
        if key.startswith("solve/"):
            assert f"`{key}`" in REPORT, f"Report.md quotes every recorded run: {key}"
            if run["solved_episode"] is not None:
                assert str(run["solved_episode"]) in REPORT


def test_report_shows_the_config_table():
    assert A.DDPGConfig().to_markdown() in REPORT
    assert "![" in REPORT and "scores.png" in REPORT and "trained_arm.gif" in REPORT


def test_docs_quote_the_env_constants():
    readme = (ROOT / "README.md").read_text()
    assert reacher_env.ENV_ID in readme and reacher_env.ENV_ID in REPORT
    for text in ("33", "0.01", "1000 steps", "150"):
        assert text in REPORT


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


def test_results_file_records_machine_and_config():
    for key, run in RESULTS.items():
        if key == "notebook" or key.startswith("solve/"):
            assert run["machine"] and run["config"]["seed"] == run["seed"]
            assert np.isfinite(run["wall_minutes"])


def test_report_probe_table_matches_the_results_file():
    """Each probe row quotes the 10-episode means of episodes 41-50, 71-80, 91-100, 111-120 of its run."""
    rows = re.findall(r"^\| `([^`]+)` \| [^|]+ \| ([\d.]+|-) / ([\d.]+|-) / ([\d.]+|-) / ([\d.]+|-) \|", REPORT, re.M)
    assert len(rows) >= 5
    for key, *quoted in rows:
        run = RESULTS[key]
        scores = run.get("scores")
        blocks = ([float(np.mean(scores[i:i + 10])) if len(scores) >= i + 10 else None for i in range(0, 120, 10)]
                  if scores else run["per10"] + [None] * 12)
        for text, block in zip(quoted, (blocks[4], blocks[7], blocks[9], blocks[11]), strict=True):
            if text == "-":
                assert block is None, (key, text)
            else:
                assert block == pytest.approx(float(text), abs=0.006), (key, text, block)


def test_report_sb3_table_matches_the_results_file():
    """Each SB3 row quotes its run's minutes, 10-episode means of episodes 41-50 / 91-100 / 141-150, trailing mean."""
    rows = re.findall(r"^\| `(sb3/[^`]+)` \| ([\d.]+) \| ([\d.]+) / ([\d.]+) / ([\d.]+) \| ([\d.]+) \|", REPORT, re.M)
    assert len(rows) == 2
    for key, minutes, *quoted in rows:
        run = RESULTS[key]
        scores = run["scores"]
        assert float(minutes) == pytest.approx(run["wall_minutes"], abs=0.06)
        expected = [np.mean(scores[40:50]), np.mean(scores[90:100]), np.mean(scores[140:150]),
                    np.mean(scores[-100:])]
        for text, value in zip(quoted, expected, strict=True):
            assert float(text) == pytest.approx(value, abs=0.006), (key, text, value)
