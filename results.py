"""Showing and recording results: the plot of scores, frames and GIFs of the arm, the results file.

Every entry of the results file (``results.json``) carries its provenance: the
command that made it, the git commit (``+dirty`` when tracked files had
changes), the date and the machine; :func:`save_result` refuses an entry
without them. A training run's entry is built by one function,
:func:`run_entry`, for the notebook and every benchmark alike.
``benchmarks/report_tables.py`` turns the file into Report.md's tables.
"""

from __future__ import annotations

import datetime
import os
import subprocess
import sys
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from agent import DDPGConfig, atomic_write
from training import SOLVED_SCORE, TrainResult

ROOT = os.path.dirname(os.path.abspath(__file__))
PROVENANCE = ("command", "commit", "date", "machine")
"""Fields every results entry must have."""


def record_frames(env: gym.Env, policy: Callable[[np.ndarray], np.ndarray], n_steps: int,
                  seed: int | None = None, every: int = 1) -> list[np.ndarray]:
    """Frames of ``policy`` acting in ``env`` (made with ``render_mode="rgb_array"``).

    Args:
        env: A single env that renders rgb_array frames.
        policy: Maps an observation (S,) to an action (A,).
        n_steps: Env steps to run.
        seed: Reset seed.
        every: Keep one frame every ``every`` steps.

    Returns:
        The frames, each (H, W, 3) uint8.
    """
    obs, _ = env.reset(seed=seed)
    frames = [env.render()]
    for t in range(1, n_steps + 1):
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        if t % every == 0:
            frames.append(env.render())
        if terminated or truncated:
            break
    return frames


def plot_scores(result: TrainResult, path: str | os.PathLike | None = None, title: str = ""):
    """Plot each episode's score, the 100-episode running mean, the bar at 30 and the solving episode.

    Args:
        result: What :func:`train` returned.
        path: Where to save the figure as PNG (None: do not save).
        title: Figure title.

    Returns:
        The matplotlib Figure.
    """
    import matplotlib.pyplot as plt

    episodes = np.arange(1, len(result.scores) + 1)
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=100)
    ax.plot(episodes, result.scores, color="tab:blue", alpha=0.45, lw=1, label="episode score")
    ax.plot(episodes, result.means, color="tab:blue", lw=2, label="mean of the last 100 episodes")
    ax.axhline(SOLVED_SCORE, color="tab:red", ls="--", lw=1, label=f"solved: mean {SOLVED_SCORE:g}")
    if result.solved_episode is not None:
        ax.axvline(result.solved_episode, color="tab:green", ls=":", lw=1.5,
                   label=f"solved at episode {result.solved_episode}")
    ax.set_xlabel("episode")
    ax.set_ylabel("score")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    if path is not None:
        atomic_write(path, lambda f: fig.savefig(f, format="png"))
    return fig


def machine_info() -> str:
    """A one-line description of this machine: CPU model, cores, torch threads."""
    import platform

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, torch {torch.__version__} with {torch.get_num_threads()} threads"


def save_gif(path: str | os.PathLike, frames: list[np.ndarray], fps: float = 12.5) -> None:
    """Write ``frames`` (each (H, W, 3) uint8) as a looping GIF, atomically."""
    import imageio.v3 as iio

    atomic_write(path, lambda f: iio.imwrite(f, np.stack(frames), extension=".gif",
                                              duration=1000 / fps, loop=0))


