"""What the benchmark scripts and the report share: the env a run trains on, and reading the results file.

The env (:func:`make_env`) and the first evaluation seed of every training benchmark; and what the seed
harness (``sweep.py``) and the report (``report_tables.py``) both read off ``results.json``: runs by key,
their summaries, rliable's aggregates and the report's formatters. An unsolved run counts as beyond its
budget, never as a number: its solve episode is inf, and a median or an interval bound that reaches one is
"> budget".
"""

from __future__ import annotations

import functools
import math
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
from dynamics_spec import make_dynamics

import reacher_env

EVAL_SEED = 10_000
"""Reset seed of the first greedy evaluation episode (the notebook's)."""


def make_env(arms: int, dynamics: str = reacher_env.DEFAULT_DYNAMICS) -> gym.Env | gym.vector.VectorEnv:
    """The arm a benchmark trains on: one env, or a vector env of ``arms`` arms, on ``dynamics`` (a spec)."""
    physics = make_dynamics(dynamics)
    if arms == 1:
        return gym.make(reacher_env.ENV_ID, dynamics=physics)
    return gym.make_vec(reacher_env.ENV_ID, num_envs=arms, vectorization_mode="vector_entry_point",
                        dynamics=physics)


NEVER_LEARNT_BELOW = 10.0
"""A run that did not solve "never learnt" if its best trailing mean stayed under this (a third of the bar);
otherwise it was cut off while climbing."""


def never_learnt(entry: dict) -> bool:
    """Whether a run that did not solve never learnt (else it was cut off while climbing)."""
    return entry["best_mean100"] < NEVER_LEARNT_BELOW


def unsolved_kinds(entries: list[dict]) -> tuple[int, int]:
    """How many of the runs that did not solve never learnt, and how many were cut off while climbing."""
    unsolved = [e for e in entries if e["solved_episode"] is None]
    never = sum(never_learnt(e) for e in unsolved)
    return never, len(unsolved) - never


def median_or_inf(values: list[float]) -> float:
    """Median where math.inf stands for an unsolved run (so it can be the answer)."""
    return float(np.median(values)) if values else math.nan


def fmt(x: float, digits: int = 0) -> str:
    """A figure for a table: "> budget" for inf (an unsolved run), "-" for NaN (none)."""
    if math.isinf(x):
        return "> budget"
    return f"{x:.{digits}f}" if not math.isnan(x) else "-"


def summarise(entries: list[dict]) -> dict:
    """Solve rate, median and worst episodes, median minutes, mean greedy score of a sweep's runs."""
    episodes = [e["solved_episode"] if e["solved_episode"] is not None else math.inf for e in entries]
    minutes = [e["solved_minutes"] if e["solved_minutes"] is not None else math.inf for e in entries]
    return {
        "runs": len(entries), "solved": sum(e["solved_episode"] is not None for e in entries),
        "budget": max(e["budget"] for e in entries) if entries else 0,
        "median_episodes": median_or_inf(episodes), "worst_episodes": max(episodes, default=math.nan),
        "median_minutes": median_or_inf(minutes), "eval_mean": float(np.mean([e["eval_mean"] for e in entries])),
        "train_minutes": float(sum(e["wall_minutes"] for e in entries)),
    }


def solve_episodes(entries: list[dict]) -> np.ndarray:
    """Each run's solving episode, inf where it did not solve within its budget: (runs,)."""
    return np.array([e["solved_episode"] if e["solved_episode"] is not None else math.inf for e in entries], float)


def aggregates(entries: list[dict], reps: int = 20_000, seed: int = 0) -> dict[str, Any]:
    """The solve episode's median and interquartile mean with 95% bootstrap intervals (rliable), as Agarwal et al.

    An unsolved run counts as infinitely many episodes (its place in the order is all that is known), so an
    aggregate or a bound that reaches one is "> budget". One task, so the stratified bootstrap is over runs.
    The bootstrap takes seconds, so each set of solve episodes is computed once (the report quotes a row twice).
    """
    return dict(_aggregates(tuple(solve_episodes(entries)), reps, seed))


@functools.cache
def _aggregates(episodes: tuple[float, ...], reps: int, seed: int) -> dict[str, Any]:
    """:func:`aggregates` of the solve episodes (inf: unsolved); the same seed gives the same intervals."""
    x = np.array(episodes, float)[:, None]  # (runs, tasks = 1)
    # Trap: rliable 1.2's resampler draws from numpy's global generator and ignores random_state, so the
    # intervals moved between processes. Seed the global generator for the call and put its state back.
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        point, interval = _interval_estimates(x, reps, seed)
    finally:
        np.random.set_state(saved)
    # A bound among unsolved runs comes back NaN (the percentile interpolates inf - inf): it is "> budget".
    interval = np.where(np.isnan(interval["x"]), math.inf, interval["x"])
    (median, iqm), ((median_lo, iqm_lo), (median_hi, iqm_hi)) = point["x"], interval
    return {"median": median, "median_ci": (median_lo, median_hi), "iqm": iqm, "iqm_ci": (iqm_lo, iqm_hi),
            "runs": len(x), "solved": int(np.isfinite(x).sum()), "worst": float(x.max())}


