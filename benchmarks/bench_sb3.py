"""The peer a user would pick instead: Stable-Baselines3's TD3 and DDPG, defaults, on our one-arm env.

Benchmark-only dependency (not in requirements.txt): ``pip install stable-baselines3==2.9.2``.
Each algorithm trains with its defaults for the same episode budget (or a wall-time
limit), one seed; the episode scores are the training episodes' (with SB3's own
exploration noise), judged by the same rule as ours: the first episode whose
trailing 100-episode mean is at least 30. Each run is stored in results.json
under ``sb3/<algo>/seed<seed>``.

    python benchmarks/bench_sb3.py --algos TD3 DDPG --episodes 150 --minutes 30
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import gymnasium as gym
import torch

import reacher_env
import results
import training as T

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main() -> None:
    import stable_baselines3 as sb3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algos", nargs="+", default=["TD3", "DDPG"])
    parser.add_argument("--episodes", type=int, default=150)
    parser.add_argument("--minutes", type=float, default=30.0, help="wall-time limit per algorithm")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args()
    torch.set_num_threads(2)

    class Stop(BaseCallback):
        def __init__(self, limit_s: float) -> None:
            super().__init__()
            self.limit_s, self.start = limit_s, time.perf_counter()
            self.solved_time: float | None = None
            self.times: list[float] = []  # wall seconds at the end of each episode

        def _on_step(self) -> bool:
            now = time.perf_counter() - self.start
            scores = self.training_env.envs[0].get_episode_rewards()
            if len(scores) > len(self.times):  # an episode ended: judge it (once, not every step)
                self.times.append(now)
                if T.solved_at(scores) is not None:
                    self.solved_time = now
                    return False
            return now < self.limit_s

    for name in args.algos:
        env = Monitor(gym.make(reacher_env.ENV_ID))
        model = getattr(sb3, name)("MlpPolicy", env, seed=args.seed, verbose=0, device="cpu")
        stop = Stop(args.minutes * 60)
        start = time.perf_counter()
        model.learn(total_timesteps=args.episodes * reacher_env.MAX_EPISODE_STEPS, callback=stop)
        wall = time.perf_counter() - start
        scores = [float(s) for s in env.get_episode_rewards()]
        solved = T.solved_at(scores)
        means = T.trailing_means(scores).tolist()
        entry = {"kind": "sb3", "algo": name, "sb3_version": sb3.__version__, "seed": args.seed,
                 "episodes_run": len(scores),
                 "solved_episode": solved, "solved_minutes": round(stop.solved_time / 60, 2)
                 if stop.solved_time else None, "wall_minutes": round(wall / 60, 2),
                 "best_mean100": round(max(means), 2) if means else None,
                 "last10_mean": round(sum(scores[-10:]) / max(1, len(scores[-10:])), 2),
                 "scores": [round(s, 2) for s in scores], "minutes": [round(t / 60, 3) for t in stop.times],
                 "defaults": True,
                 **results.provenance(" ".join(["python benchmarks/bench_sb3.py", *sys.argv[1:]]))}
        results.save_result(args.results, f"sb3/{name}/seed{args.seed}", entry)
        print(f"SB3 {name}: {len(scores)} episodes in {wall / 60:.1f} min, solved at {solved}, "
              f"last 10 episodes mean {entry['last10_mean']}, best mean100 {entry['best_mean100']}", flush=True)
    print(f"machine: {results.machine_info()}")


if __name__ == "__main__":
    main()
