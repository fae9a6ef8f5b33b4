"""The arm's dynamics probed by fixed policies: random play, exploration noise alone, the best controller.

Two subcommands, each playing one-arm episodes on each ``--dynamics`` (keys of ``reacher_env.DYNAMICS``, or
probes between them such as ``damped:joint_damping=40``), episode i reset with seed ``10_000 + i`` and its
actions or noise drawn from a generator seeded ``i``, so every policy meets the same goals:

- ``policies`` (``--episodes 100``) plays each policy below and records, per policy, the mean score, the
  share of episodes that scored anything and the hand's mean height (the goal circles at -1; the hand hangs
  at -13), under ``dynamics/<name>``:

  - ``random uniform``: a fresh U(-1, 1) action every step;
  - ``random gaussian``: N(0, 1) clipped to [-1, 1], as the course notebooks' random agent;
  - ``OU template <sigma>``: the course template's OU noise (uniform increments) alone, as an untrained
    actor (whose outputs start near 0) explores with it;
  - ``OU gaussian <sigma>``: the fixed OU noise (Gaussian increments) alone;
  - ``controller``: ``controller.jacobian_controller`` with the gains that score best on 10 tuning
    episodes (seeds 0-9), from a small grid.

- ``random`` (``--episodes 300``) plays the course notebook's random agent as a distribution and records
  every score under ``random_play/<dynamics>``. Ten public notebooks of the course print one random
  episode's score each (``course.PUBLIC_RANDOM``). Which dynamics could have produced them? The test,
  stated before the runs: draw ten episodes at a time from a dynamics' measured scores (:data:`DRAWS`
  times) and count how often the ten are as low as the public ones, that is, with a median of at most the
  public median (0.14) and a maximum of at most the public maximum (0.50): :func:`fit`'s ``p_low``; and
  how often they are as high or higher (median and maximum both at least the public ones), ``p_high``. A
  dynamics **fits** the public figures when both are at least ``course.FIT_LEVEL``. Some of the ten may be
  means over the 20-arm build's arms, which scatter less than one arm's episodes; ``fit`` with ``arms=20``
  draws each of the ten as a mean of 20 episodes instead, and the record holds both.

Each subcommand takes the flags of the script it replaced (``probe_dynamics.py`` and ``random_play.py``):

    python benchmarks/probe_dynamics.py policies [--episodes 100] [--dynamics damped unity]
    python benchmarks/probe_dynamics.py random [--episodes 300] [--dynamics damped unity]
"""

from __future__ import annotations

import argparse
import itertools
import os
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from course import FIT_LEVEL, PUBLIC_RANDOM, UniformOUNoise
from dynamics_spec import make_dynamics
from records import EVAL_SEED

import agent as A
import reacher_env
import results
from controller import jacobian_controller

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

DRAWS = 100_000
"""Sets of ten episodes drawn from the measured scores to estimate :func:`fit`'s probabilities."""


def course_random_policy(rng: np.random.Generator) -> Callable[[np.ndarray], np.ndarray]:
    """The course notebook's random actions: N(0, 1), clipped to [-1, 1], a fresh draw each step."""
    return lambda obs: np.clip(rng.standard_normal(reacher_env.ACTION_SIZE), -1.0, 1.0)


def random_scores(dynamics: str, episodes: int) -> list[float]:
    """Scores of ``episodes`` random one-arm episodes on ``dynamics``, episode i from reset seed 10_000 + i."""
    env = gym.make(reacher_env.ENV_ID, dynamics=make_dynamics(dynamics))
    scores = [round(play(env, course_random_policy(np.random.default_rng(i)), EVAL_SEED + i)[0], 4)
              for i in range(episodes)]
    env.close()
    return scores