def save_result(path: str | os.PathLike, key: str, entry: dict[str, Any]) -> None:
    """Store ``entry`` under ``key`` in the JSON results file at ``path``, atomically.

    Other keys in the file are kept. Values must be plain JSON numbers, strings,
    lists and dicts. A lock beside the file serialises writers.

    Raises:
        ValueError: ``entry`` lacks one of :data:`PROVENANCE` (see :func:`provenance`).
    """
    import fcntl
    import json

    missing = [name for name in PROVENANCE if not entry.get(name)]
    if missing:
        raise ValueError(f"a results entry needs {', '.join(PROVENANCE)}; {key!r} lacks {', '.join(missing)} "
                         "(add results.provenance(...) to it)")
    path = os.fspath(path)
    # A lock beside the file: two runs side by side that finish together must not lose each other's entry.
    with open(path + ".lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        data: dict[str, Any] = {}
        if os.path.exists(path):
            with open(path) as f:
                data = json.load(f)
        data[key] = entry
        text = json.dumps(data, indent=1, sort_keys=True) + "\n"
        atomic_write(path, lambda f: f.write(text.encode()))


EVAL_WEIGHTS = ("final", "checkpoint")
"""Which weights a run's greedy evaluation scored: the agent's at the end of training, or the checkpoint's."""


def run_entry(result: TrainResult, config: DDPGConfig, *, seed: int, arms: int, budget: int, dynamics: str,
              command: str, evaluation: np.ndarray | None = None, eval_weights: str | None = None,
              eval_seed: int | None = None, **extra: Any) -> dict[str, Any]:
    """The results entry of one training run: what every reader may rely on, then ``extra``.

    Args:
        result: What :func:`training.train` returned.
        config: The config it trained with.
        seed: The run's seed.
        arms: Arms it trained (1, or N of a vector env).
        budget: The most episodes it was given.
        dynamics: The env's ``dynamics`` (``reacher_env.DYNAMICS`` or a probe's spec).
        command: How to repeat it.
        evaluation: Greedy scores (no noise) over unseen episodes, (E,); ``eval_mean`` and ``eval_std`` in the
            entry. Needs ``eval_weights`` and ``eval_seed``.
        eval_weights: Which weights ``evaluation`` scored: one of :data:`EVAL_WEIGHTS`.
        eval_seed: Reset seed of the first evaluation episode.
        **extra: Fields of the run's own (a probe's settings, a preset's name).

    Raises:
        ValueError: an evaluation without its weights or seed, or weights not in :data:`EVAL_WEIGHTS`.
    """
    import dataclasses

    entry: dict[str, Any] = {"seed": seed, "arms": arms, "budget": budget, "dynamics": dynamics,
                             **result.to_entry(), "config": dataclasses.asdict(config)}
    if evaluation is not None:
        if eval_weights not in EVAL_WEIGHTS or eval_seed is None:
            raise ValueError(f"an evaluation needs eval_weights (one of {EVAL_WEIGHTS}) and eval_seed, got "
                             f"{eval_weights!r} and {eval_seed!r}")
        entry.update(eval_mean=round(float(np.mean(evaluation)), 2), eval_std=round(float(np.std(evaluation)), 2),
                     eval_episodes=len(evaluation), eval_seed=eval_seed, eval_weights=eval_weights)
    return {**entry, **extra, **provenance(command)}


OUTPUTS = ("results.json", "*.pth", "*.png", "*.gif")
"""Files that runs write (results, weights, plots, videos): they do not make a checkout dirty."""


def git_commit(root: str | os.PathLike = ROOT) -> str:
    """The checkout's commit, with ``+dirty`` when tracked files other than :data:`OUTPUTS` differ from it.

    Returns "unknown" outside a git checkout.
    """
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=True).stdout.strip()

    try:
        commit = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no", "--", ".", *(f":!{p}" for p in OUTPUTS))
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + ("+dirty" if dirty else "")


LOADED_COMMIT = git_commit()
"""The commit of the code this process runs: taken when this module is first imported, at a run's start, so that
commits (or edits) made while a run goes on do not change what its entry records."""


def provenance(command: str | None = None) -> dict[str, str]:
    """Command, commit (:data:`LOADED_COMMIT`), date and machine, for a results entry.

    Args:
        command: How to repeat the run; defaults to this process's command line.
    """
    if command is None:
        command = " ".join(["python", os.path.relpath(sys.argv[0], ROOT) if sys.argv[0] else "-", *sys.argv[1:]])
    return {"command": command, "commit": LOADED_COMMIT, "date": datetime.date.today().isoformat(),
            "machine": machine_info()}
