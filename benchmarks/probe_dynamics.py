"""Random play, exploration noise and the best hand-written controller, on each of the arm's dynamics.

For each entry of ``reacher_env.DYNAMICS`` (today's damped hinges, and the
Unity prefab's undamped arm) this plays ``--episodes`` episodes of each
policy below and records, per policy: the mean score, the share of episodes
that scored anything, and the hand's mean height (the goal circles at -1;
the hand hangs at -13). Episode i is reset with seed ``10_000 + i`` and its
noise drawn from a generator seeded ``i``, so every policy meets the same goals.

- ``random uniform``: a fresh U(-1, 1) action every step;
- ``random gaussian``: N(0, 1) clipped to [-1, 1], as the course notebooks' random agent;
- ``OU template <sigma>``: the course template's OU noise (uniform increments)
  alone, as an untrained actor (whose outputs start near 0) explores with it;
- ``OU gaussian <sigma>``: the fixed OU noise (Gaussian increments) alone;
- ``controller``: ``controller.jacobian_controller`` with the gains that score
  best on 10 tuning episodes (seeds 0-9), from a small grid.

Each dynamics lands in results.json under ``dynamics/<name>``.

    python benchmarks/probe_dynamics.py [--episodes 100]
"""

from __future__ import annotations

import argparse
import itertools
import os
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from dynamics_spec import make_dynamics
from random_play import parse_dynamics_args
from reproduce_report import UniformOUNoise

import agent as A
import reacher_env
import results
from controller import jacobian_controller

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EVAL_SEED = 10_000
"""Reset seed of the first scored episode (the notebook's evaluation seed)."""
GAINS = {"kp": (30.0, 60.0, 120.0), "kd": (6.0, 12.0, 24.0), "kq": (0.0, 5.0, 20.0)}
"""The controller's gain grid (spring toward the goal, damping of the hand's velocity, of each hinge's)."""
OU_THETA = 0.15
"""The template's OU reversion rate."""


def play(env: gym.Env, policy: Callable[[np.ndarray], np.ndarray], seed: int) -> tuple[float, float]:
    """One episode from reset seed ``seed``: its score and the hand's mean height."""
    obs, _ = env.reset(seed=seed)
    score, height, steps, done = 0.0, 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        score += reward
        height += float(obs[reacher_env.OBS["hand_pos"]][2])
        steps += 1
        done = terminated or truncated
    return score, height / steps


def noise_policy(noise: A.OUNoise) -> Callable[[np.ndarray], np.ndarray]:
    """Actions of the noise alone, clipped as the agent clips them."""
    return lambda obs: np.clip(noise.sample(), -1.0, 1.0)


def policies(episode: int) -> dict[str, Callable[[np.ndarray], np.ndarray]]:
    """Every noise policy for episode ``episode``, each with its own fresh generator seeded ``episode``."""
    rng_u, rng_g = np.random.default_rng(episode), np.random.default_rng(episode)
    made = {"random uniform": lambda obs: rng_u.uniform(-1.0, 1.0, 4),
            "random gaussian": lambda obs: np.clip(rng_g.standard_normal(4), -1.0, 1.0)}
    for sigma in (0.1, 0.01):
        made[f"OU template {sigma:g}"] = noise_policy(UniformOUNoise((4,), episode, 0.0, OU_THETA, sigma))
        made[f"OU gaussian {sigma:g}"] = noise_policy(A.OUNoise((4,), episode, 0.0, OU_THETA, sigma))
    return made


def summary(scores: list[float], heights: list[float]) -> dict:
    s = np.array(scores)
    return {"mean": round(float(s.mean()), 3), "std": round(float(s.std()), 3),
            "any_reward": round(float((s > 0).mean()), 3), "hand_height": round(float(np.mean(heights)), 2),
            "episodes": len(s)}


def probe(dynamics: str, episodes: int) -> dict:
    env = gym.make(reacher_env.ENV_ID, dynamics=make_dynamics(dynamics))
    physics = env.unwrapped.physics
    runs: dict[str, tuple[list[float], list[float]]] = {}
    for i in range(episodes):
        for name, policy in policies(i).items():
            score, height = play(env, policy, EVAL_SEED + i)
            runs.setdefault(name, ([], []))
            runs[name][0].append(score)
            runs[name][1].append(height)
    # The controller's gains are chosen on their own episodes (seeds 0-9), then scored on the same ones as above.
    def controller(gains: tuple[float, float, float]) -> Callable[[np.ndarray], np.ndarray]:
        return lambda obs: jacobian_controller(physics, 0, *gains)

    tuning = {gains: np.mean([play(env, controller(gains), s)[0] for s in range(10)])
              for gains in itertools.product(*GAINS.values())}
    best = max(tuning, key=tuning.get)
    played = [play(env, controller(best), EVAL_SEED + i) for i in range(episodes)]
    out = {name: summary(*run) for name, run in runs.items()}
    out["controller"] = {**summary([p[0] for p in played], [p[1] for p in played]),
                         **dict(zip(GAINS, best, strict=True))}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    args = parse_dynamics_args(parser, min_episodes=1)
    for dynamics in args.dynamics:
        policies_out = probe(dynamics, args.episodes)
        print(f"{dynamics}:")
        for name, row in policies_out.items():
            print(f"  {name:18s} mean {row['mean']:6.3f}  any reward {row['any_reward']:5.2f}  "
                  f"hand height {row['hand_height']:6.2f}"
                  + (f"  (kp {row['kp']:g}, kd {row['kd']:g}, kq {row['kq']:g})" if name == "controller" else ""))
        results.save_result(args.results, f"dynamics/{dynamics}",
                            {"dynamics": dynamics, "policies": policies_out, "eval_seed": EVAL_SEED,
                             **results.provenance()})


if __name__ == "__main__":
    main()
