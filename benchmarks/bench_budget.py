"""What a training episode costs, per configuration, and how many episodes the minutes targets afford.

The targets (:data:`TARGET_MINUTES`) are the median minutes to solve that
the project aims at on a 2-core machine. This times whole training episodes
(env steps, acting, storing and the learning phases, as ``training.train`` runs
them) of the default and of other schedules and sizes: the previous default,
fewer and larger batches, smaller networks, and no learning at all (the
floor set by the env and the actor alone). The variants
run in turns, one episode each a round, so all see the same machine load; the
first round is not timed (learning starts in it), and each variant keeps its
fastest episode of the timed rounds. It prints each variant's seconds an
episode, its ratio to the default and the episodes the target affords, and
records them in results.json under ``budget/<arms>arm``.

One torch thread by default, as a seed of ``sweep.py`` runs, but alone on the
machine: a sweep's two seeds side by side run somewhat slower each.

    python benchmarks/bench_budget.py [--arms 1] [--rounds 3] [--threads 1]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
from typing import Any

import torch
from bench_solve import make_env

import agent as A
import relabel
import results
import training as T

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TARGET_MINUTES = {1: 6.0, 20: 4.0}
"""The median minutes to solve aimed at, on a 2-core machine: one arm, twenty arms."""
SMALL, TINY = dict(actor_units=(128, 64), critic_units=(128, 64)), dict(actor_units=(64, 64), critic_units=(64, 64))
VARIANTS: dict[str, dict[str, Any]] = {
    "the default": {},
    "15 updates of batch 128 every 10 steps": dict(learn_updates=15, batch_size=128),
    "5 updates of batch 256 every 10 steps": dict(learn_updates=5, batch_size=256),
    "5 updates of batch 256 every 10 steps, networks 128/64": dict(SMALL, learn_updates=5, batch_size=256),
    "15 updates of batch 128 every 10 steps, networks 128/64": dict(SMALL, learn_updates=15, batch_size=128),
    "15 updates of batch 32 every 10 steps, networks 64/64": dict(TINY, learn_updates=15, batch_size=32),
    "no learning (env, acting, storing)": dict(warmup=10**9),
}
"""Each variant's ``DDPGConfig`` fields over the arm count's default (``DDPGConfig.for_arms``): schedules
named in full, so that a change of the default leaves their meaning as it was."""


def affordable(seconds: float, minutes: float) -> int:
    """Whole episodes of ``seconds`` each that fit in ``minutes``."""
    if not seconds > 0:
        raise ValueError(f"seconds an episode must be > 0, got {seconds!r}")
    return math.floor(minutes * 60 / seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", type=int, default=1, choices=sorted(TARGET_MINUTES))
    parser.add_argument("--rounds", type=int, default=3, help="timed rounds, after one untimed")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args()
    if args.rounds < 1 or args.threads < 1:
        parser.error(f"--rounds and --threads must be >= 1, got {args.rounds} and {args.threads}")
    torch.set_num_threads(args.threads)
    minutes = TARGET_MINUTES[args.arms]
    runs: dict[str, tuple[Any, A.Agent]] = {}
    for name, fields in VARIANTS.items():
        # warmup 0: every timed episode runs its full schedule of learning phases.
        cfg = A.DDPGConfig.for_arms(args.arms, **{"warmup": 0, "seed": 0, **fields})
        env = make_env(args.arms)
        runs[name] = (env, A.Agent(33, 4, cfg, "cpu", num_arms=args.arms, relabel=relabel.goal_relabeller(env)))
    seconds: dict[str, list[float]] = {name: [] for name in VARIANTS}
    updates: dict[str, set[int]] = {name: set() for name in VARIANTS}  # counted, not computed from the schedule
    for r in range(args.rounds + 1):
        for name, (env, agent) in runs.items():
            done, t0 = agent.updates, time.perf_counter()
            T.train(env, agent, n_episodes=1, seed=r, checkpoint_dir=None, stop_when_solved=False, progress=False)
            if r > 0:
                seconds[name].append(time.perf_counter() - t0)
                updates[name].add(agent.updates - done)
    base = min(seconds["the default"])
    print(f"machine: {results.machine_info()}")
    print(f"{args.arms} arm(s), {args.threads} torch thread(s), fastest of {args.rounds} episodes; "
          f"target {minutes:g} minutes")
    rows = []
    for name in runs:
        best, (n_updates,) = min(seconds[name]), updates[name]  # every timed episode made as many updates
        rows.append({"variant": name, "overrides": {k: list(v) if isinstance(v, tuple) else v
                                                    for k, v in VARIANTS[name].items()},
                     "updates_an_episode": n_updates, "seconds": round(best, 2),
                     "seconds_all": [round(s, 2) for s in seconds[name]],
                     "ratio": round(best / base, 2), "affordable_episodes": affordable(best, minutes)})
        print(f"  {name:55s} {n_updates:5d} updates {best:6.2f} s an episode {best / base:5.2f}x the default "
              f"{affordable(best, minutes):5d} episodes in {minutes:g} min")
    default = dataclasses.asdict(A.DDPGConfig.for_arms(args.arms, seed=0))
    results.save_result(args.results, f"budget/{args.arms}arm", {
        "arms": args.arms, "threads": torch.get_num_threads(), "rounds": args.rounds, "target_minutes": minutes,
        "default_config": default, "rows": rows, **results.provenance()})


if __name__ == "__main__":
    main()