def _interval_estimates(x: np.ndarray, reps: int, seed: int) -> tuple[dict, dict]:
    """The percentile bootstrap (rliable's) of the median and IQM of x: (runs, 1) -> point (2,), interval (2, 2)."""
    from rliable import library as rly
    from rliable import metrics

    with warnings.catch_warnings():
        # rliable 1.2 hands arch the random_state that arch 7 deprecates, and the percentiles of resamples
        # with unsolved runs compute inf - inf: both handled here, so quiet.
        warnings.simplefilter("ignore", FutureWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        return rly.get_interval_estimates(
            {"x": x}, lambda s: np.array([np.median(s), metrics.aggregate_iqm(s)]), reps=reps,
            random_state=np.random.RandomState(seed))


def interval_text(ci: tuple[float, float]) -> str:
    """A 95% interval as "lo-hi", or "lo to > budget" where a bound falls among unsolved runs."""
    return f"{fmt(ci[0])}-{fmt(ci[1])}" if math.isfinite(ci[1]) else f"{fmt(ci[0])} to {fmt(ci[1])}"


def summary_row(name: str, s: dict) -> str:
    """One Markdown row: configuration, solved, median and worst episodes, median minutes, greedy eval."""
    return (f"| {name} | {s['solved']}/{s['runs']} | {fmt(s['median_episodes'])} | "
            f"{fmt(s['worst_episodes'])} | {fmt(s['median_minutes'], 1)} | {s['eval_mean']:.2f} |")


SUMMARY_HEADER = ("| configuration | solved | median episodes | worst episodes | median minutes | greedy eval |\n"
                  "|---|---|---|---|---|---|")


def run_keys(prefix: str, arms: int, label: str, seeds: list[int]) -> list[str]:
    """The results keys of one configuration's seeds, as bench_solve.py names them."""
    return [f"{prefix}/{arms}arm{label}/seed{seed}" for seed in seeds]


ARCHIVE = "archive/runs/"


def find_entry(data: dict, key: str) -> dict | None:
    """The run under ``key`` of a results dict, or None (``archive/runs/KEY`` reaches the archive)."""
    if key.startswith(ARCHIVE):
        return data.get("archive", {}).get("runs", {}).get(key[len(ARCHIVE):])
    return data.get(key)


def load_entries(data: dict, keys: list[str]) -> list[dict]:
    """The recorded runs under ``keys`` of a results dict; raises KeyError for a missing one."""
    entries = []
    for key in keys:
        entry = find_entry(data, key)
        if entry is None:
            raise KeyError(f"no run recorded under {key!r}")
        entries.append(dict(entry, key=key))
    return entries


def recorded(data: dict, keys: list[str]) -> list[dict]:
    """The runs under ``keys`` recorded so far (a row may list seeds whose runs stopped or have yet to run)."""
    return load_entries(data, [k for k in keys if find_entry(data, k) is not None])


def seeds_text(entries: list[dict]) -> str:
    """The entries' seeds, three or more consecutive ones as a range: "0-13, 100-103, 107"."""
    seeds, parts, start = sorted(e["seed"] for e in entries), [], 0
    for i in range(1, len(seeds) + 1):
        if i == len(seeds) or seeds[i] != seeds[i - 1] + 1:
            run = seeds[start:i]
            parts += [f"{run[0]}-{run[-1]}"] if len(run) > 2 else [str(seed) for seed in run]
            start = i
    return ", ".join(parts)


def seconds_an_episode(entries: list[dict]) -> float:
    """Wall seconds an episode over recorded runs, each weighted by its episodes."""
    return 60 * sum(e["wall_minutes"] for e in entries) / sum(e["episodes_run"] for e in entries)


def minutes_to_solve(entries: list[dict]) -> np.ndarray:
    """Each run's minutes to solve, an unsolved run's at its whole budget (the schedule's rule), (runs,).

    A run that stopped unsolved before its budget counts at its budget in its own seconds an episode.
    """
    return np.array([e["solved_minutes"] if e["solved_minutes"] is not None
                     else e["wall_minutes"] * e["budget"] / e["episodes_run"] for e in entries])
