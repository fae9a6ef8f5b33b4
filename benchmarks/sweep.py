"""One configuration over many seeds: run them, two at a time, then summarise and plot.

Each seed is a ``bench_solve.py`` process with one torch thread (``--jobs`` of
them at once: two on this 2-core machine), so each seed's run lands in
results.json the moment it ends, under ``<prefix>/<arms>arm<label>/seed<seed>``,
and a sweep cut short loses only the seeds still running (a killed seed is
recorded as far as it got, flagged ``stopped``). Then it prints, for the
configuration: the solve rate, the median and worst episodes to solve (and
rliable's median and IQM with 95% stratified-bootstrap intervals), the
median minutes to solve and the greedy evaluation's mean; and it draws each
seed's trailing-100 mean.

    python benchmarks/sweep.py --seeds 0 1 2 3 4 --arms 1 --episodes 200 --label _x [--set FIELD=VALUE ...]
    python benchmarks/sweep.py --seeds 0 1 2 3 4 --label _x --summary-only   # from results.json alone

An unsolved run counts as "not within budget", never as a number: the median
of a sweep where half the seeds failed is "> budget".
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
from records import SUMMARY_HEADER, aggregates, fmt, interval_text, load_entries, run_keys, summarise, summary_row

import results  # at the start: an entry records the commit this process started on
from agent import atomic_write
from training import SOLVED_SCORE, SOLVED_WINDOW, trailing_means

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_seeds(seeds: list[int], jobs: int, bench_args: list[str],
              script: str = os.path.join(ROOT, "benchmarks", "bench_solve.py")) -> None:
    """Run ``script`` (``bench_solve.py``) once per seed, ``jobs`` at a time.

    Stopped by Ctrl-C or by ``kill`` (SIGTERM), it stops the seeds still running,
    which record what they have, and re-raises KeyboardInterrupt.
    """
    # Python's default SIGTERM handler exits at once, skipping the finally below and
    # leaving the seeds running as orphans: make SIGTERM a KeyboardInterrupt instead.
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    threads = "1" if jobs > 1 else "2"
    env = dict(os.environ, OMP_NUM_THREADS=threads, MKL_NUM_THREADS=threads)
    pending, running = list(seeds), []
    try:
        while pending or running:
            while pending and len(running) < jobs:
                seed = pending.pop(0)
                cmd = [sys.executable, script, "--seeds", str(seed), "--threads", threads, *bench_args]
                running.append(subprocess.Popen(cmd, env=env))
            time.sleep(2)
            for proc in [p for p in running if p.poll() is not None]:
                running.remove(proc)
                if proc.returncode:
                    print(f"warning: {' '.join(proc.args[1:])} exited with {proc.returncode}", flush=True)
    finally:
        for proc in running:  # a stopped sweep stops its seeds, which record what they had
            proc.terminate()
        for proc in running:
            proc.wait()


def plot(entries: list[dict], path: str, title: str) -> None:
    """Each seed's trailing-100 mean against episodes, their median bold, the bar at 30; saved as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=100)
    curves = []
    colours = plt.get_cmap("viridis")(np.linspace(0, 0.9, len(entries)))  # no red: red is the bar
    for e, colour in zip(sorted(entries, key=lambda e: e["seed"]), colours, strict=True):
        means = trailing_means(e["scores"])
        curves.append(means)
        ax.plot(np.arange(1, len(means) + 1), means, lw=1, alpha=0.7, color=colour, label=f"seed {e['seed']}")
    longest = max(len(c) for c in curves)
    # A solved run stops at its solving episode; past it, it counts at its last mean (at least 30).
    padded = np.array([np.pad(c, (0, longest - len(c)), mode="edge") for c in curves])
    ax.plot(np.arange(1, longest + 1), np.median(padded, axis=0), color="black", lw=2.5, label="median")
    ax.axhline(SOLVED_SCORE, color="tab:red", ls="--", lw=1, label=f"solved: {SOLVED_SCORE:g}")
    ax.set_xlabel("episode")
    ax.set_ylabel(f"mean score of the last {SOLVED_WINDOW} episodes")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=7, ncol=2)
    fig.tight_layout()
    atomic_write(path, lambda f: fig.savefig(f, format="png"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", required=True)
    parser.add_argument("--arms", type=int, default=1)
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--jobs", type=int, default=2, help="seeds at once (each with one torch thread if > 1)")
    parser.add_argument("--prefix", default="sweep")
    parser.add_argument("--label", default="")
    parser.add_argument("--preset", default="default")
    parser.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--dynamics", default="damped", help="the env's dynamics (reacher_env.DYNAMICS)")
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    parser.add_argument("--plot", default=None, help="PNG path (default: runs/sweep_<arms>arm<label>.png)")
    parser.add_argument("--summary-only", action="store_true", help="summarise recorded runs; run nothing")
    parser.add_argument("--also", nargs="*", default=[], metavar="KEY",
                        help="more recorded runs of the same configuration to summarise with these seeds")
    args = parser.parse_args()
    if not args.summary_only:
        bench_args = ["--arms", str(args.arms), "--episodes", str(args.episodes), "--prefix", args.prefix,
                      "--label", args.label, "--preset", args.preset, "--dynamics", args.dynamics,
                      "--results", args.results]
        if args.set:
            bench_args += ["--set", *args.set]
        run_seeds(args.seeds, args.jobs, bench_args)
    with open(args.results) as f:
        data = json.load(f)
    entries = load_entries(data, run_keys(args.prefix, args.arms, args.label, args.seeds) + args.also)
    s = summarise(entries)
    name = f"{args.prefix}/{args.arms}arm{args.label}"
    print(SUMMARY_HEADER)
    print(summary_row(name, s))
    a = aggregates(entries)
    print(f"solved {a['solved']}/{a['runs']}; solve episode: median {fmt(a['median'])} (95% stratified-bootstrap "
          f"interval {interval_text(a['median_ci'])}), IQM {fmt(a['iqm'])} ({interval_text(a['iqm_ci'])}), worst "
          f"{fmt(a['worst'])} (rliable)")
    print(f"seeds {sorted(e['seed'] for e in entries)}, budget {s['budget']} episodes, "
          f"machines: {sorted({results.machine_info(e) for e in entries})}")
    path = args.plot or os.path.join(ROOT, "runs", f"sweep_{args.arms}arm{args.label}.png")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    plot(entries, path, f"{name}: {s['solved']}/{s['runs']} seeds solved")
    print(f"plot: {path}")


if __name__ == "__main__":
    main()
