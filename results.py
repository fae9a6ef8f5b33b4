"""Showing and recording results: the plot of scores, frames and GIFs of the arm, the results file.

Every entry of the results file (``results.json``) names its ``kind`` and
carries its provenance: the command that made it, the git commit (``+dirty``
when tracked files had changes), the date and the machine (CPU, cores, torch's
threads and version). Each kind has fixed fields (:data:`KINDS`), and
:func:`save_result` refuses an entry with one missing or one of no kind. A
training run's entry is built by one function, :func:`run_entry`, for the
notebook and every benchmark alike.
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
from model import FINAL_INIT
from reacher_env import GOAL_SIZE, GOAL_SPEED
from training import SOLVED_SCORE, TrainResult

ROOT = os.path.dirname(os.path.abspath(__file__))
MACHINE = ("cpu", "cores", "threads", "torch")
"""The machine a result came from: the CPU's model name, its cores, torch's threads and torch's version."""
PROVENANCE = ("command", "commit", "date", *MACHINE)
"""Fields every results entry has, beside its ``kind`` and that kind's own (:data:`KINDS`)."""
RUN_FIELDS = (
    "seed", "arms", "budget", "dynamics", "episodes_run", "solved_episode", "solved_minutes", "wall_minutes",
    "best_mean100", "scores", "minutes", "checkpoint_episode", "selection", "stopped", "config",
    "eval_mean", "eval_std", "eval_episodes", "eval_seed", "eval_weights", "preset", "overrides", "critic",
    "layer_norm", "final_init", "achieved_at", "hand_obs", "numbers", "goal_size", "goal_speed", "variant",
    "quirks", "mean_at", "diagnostics", "diagnostics_fixed", "select_seed", "baseline_episodes", "random_mean",
    "controller_mean")
"""A training run's fields (:func:`run_entry`'s Args say what each holds)."""
KINDS: dict[str, tuple[str, ...]] = {
    "run": RUN_FIELDS,
    "harness": ("arms", "seeds", "jobs", "episodes", "elapsed_hours", "episodes_per_hour", "seed_hours",
                "seed_hours_per_hour"),
    "transfer": ("actor", "actor_sha256", "map", "dynamics", "arms", "episodes", "seed", "mean", "std",
                 "episode_means", "scores", "default", "target", "wall_seconds"),
    "dynamics": ("dynamics", "eval_seed", "policies"),
    "random_play": ("dynamics", "eval_seed", "scores", "public", "fit", "fit_level"),
    "by_goal_speed": ("seed", "episodes", "mean", "bins"),
    "budget": ("arms", "rounds", "target_minutes", "default_config", "rows"),
    "env_speed": ("steps", "repeats", "rows"),
    "learner_speed": ("batch", "updates", "repeats", "rows"),
    "learner_phases": ("baseline", "phases", "repeats", "rows", "ms_per_update", "floor_ms", "update_parts_us",
                       "episode_seconds", "profile"),
    "sb3": ("algo", "sb3_version", "defaults", "seed", "episodes_run", "solved_episode", "solved_minutes",
            "wall_minutes", "best_mean100", "last10_mean", "scores", "minutes"),
}
"""The fields of each kind of results entry, beside ``kind`` and :data:`PROVENANCE`: every entry of a kind has exactly
these. ``run``: a training run (:func:`run_entry`); ``harness``: a sweep's throughput; ``transfer``: a Unity-trained
actor played greedily (``benchmarks/unity_policy.py``); ``dynamics``: policies on a dynamics (``probe_dynamics.py
policies``); ``random_play``: the course's random agent (``probe_dynamics.py random``); ``by_goal_speed``: greedy
scores by the goal's speed; ``budget``: seconds a training episode (``speed.py budget``); ``env_speed``: env steps a
second (``speed.py env``); ``learner_speed``: ms an update at one batch size, the course template's style beside;
``learner_phases``: ms an update by phase, with its profile (``speed.py learner``); ``sb3``: SB3's TD3 or DDPG. No
script writes ``harness``, ``by_goal_speed`` or ``sb3`` entries now; each entry's ``command`` and ``commit`` repeat
it."""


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


def machine() -> dict[str, Any]:
    """This machine's :data:`MACHINE` fields: the CPU's model name, its cores, torch's threads and version."""
    import platform

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "threads": torch.get_num_threads(), "torch": torch.__version__}


