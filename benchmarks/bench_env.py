"""Environment speed, side by side in one process: our arm vs Gymnasium's Reacher-v5.

Prints steps per second of the single env (through ``gym.make``, wrappers and
all, like Reacher-v5), arm-steps per second of the 20-arm vector env, and the
ratios against Reacher-v5. Targets: single >= 1.5x, vector >= 5x per arm-step.
Beside them: the single env on Unity's dynamics and on PhysX's tick (``dynamics="physx"``), and the 20-arm
vector env on PhysX's tick, each against the damped one.
Records its figures in results.json under ``speed/env``.

    python benchmarks/bench_env.py [--steps 20000] [--repeats 10]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np

import reacher_env
import results

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def timed_steps(env: gym.Env | gym.vector.VectorEnv, actions: np.ndarray, seed: int) -> float:
    """Env steps per second over ``actions`` (one row a step), resetting at each episode end."""
    # A single env returns Python bools: testing them with np.any would cost
    # more (about 1.5 us each) than some of the work being measured.
    done = np.any if isinstance(env, gym.vector.VectorEnv) else bool
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if done(terminated) or done(truncated):
            env.reset()
    return len(actions) / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--arms", type=int, default=20)
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args()

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, MuJoCo {reacher_env.mujoco.__version__}")
    envs = {
        "v5": (gym.make("Reacher-v5"), args.steps),
        "single": (gym.make(reacher_env.ENV_ID), args.steps),
        "single_unity": (gym.make(reacher_env.ENV_ID, dynamics="unity"), args.steps),
        "single_physx": (gym.make(reacher_env.ENV_ID, dynamics="physx"), args.steps),
        "vec": (gym.make_vec(reacher_env.ENV_ID, num_envs=args.arms, vectorization_mode="vector_entry_point"),
                max(args.steps // args.arms, 200)),
        "vec_physx": (gym.make_vec(reacher_env.ENV_ID, num_envs=args.arms, vectorization_mode="vector_entry_point",
                                   dynamics="physx"), max(args.steps // args.arms, 200)),
    }
    rng = np.random.default_rng(0)
    actions = {name: rng.uniform(-1, 1, (steps, *env.action_space.shape)).astype(np.float32)
               for name, (env, steps) in envs.items()}
    # Best of the repeats, taken in turns (v5, ours, vector, v5, ...), so that a
    # burst of load on this shared machine hits every contender alike.
    best = dict.fromkeys(envs, 0.0)
    for r in range(args.repeats):
        for name, (env, _) in envs.items():
            best[name] = max(best[name], timed_steps(env, actions[name], seed=r))
    v5, single, vec = best["v5"], best["single"], best["vec"] * args.arms
    print(f"Reacher-v5 (2 ticks/step)        {v5:10,.0f} steps/s")
    print(f"{reacher_env.ENV_ID} (4 ticks/step) {single:10,.0f} steps/s   ratio {single / v5:5.2f}x (target 1.5x)")
    print(f"{args.arms}-arm vector env             {vec:10,.0f} arm-steps/s ratio {vec / v5:5.2f}x (target 5x)")
    unity = best["single_unity"]
    print(f"one arm, Unity's dynamics        {unity:10,.0f} steps/s   ratio {unity / single:5.2f}x of the damped arm")
    physx, vec_physx = best["single_physx"], best["vec_physx"] * args.arms
    print(f"one arm, PhysX's tick            {physx:10,.0f} steps/s   ratio {physx / single:5.2f}x of the damped arm")
    print(f"{args.arms} arms, PhysX's tick           {vec_physx:10,.0f} arm-steps/s ratio {vec_physx / vec:5.2f}x "
          "of the damped arms")
    rows = [{"what": "one arm, steps/s (baseline: Reacher-v5)", "ours": round(single), "baseline": round(v5),
             "ratio": round(single / v5, 2)},
            {"what": f"{args.arms} arms, arm-steps/s (baseline: Reacher-v5)", "ours": round(vec),
             "baseline": round(v5), "ratio": round(vec / v5, 2)},
            {"what": "one arm on Unity's dynamics, steps/s (baseline: the damped arm)", "ours": round(unity),
             "baseline": round(single), "ratio": round(unity / single, 2)},
            {"what": "one arm on PhysX's tick, steps/s (baseline: the damped arm)", "ours": round(physx),
             "baseline": round(single), "ratio": round(physx / single, 2)},
            {"what": f"{args.arms} arms on PhysX's tick, arm-steps/s (baseline: the damped arms)",
             "ours": round(vec_physx), "baseline": round(vec), "ratio": round(vec_physx / vec, 2)}]
    results.save_result(args.results, "speed/env", {"kind": "env_speed", "rows": rows, "steps": args.steps,
                                                    "repeats": args.repeats, **results.provenance()})


if __name__ == "__main__":
    main()
