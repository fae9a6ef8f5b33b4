"""One-off: give every run entry of results.json the fields that results.run_entry now writes (run once, deleted).

Readers repaired old entries as they read them: the budget parsed from the command, the dynamics, the probes'
settings and the critic's options taken as their defaults when missing. This writes those values into the
entries themselves, once, and names which weights each greedy evaluation scored (the notebook's: the
selected checkpoint; bench_solve's: the final agent), so that readers can drop the repairs.
"""

import fcntl
import json
import os

import agent

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PATH = os.path.join(ROOT, "results.json")


def budget(entry: dict) -> int:
    words = entry["command"].split()
    return int(words[words.index("--episodes") + 1]) if "--episodes" in words else 300


def migrate(key: str, e: dict) -> None:
    e.setdefault("budget", budget(e))
    e.setdefault("dynamics", "damped")
    e.setdefault("arms", 1)
    bench_solve = e["command"].startswith("python benchmarks/bench_solve.py")
    if bench_solve:
        for name, value in (("critic", "paper"), ("layer_norm", False), ("final_init", 3e-3)):
            e.setdefault(name, value)
    if key.startswith("reproduce/"):
        for name, value in (("hand_obs", "shoulder"), ("goal_size", 5.0), ("goal_speed", 1.0)):
            e.setdefault(name, value)
    if "eval_mean" in e:
        e.setdefault("eval_weights", "checkpoint" if key == "notebook" else "final")
        e.setdefault("eval_seed", 10_000)
        e.setdefault("eval_episodes", 100)


def main() -> None:
    with open(PATH + ".lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # runs side by side write this file too
        with open(PATH) as f:
            data = json.load(f)
        n = 0
        for key, e in data.items():
            if isinstance(e, dict) and "scores" in e and "command" in e and not key.startswith("random_play/"):
                migrate(key, e)
                n += 1
        text = json.dumps(data, indent=1, sort_keys=True) + "\n"
        agent.atomic_write(PATH, lambda f: f.write(text.encode()))
    print(f"migrated {n} run entries")


if __name__ == "__main__":
    main()