def machine_info(entry: dict[str, Any] | None = None) -> str:
    """A one-line description of the machine of ``entry``'s :data:`MACHINE` fields (None: of this one)."""
    m = machine() if entry is None else entry
    return f"{m['cpu']}, {m['cores']} cores, torch {m['torch']} with {m['threads']} threads"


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
        ValueError: ``entry`` is not of its kind's fields (:func:`kind_problems`): a kind not in :data:`KINDS`,
            a field missing (:data:`PROVENANCE` among them: add ``results.provenance(...)``) or one of no kind.
    """
    import fcntl
    import json

    problems = kind_problems(entry)
    if problems:
        raise ValueError(f"results entry {key!r}: {'; '.join(problems)}")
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
              eval_seed: int | None = None, preset: str | None = None, overrides: dict[str, Any] | None = None,
              critic: str = "paper", layer_norm: bool = False, final_init: float = FINAL_INIT,
              achieved_at: str = "circle", hand_obs: str = "shoulder", numbers: str = "port",
              goal_size: float = GOAL_SIZE, goal_speed: float = GOAL_SPEED, variant: str | None = None,
              quirks: list[str] | None = None, mean_at: dict[str, float] | None = None,
              diagnostics: dict[str, Any] | None = None, diagnostics_fixed: dict[str, Any] | None = None,
              select_seed: int | None = None, baseline_episodes: int | None = None, random_mean: float | None = None,
              controller_mean: float | None = None) -> dict[str, Any]:
    """The results entry of one training run (kind ``"run"``): every field of :data:`KINDS`'s ``"run"``, always.

    A field that does not apply to a run is None (or its defaults' value, for the settings every run trained
    with), so every run's entry has the same fields and no reader fills one in.

    Args:
        result: What :func:`training.train` returned.
        config: The config it trained with.
        seed: The run's seed.
        arms: Arms it trained (1, or N of a vector env).
        budget: The most episodes it was given.
        dynamics: The env's ``dynamics`` (``reacher_env.DYNAMICS`` or a probe's spec).
        command: How to repeat it.
        evaluation: Greedy scores (no noise) over unseen episodes, (E,); ``eval_mean``, ``eval_std`` and
            ``eval_episodes`` in the entry (None, as are ``eval_seed`` and ``eval_weights``, without one).
            Needs ``eval_weights`` and ``eval_seed``.
        eval_weights: Which weights ``evaluation`` scored: one of :data:`EVAL_WEIGHTS`.
        eval_seed: Reset seed of the first evaluation episode.
        preset: The ``agent.PRESETS`` name the config came from (None: the writer built the config itself, as
            ``benchmarks/reproduce_report.py`` does for its variants).
        overrides: The config fields set over the preset (``--set``); None: none.
        critic: The critic's architecture: ``"paper"``, the DDPG paper's (the action enters at the second layer).
        layer_norm: Whether the networks had layer norm.
        final_init: The bound of the uniform initialisation of each network's last layer.
        achieved_at: Where relabelled goals near the hand went (``relabel.ACHIEVED_AT``).
        hand_obs: The hand's observation columns: ``"shoulder"`` (ours) or ``"segment"`` (the original's,
            a probe of ``benchmarks/reproduce_report.py``).
        numbers: Whose observation and actions the learner saw: ``"port"`` (``reacher_env.OBS_LAYOUT``) or
            ``"unity"`` (the build's 33 numbers and its actions, as ``unity_env.UnityEnvironment`` sends and takes).
        goal_size: The goal's diameter.
        goal_speed: The goal's most degrees a tick.
        variant: The ``reproduce_report`` variant (a reading of the course template or a course recipe), or None.
        quirks: What the variant keeps of the course template that this project fixed (None: not a variant).
        mean_at: A variant's trailing-100 means at episodes 100, 200 and 264, by episode as text (None: not one).
        diagnostics: ``benchmarks/diagnose.py``'s figures of the learner, episode by episode (None: not taken).
        diagnostics_fixed: The settings of those figures (its fixed batch's rows, from when, the bound).
        select_seed: Reset seed of the checkpoint's selection episodes (the notebook's; None elsewhere).
        baseline_episodes: Episodes of the notebook's random and controller baselines.
        random_mean: The notebook's random policy's mean score.
        controller_mean: The notebook's Jacobian controller's mean score.

    Raises:
        ValueError: an evaluation without its weights or seed, or weights not in :data:`EVAL_WEIGHTS`.
    """
    import dataclasses

    evaluated: dict[str, Any] = dict.fromkeys(("eval_mean", "eval_std", "eval_episodes", "eval_seed",
                                               "eval_weights"))
    if evaluation is not None:
        if eval_weights not in EVAL_WEIGHTS or eval_seed is None:
            raise ValueError(f"an evaluation needs eval_weights (one of {EVAL_WEIGHTS}) and eval_seed, got "
                             f"{eval_weights!r} and {eval_seed!r}")
        evaluated.update(eval_mean=round(float(np.mean(evaluation)), 2), eval_std=round(float(np.std(evaluation)), 2),
                         eval_episodes=len(evaluation), eval_seed=eval_seed, eval_weights=eval_weights)
    return {"kind": "run", "seed": seed, "arms": arms, "budget": budget, "dynamics": dynamics,
            **result.to_entry(), "config": dataclasses.asdict(config), **evaluated,
            "preset": preset, "overrides": dict(overrides or {}), "critic": critic, "layer_norm": layer_norm,
            "final_init": final_init, "achieved_at": achieved_at, "hand_obs": hand_obs, "numbers": numbers,
            "goal_size": goal_size, "goal_speed": goal_speed, "variant": variant, "quirks": quirks, "mean_at": mean_at,
            "diagnostics": diagnostics, "diagnostics_fixed": diagnostics_fixed, "select_seed": select_seed,
            "baseline_episodes": baseline_episodes, "random_mean": random_mean,
            "controller_mean": controller_mean, **provenance(command)}


def kind_problems(entry: dict[str, Any]) -> list[str]:
    """How ``entry`` differs from its kind's fields (``kind``, :data:`KINDS`' and :data:`PROVENANCE`); [] if not."""
    kind = entry.get("kind")  # the one field read before the kind is known
    if kind not in KINDS:
        return [f"kind {kind!r} is not one of {sorted(KINDS)}"]
    want = {"kind", *KINDS[kind], *PROVENANCE}
    problems = [f"a {kind} entry lacks {name!r}" for name in sorted(want - set(entry))]
    problems += [f"{name!r} is no field of a {kind} entry" for name in sorted(set(entry) - want)]
    problems += [f"{name} is empty" for name in ("command", "commit", "date") if name in entry and not entry[name]]
    return problems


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
    """Command, commit (:data:`LOADED_COMMIT`), date and the machine's fields (:func:`machine`), for a results entry.

    Args:
        command: How to repeat the run; defaults to this process's command line.
    """
    if command is None:
        command = " ".join(["python", os.path.relpath(sys.argv[0], ROOT) if sys.argv[0] else "-", *sys.argv[1:]])
    return {"command": command, "commit": LOADED_COMMIT, "date": datetime.date.today().isoformat(), **machine()}
