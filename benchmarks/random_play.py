"""Random play as a distribution, on each of the arm's dynamics, against the ten public random scores.

The course notebook's random agent draws each step's action from N(0, 1) and
clips it to [-1, 1]. This plays ``--episodes`` one-arm episodes of it on each
entry of ``reacher_env.DYNAMICS`` (episode i reset with seed ``10_000 + i``,
its actions from a generator seeded ``i``) and records every score under
``random_play/<dynamics>`` in results.json.

Ten public notebooks of the course print one random episode's score each
(:data:`PUBLIC_RANDOM`). Which dynamics could have produced them? The test,
stated before the runs: draw ten episodes at a time from a dynamics' measured
scores (:data:`DRAWS` times) and count how often the ten are as low as the
public ones, that is, with a median of at most the public median (0.14) and a
maximum of at most the public maximum (0.50): :func:`fit`'s ``p_low``. It also
counts how often they are as high or higher (median and maximum both at
least the public ones), ``p_high``. A dynamics **fits** the public figures
when both are at least :data:`FIT_LEVEL`: the public ten are then neither
too low nor too high to be its draws. Some of the ten may be means over the
20-arm build's arms, which scatter less than one arm's episodes; ``fit`` with
``arms=20`` draws each of the ten as a mean of 20 episodes instead, and the
record holds both.

    python benchmarks/random_play.py [--episodes 300] [--dynamics damped unity]
"""

from __future__ import annotations

import argparse
import os

import gymnasium as gym
import numpy as np
from dynamics_spec import make_dynamics

import reacher_env
import results

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EVAL_SEED = 10_000
"""Reset seed of the first episode (the notebook's evaluation seed)."""
PUBLIC_RANDOM = (0.0, 0.077, 0.098, 0.13, 0.13, 0.15, 0.30, 0.35, 0.42, 0.50)
"""A random episode's score as ten public notebooks of the course print it, on the Unity build
(``../shared/reference.md``: the mean over the arms where the notebook ran the 20-arm build)."""
DRAWS = 100_000
"""Sets of ten episodes drawn from the measured scores to estimate :func:`fit`'s probabilities."""
FIT_LEVEL = 0.05
"""A dynamics fits when the public ten are at least this likely to be as low, and as high, as they are."""


def course_random_policy(rng: np.random.Generator):
    """The course notebook's random actions: N(0, 1), clipped to [-1, 1], a fresh draw each step."""
    return lambda obs: np.clip(rng.standard_normal(reacher_env.ACTION_SIZE), -1.0, 1.0)


def play(dynamics: str, episodes: int) -> list[float]:
    """Scores of ``episodes`` random one-arm episodes on ``dynamics``, episode i from reset seed 10_000 + i."""
    env = gym.make(reacher_env.ENV_ID, dynamics=make_dynamics(dynamics))
    scores = []
    for i in range(episodes):
        policy = course_random_policy(np.random.default_rng(i))
        obs, _ = env.reset(seed=EVAL_SEED + i)
        score, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            score += reward
            done = terminated or truncated
        scores.append(round(score, 4))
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


def parse_dynamics_args(parser: argparse.ArgumentParser, min_episodes: int) -> argparse.Namespace:
    """``parser``'s arguments with ``--dynamics`` (keys or probes, checked), ``--episodes`` and ``--results``."""
    parser.add_argument("--dynamics", nargs="+", default=list(reacher_env.DYNAMICS),
                        help="keys of reacher_env.DYNAMICS, or probes between them ('damped:joint_damping=40')")
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args()
    if args.episodes < min_episodes:
        parser.error(f"--episodes must be >= {min_episodes}")
    try:
        [make_dynamics(d) for d in args.dynamics]
    except ValueError as e:
        parser.error(str(e))
    return args


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=300)
    args = parse_dynamics_args(parser, min_episodes=2)
    for dynamics in args.dynamics:
        scores = play(dynamics, args.episodes)
        fits = {str(arms): fit(scores, arms=arms) for arms in (1, 20)}
        s = np.array(scores)
        print(f"{dynamics}: {len(s)} episodes, mean {s.mean():.3f}, median {np.median(s):.3f}, "
              f"90th percentile {np.percentile(s, 90):.3f}, max {s.max():.3f}, any reward {(s > 0).mean():.2f}")
        for arms, f in fits.items():
            print(f"  ten draws of {arms} arm(s): P(as low as the public ten) {f['p_low']:.4f}, "
                  f"P(as high) {f['p_high']:.4f}, fits: {f['fits']}")
        results.save_result(args.results, f"random_play/{dynamics}",
                            {"dynamics": dynamics, "scores": scores, "eval_seed": EVAL_SEED,
                             "public": list(PUBLIC_RANDOM), "fit": fits, "fit_level": FIT_LEVEL,
                             **results.provenance()})


if __name__ == "__main__":
    main()