def fit(scores: list[float] | np.ndarray, public: tuple[float, ...] = PUBLIC_RANDOM, arms: int = 1,
        draws: int = DRAWS, seed: int = 0) -> dict[str, float]:
    """How likely ten draws from ``scores`` are to be as low as ``public``, and as high.

    Args:
        scores: Measured one-arm episode scores, (E,).
        public: The published scores, (10,).
        arms: Each draw is the mean of this many episodes (20: the 20-arm build's score).
        draws: Sets of ``len(public)`` draws to make.
        seed: Seed of the resampling.

    Returns:
        ``p_low``: the share of sets with median <= the public median and max <= the public max;
        ``p_high``: with median >= the public median and max >= the public max; ``fits``: both at least
        :data:`FIT_LEVEL`; and the measured median and max of single draws' sets, for the record.
    """
    s = np.asarray(scores, dtype=float)
    if s.ndim != 1 or len(s) < 2:
        raise ValueError(f"scores must be a 1-d list of at least 2 episode scores, got shape {s.shape}")
    if arms < 1:
        raise ValueError(f"arms must be >= 1, got {arms}")
    pub = np.asarray(public, dtype=float)
    rng = np.random.default_rng(seed)
    sets = s[rng.integers(0, len(s), size=(draws, len(pub), arms))].mean(axis=2)  # (draws, 10)
    med, top = np.median(sets, axis=1), sets.max(axis=1)
    p_low = float(np.mean((med <= np.median(pub) + 1e-12) & (top <= pub.max() + 1e-12)))
    p_high = float(np.mean((med >= np.median(pub) - 1e-12) & (top >= pub.max() - 1e-12)))
    return {"p_low": round(p_low, 4), "p_high": round(p_high, 4),
            "fits": bool(p_low >= FIT_LEVEL and p_high >= FIT_LEVEL),
            "typical_median": round(float(np.median(med)), 3), "typical_max": round(float(np.median(top)), 3)}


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
            "random gaussian": course_random_policy(rng_g)}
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


def record_policies(args: argparse.Namespace) -> None:
    """Each policy on each dynamics: mean score, any reward, hand height (``dynamics/<name>``)."""
    for dynamics in args.dynamics:
        policies_out = probe(dynamics, args.episodes)
        print(f"{dynamics}:")
        for name, row in policies_out.items():
            print(f"  {name:18s} mean {row['mean']:6.3f}  any reward {row['any_reward']:5.2f}  "
                  f"hand height {row['hand_height']:6.2f}"
                  + (f"  (kp {row['kp']:g}, kd {row['kd']:g}, kq {row['kq']:g})" if name == "controller" else ""))
        results.save_result(args.results, f"dynamics/{dynamics}",
                            {"kind": "dynamics", "dynamics": dynamics, "policies": policies_out, "eval_seed": EVAL_SEED,
                             **results.provenance()})


def record_random(args: argparse.Namespace) -> None:
    """The course notebook's random agent on each dynamics, and the public ten's fit (``random_play/<name>``)."""
    for dynamics in args.dynamics:
        scores = random_scores(dynamics, args.episodes)
        fits = {str(arms): fit(scores, arms=arms) for arms in (1, 20)}
        s = np.array(scores)
        print(f"{dynamics}: {len(s)} episodes, mean {s.mean():.3f}, median {np.median(s):.3f}, "
              f"90th percentile {np.percentile(s, 90):.3f}, max {s.max():.3f}, any reward {(s > 0).mean():.2f}")
        for arms, f in fits.items():
            print(f"  ten draws of {arms} arm(s): P(as low as the public ten) {f['p_low']:.4f}, "
                  f"P(as high) {f['p_high']:.4f}, fits: {f['fits']}")
        results.save_result(args.results, f"random_play/{dynamics}",
                            {"kind": "random_play", "dynamics": dynamics, "scores": scores, "eval_seed": EVAL_SEED,
                             "public": list(PUBLIC_RANDOM), "fit": fits, "fit_level": FIT_LEVEL,
                             **results.provenance()})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, run, episodes, least in (("policies", record_policies, 100, 1), ("random", record_random, 300, 2)):
        p = sub.add_parser(name, help=run.__doc__)
        p.add_argument("--episodes", type=int, default=episodes, help=f"episodes on each dynamics (at least {least})")
        p.add_argument("--dynamics", nargs="+", default=list(reacher_env.DYNAMICS),
                       help="keys of reacher_env.DYNAMICS, or probes between them ('damped:joint_damping=40')")
        p.add_argument("--results", default=os.path.join(ROOT, "results.json"))
        p.set_defaults(run=run, least=least)
    args = parser.parse_args()
    if args.episodes < args.least:
        parser.error(f"--episodes must be >= {args.least}")
    try:
        [make_dynamics(d) for d in args.dynamics]
    except ValueError as e:
        parser.error(str(e))
    args.run(args)


if __name__ == "__main__":
    main()
