"""Greedy scores of saved actor weights, split by the goal's speed: a diagnostic of plateaus.

Each episode draws the goal's speed u ~ U(-1, 1) (its sign is the direction it
circles in). A policy stuck on a plateau may have learned some goals and not
others; this prints the mean score in four bins of u, for the weights and for
the hand-written controller on the same episodes.

Records the bins in results.json under ``by_goal_speed/<checkpoint file>``.

    python benchmarks/score_by_goal.py checkpoint_actor.pth [--episodes 100] [--seed 10000]
"""

from __future__ import annotations

import argparse
import os

import gymnasium as gym
import numpy as np

import agent as A
import reacher_env
import results
import training as T
from controller import jacobian_controller
from model import Actor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

BINS = (-1.0, -0.5, 0.0, 0.5, 1.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("actor", help="an actor checkpoint (state_dict)")
    parser.add_argument("--episodes", type=int, default=100, help="a multiple of 20")
    parser.add_argument("--seed", type=int, default=10_000)
    parser.add_argument("--units", type=int, nargs=2, default=list(A.DDPGConfig().actor_units))
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args()

    actor = Actor(33, 4, seed=0, fc1_units=args.units[0], fc2_units=args.units[1])
    A.load_weights(actor, args.actor)
    envs = gym.make_vec(reacher_env.ENV_ID, num_envs=20, vectorization_mode="vector_entry_point")
    scores = T.evaluate(envs, actor, args.episodes, args.seed)
    single = gym.make(reacher_env.ENV_ID)
    physics = single.unwrapped.physics
    controller = T.evaluate(single, lambda s: jacobian_controller(physics), args.episodes, args.seed)
    # Arm i of the vector env played the episode of a single env reset with seed + i.
    speeds = np.array([single.reset(seed=args.seed + i)[0][32] for i in range(args.episodes)])
    print(f"{args.actor}: {args.episodes} greedy episodes from seed {args.seed}, mean {scores.mean():.2f}")
    print("goal speed u (degrees/tick) | episodes | weights | controller")
    bins = []
    for lo, hi in zip(BINS[:-1], BINS[1:], strict=True):
        inside = (speeds >= lo) & (speeds < hi) if hi < BINS[-1] else (speeds >= lo)
        print(f"[{lo:+.1f}, {hi:+.1f}) | {inside.sum():3d} | {scores[inside].mean():6.2f} | "
              f"{controller[inside].mean():6.2f}")
        bins.append({"speeds": [lo, hi], "episodes": int(inside.sum()),
                     "weights": round(float(scores[inside].mean()), 2),
                     "controller": round(float(controller[inside].mean()), 2)})
    key = f"by_goal_speed/{os.path.relpath(os.path.abspath(args.actor), ROOT)}"
    results.save_result(args.results, key, {"kind": "by_goal_speed", "mean": round(float(scores.mean()), 2),
                                           "bins": bins, "episodes": args.episodes, "seed": args.seed,
                                           **results.provenance()})


if __name__ == "__main__":
    main()
