"""Episodes and wall time to solve, per seed, recorded in results.json.

Trains a fresh agent with the default config (or the N-arm preset) on each
seed, until the trailing 100-episode mean reaches 30 or the budget runs out,
evaluates the greedy policy on 100 unseen episodes, prints one line per seed,
and stores each run in results.json under ``solve/<arms>arm/seed<seed>`` (the
prefix and a label are options, for probes of other settings).
Run one at a time: the machine's two cores are the budget being measured.

    python benchmarks/bench_solve.py --seeds 0 1 2 --arms 1 [--episodes 300]
"""

from __future__ import annotations

import argparse
import ast
import os
import signal
import sys

import torch
from records import EVAL_SEED, make_env

import agent as A
import reacher_env
import relabel
import results
import training as T

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--arms", type=int, default=1)
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--preset", default="default", choices=sorted(A.PRESETS),
                        help="named config (agent.PRESETS) that --set overrides")
    parser.add_argument("--dynamics", default=reacher_env.DEFAULT_DYNAMICS, choices=sorted(reacher_env.DYNAMICS),
                        help="the env's dynamics")
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    parser.add_argument("--label", default="", help="suffix of the results key, for variants")
    parser.add_argument("--prefix", default="solve", help="first part of the results key (tuning: a probe)")
    parser.add_argument("--checkpoint-dir", default=None,
                        help="keep each seed's best weights here (<dir>/seed<seed>/checkpoint_*.pth)")
    parser.add_argument("--achieved-at", choices=relabel.ACHIEVED_AT, default="circle",
                        help="probe: where relabelled goals near the hand go (relabel.relabel_goals)")
    parser.add_argument("--progress", action="store_true", help="show train()'s progress bar")
    parser.add_argument("--threads", type=int, default=None,
                        help="torch threads (default: torch's own choice; 1 for two seeds side by side)")
    parser.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE",
                        help="override config fields, e.g. --set n_step=1 ou_sigma=0.2")
    args = parser.parse_args()
    overrides = {}
    for item in args.set:
        name, value = item.split("=", 1)
        overrides[name] = type(getattr(A.DDPGConfig(), name))(ast.literal_eval(value))  # numbers, bools, tuples
    if args.threads is not None:
        torch.set_num_threads(args.threads)
    # A stop by `kill` (SIGTERM), as by Ctrl-C, ends train() cleanly: the run so far is recorded, flagged.
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    for seed in args.seeds:
        cfg = A.DDPGConfig.for_arms(args.arms, args.preset, seed=seed, **overrides)
        env = make_env(args.arms, args.dynamics)
        # The Agent uses relabel only when cfg.relabel_share is above 0.
        agent = A.Agent(33, 4, cfg, "cpu", num_arms=args.arms, relabel=relabel.goal_relabeller(env, args.achieved_at))
        checkpoint_dir = None
        if args.checkpoint_dir is not None:
            checkpoint_dir = os.path.join(args.checkpoint_dir, f"seed{seed}")
            os.makedirs(checkpoint_dir, exist_ok=True)
        result = T.train(env, agent, args.episodes, checkpoint_dir=checkpoint_dir, progress=args.progress)
        evaluation = T.evaluate(make_env(20, args.dynamics), agent, n_episodes=100, seed=EVAL_SEED)  # quick
        entry = results.run_entry(
            result, cfg, seed=seed, arms=args.arms, budget=args.episodes, dynamics=args.dynamics,
            command=" ".join(["python benchmarks/bench_solve.py", *sys.argv[1:]]),
            evaluation=evaluation, eval_weights="final", eval_seed=EVAL_SEED,
            preset=args.preset, overrides=overrides, achieved_at=args.achieved_at)
        key = f"{args.prefix}/{args.arms}arm{args.label}/seed{seed}"
        results.save_result(args.results, key, entry)
        print(f"{key}: solved at {result.solved_episode} episodes in "
              f"{entry['solved_minutes']} min (ran {len(result.scores)} episodes, {entry['wall_minutes']} min), "
              f"best mean100 {entry['best_mean100']}, eval {entry['eval_mean']} +- {entry['eval_std']}",
              flush=True)
    print(f"machine: {results.machine_info()}")


if __name__ == "__main__":
    main()
