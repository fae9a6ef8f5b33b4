"""Report.md's tables, generated from results.json.

Each table sits in Report.md between ``<!-- table: NAME -->`` and
``<!-- /table -->``; ``tests/test_product.py`` checks that every such block
equals what this script prints for it now. After new runs:

    python benchmarks/report_tables.py            # print every table
    python benchmarks/report_tables.py --write    # rewrite the blocks in Report.md
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import sys
from collections import Counter
from collections.abc import Iterable

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from sweep import find_entry, load_entries, run_keys, summarise, summary_row, trailing_means  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "results.json")
REPORT = os.path.join(ROOT, "Report.md")
BLOCK = re.compile(r"(<!-- table: (\S+) -->\n)(.*?)(<!-- /table -->)", re.S)

def of_seeds(keys: list[str], seeds: Iterable[int]) -> list[str]:
    """The keys (``.../seed<N>``) of ``keys`` whose seed is one of ``seeds``."""
    wanted = set(seeds)
    return [k for k in keys if int(k.rsplit("/seed", 1)[1]) in wanted]


# The configurations the report compares: (row name, results keys of its runs).
# One arm's default has twin critics since they solved every seed they ran as a probe (tuning/1arm_twin,
# twin_critics=True given by --set, the code's default since): seeds 10, 2, 1, 9, 0, 3-7 on the AMD EPYC of
# earlier sessions, in that order, then seed 8 and seeds 11-13 on an Intel Xeon.
FINAL_1ARM = ("default, one arm", run_keys("tuning", 1, "_twin", list(range(10))))
# More seeds of the one-arm default: 10, where the previous default stalled, then 11-13 (a check, not tuning).
FURTHER_1ARM = ("default, one arm, seeds run after", run_keys("tuning", 1, "_twin", [10, 11, 12, 13]))
# The one-arm default before twin critics, on the AMD EPYC of earlier sessions. Its seeds 2 and 4 ran first as a
# probe, with the same settings given by --set (tuning/1arm_relabel0.8_achieved0.5).
PREVIOUS_1ARM = (run_keys("sweep", 1, "", [0, 1, 3, 5, 6, 7, 8, 9, 10, 11, 12, 13])  # seeds 0-13
                 + run_keys("tuning", 1, "_relabel0.8_achieved0.5", [2, 4]))
# Twenty arms: the default (TD3's tricks on, DDPGConfig.for_arms) ran first as a probe (tuning/20arm_td3, its
# settings by --set); tests/test_product.py checks that every run these two rows quote trained with today's default.
FINAL_20ARM = ("default, twenty arms", run_keys("tuning", 20, "_td3", list(range(6))))
DDPG_1ARM = run_keys("tuning", 1, "_ddpg", list(range(5)))  # one arm, every addition off (the `ddpg` preset)
# One arm's default with its additions taken away, one or more at a time, on seeds 0-4.
ABLATIONS = [
    ("without twin critics (the previous default)", of_seeds(PREVIOUS_1ARM, range(5))),
    ("without goals near the hand (`relabel_achieved` 0)", run_keys("tuning", 1, "_twin_achieved0", list(range(5)))),
    ("without either", run_keys("tuning", 1, "_achieved0", list(range(5)))),
    ("without relabelling (`relabel_share` 0)", run_keys("tuning", 1, "_twin_relabel0", list(range(5)))),
    ("without any addition (the `ddpg` preset)", DDPG_1ARM),
]
# The twenty-arm default without its TD3 tricks: the default of the session before, on the same six seeds.
ABLATIONS_20ARM = [
    ("twenty arms without TD3's tricks", run_keys("tuning", 20, "_learn10x15", list(range(6)))),
]
TD3_1ARM_SEEDS = [0, 1, 2, 3, 4, 9]  # one arm's two slowest seeds (1, 9) first, then 0-4 for five paired ones
TD3_1ARM = run_keys("tuning", 1, "_td3", TD3_1ARM_SEEDS)
# Probes of other settings, hardest seeds first; a probe stopped once those failed
# (the one-arm one: seeds 0 and 1 stopped at episode 27, flagged so) lists its full runs only.
PROBES = [
    ("one arm, 5 updates every 10 steps, learning rates 3e-4, tau 3e-3",
     run_keys("tuning", 1, "_utd0.5_lr3e-4_tau3e-3", [2, 4])),
    ("one arm, networks 128/64, batch 64, 10 updates every 10 steps",
     run_keys("tuning", 1, "_u128x64_b64_upd10", [1, 4])),
    ("one arm with TD3's tricks (twenty arms' default)", TD3_1ARM),
    ("previous default, one arm, the same seeds", of_seeds(PREVIOUS_1ARM, TD3_1ARM_SEEDS)),
    ("twenty arms, without TD3's tricks, 10 updates every 20 steps", run_keys("sweep", 20, "", list(range(5)))),
    ("twenty arms, without TD3's tricks, the critic's learning rate 1e-3 (the paper's)",
     run_keys("tuning", 20, "_lr_critic1e-3", [0, 5])),
]
# Today's one-arm default against the previous one (without twin critics), seed by seed.
TWIN_1ARM = ("default, one arm (twin critics)", FINAL_1ARM[1] + FURTHER_1ARM[1])
TWIN_DEFAULT = ("previous default, the same seeds", PREVIOUS_1ARM)
TWIN_COLUMNS = [("default", TWIN_1ARM[1]), ("previous default", TWIN_DEFAULT[1]), ("TD3's three tricks", TD3_1ARM)]
REPORT_PRESET = ("the original report's settings (`report` preset)", run_keys("sweep", 1, "_report", [0, 1]))
# Why the report preset stalls (Report idea 5): it differs from the `ddpg` preset in its schedule, raw observations,
# constant noise and no warmup; each probe gives it one of the `ddpg` preset's settings, on seed 0, for 100 episodes.
REPORT_PRESET_PROBES = [
    ("`report` with normalised observations", run_keys("tuning", 1, "_report_normalize_obs", [0])),
    ("`report` learning 15 times every 10 steps", run_keys("tuning", 1, "_report_learn10x15", [0])),
    ("`report` with decaying noise", run_keys("tuning", 1, "_report_sigma_decay", [0])),
    ("`report` with a warmup of 1000", run_keys("tuning", 1, "_report_warmup1000", [0])),
    ("the `ddpg` preset (all four)", of_seeds(DDPG_1ARM, [0, 1])),
]


def _seeds_text(entries: list[dict]) -> str:
    seeds = sorted(e["seed"] for e in entries)
    contiguous = seeds == list(range(seeds[0], seeds[-1] + 1))
    return f"{seeds[0]}-{seeds[-1]}" if contiguous and len(seeds) > 2 else ", ".join(map(str, seeds))


def cpu_name(machine: str) -> str:
    """The CPU of a results entry's ``machine`` line, short: "AMD EPYC", "Intel Xeon"."""
    cpu = machine.split(",")[0]
    for mark in ("(R)", "(TM)", " Processor"):
        cpu = cpu.replace(mark, "")
    return " ".join(cpu.split())


def machines_text(entries: list[dict]) -> str:
    """Where a row's runs ran: one CPU's name, or each CPU with its count of runs (minutes differ by CPU)."""
    counts = Counter(cpu_name(e["machine"]) for e in entries)
    if len(counts) == 1:
        return next(iter(counts))
    return ", ".join(f"{cpu} ({n})" for cpu, n in sorted(counts.items()))


def sweep_table(data: dict, rows: list[tuple[str, list[str]]]) -> str:
    """A summary row per configuration, from the runs recorded so far, under the sweep header."""
    lines = ["| configuration | seeds (budget) | solved | median episodes | worst episodes | median minutes "
             "| greedy eval | machine |", "|---|---|---|---|---|---|---|---|"]
    for name, keys in rows:
        entries = load_entries(data, [k for k in keys if _has(data, k)])
        if not entries:
            lines.append(f"| {name} | none recorded yet | - | - | - | - | - | - |")
            continue
        s = summarise(entries)
        row = summary_row(name, s)
        budgets = sorted({e["config_episodes"] for e in entries})
        budget = f"{budgets[0]}" if len(budgets) == 1 else f"{budgets[0]}-{budgets[-1]}"
        lines.append(row.replace(" | ", f" | {_seeds_text(entries)} ({budget}) | ", 1) + f" {machines_text(entries)} |")
    return "\n".join(lines)


def _has(data: dict, key: str) -> bool:
    return find_entry(data, key) is not None


def per_seed_table(data: dict, row: tuple[str, list[str]]) -> str:
    """One line per run of a configuration: solved at, minutes, best trailing mean, greedy evaluation."""
    lines = ["| seed | `results.json` key | solved at episode | minutes to solve | best trailing-100 mean "
             "| greedy eval (100 episodes) | machine |", "|---|---|---|---|---|---|---|"]
    entries = sorted(load_entries(data, [k for k in row[1] if _has(data, k)]), key=lambda e: e["seed"])
    for e in entries:
        solved = e["solved_episode"] if e["solved_episode"] is not None else f"not in {e['episodes_run']}"
        minutes = f"{e['solved_minutes']:.1f}" if e["solved_minutes"] is not None else "-"
        lines.append(f"| {e['seed']} | `{e['key']}` | {solved} | {minutes} | {e['best_mean100']:.2f} "
                     f"| {e['eval_mean']:.2f} | {cpu_name(e['machine'])} |")
    return "\n".join(lines)


def harness_table(data: dict) -> str:
    """The sweeps' throughput (``harness/...``): seeds at once, episodes and seed-hours per hour of wall time."""
    lines = ["| sweep (`results.json` key) | seeds at once | seeds | episodes | wall hours | episodes per hour "
             "| seed-hours per hour | episodes per hour vs one seed at a time |", "|---|---|---|---|---|---|---|---|"]
    keys = sorted(k for k in data if k.startswith("harness/"))
    # A sweep of one seed at a time (on two threads) over the same seeds and arms, where one ran.
    alone = {(tuple(data[k]["seeds"]), data[k]["arms"], data[k]["episodes"]): data[k]["episodes_per_hour"]
             for k in keys if data[k]["jobs"] == 1}
    for key in keys:
        e = data[key]
        base = alone.get((tuple(e["seeds"]), e["arms"], e["episodes"]))
        ratio = f"{e['episodes_per_hour'] / base:.2f}x" if base else "-"
        lines.append(f"| `{key}` | {e['jobs']} | {', '.join(map(str, e['seeds']))} | {e['episodes']} "
                     f"| {e['elapsed_hours']:.3f} | {e['episodes_per_hour']:.0f} | {e['seed_hours_per_hour']:.2f} "
                     f"| {ratio} |")
    return "\n".join(lines)


def paired_table(data: dict, columns: list[tuple[str, list[str]]]) -> str:
    """One row per seed of the first column's runs, one column per configuration: its solving episode or best mean."""
    runs = [{e["seed"]: e for e in load_entries(data, [k for k in keys if _has(data, k)])} for _, keys in columns]
    lines = ["| seed | " + " | ".join(name for name, _ in columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for seed in sorted(runs[0]):
        cells = []
        for by_seed in runs:
            e = by_seed.get(seed)
            if e is None:
                cells.append("-")
            elif e["solved_episode"] is not None:
                cells.append(f"solved at {e['solved_episode']}")
            else:
                cells.append(f"not in {e['episodes_run']} (best trailing mean {e['best_mean100']:.2f})")
        lines.append(f"| {seed} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def curve_table(data: dict, rows: list[tuple[str, list[str]]], at: tuple[int, ...] = (50, 100, 150, 200)) -> str:
    """Each run's trailing-100 mean at a few episodes (a run stopped by hand included, flagged), and its outcome."""
    head = " | ".join(f"mean at {a}" for a in at)
    lines = [f"| run (`results.json` key) | {head} | outcome |", "|---" * (len(at) + 2) + "|"]
    for name, keys in rows:
        for e in sorted(load_entries(data, [k for k in keys if _has(data, k)]), key=lambda e: e["seed"]):
            trailing = trailing_means(e["scores"])
            means = [trailing[a - 1] if len(trailing) >= a else None for a in at]  # "-" past a run's last episode
            cells = " | ".join("-" if m is None else f"{m:.2f}" for m in means)
            if e["solved_episode"] is not None:
                outcome = f"solved at {e['solved_episode']}"
            elif e.get("stopped"):
                outcome = f"stopped by hand at {e['episodes_run']} of {e['config_episodes']}"
            else:
                outcome = f"not solved in {e['episodes_run']}"
            lines.append(f"| {name}: `{e['key']}` | {cells} | {outcome} |")
    return "\n".join(lines)


def sb3_table(data: dict) -> str:
    """SB3's TD3 and DDPG (archived runs of an earlier session): minutes, 10-episode means, trailing mean."""
    runs = data["archive"]["runs"]
    lines = ["| run (`results.json` key) | minutes for 150 episodes | episodes 41-50 / 91-100 / 141-150 "
             "| trailing-100 mean at 150 |", "|---|---|---|---|"]
    for key in ("sb3/TD3/seed0", "sb3/DDPG/seed0"):
        s = np.asarray(runs[key]["scores"])
        lines.append(f"| `archive/runs/{key}` | {runs[key]['wall_minutes']:.1f} | {s[40:50].mean():.2f} / "
                     f"{s[90:100].mean():.2f} / {s[140:150].mean():.2f} | {s[-100:].mean():.2f} |")
    return "\n".join(lines)


def speed_table(data: dict) -> str:
    """The speed benchmarks' recorded figures (bench_env and bench_learner)."""
    lines = ["| benchmark (`results.json` key) | ours | baseline | ratio | machine |", "|---|---|---|---|---|"]
    for key in sorted(k for k in data if k.startswith("speed/")):
        e = data[key]
        for row in e["rows"]:
            lines.append(f"| `{key}`: {row['what']} | {row['ours']} | {row['baseline']} | {row['ratio']} "
                         f"| {cpu_name(e['machine'])} |")
    return "\n".join(lines)


def budget_table(data: dict) -> str:
    """bench_budget.py's records: a training episode's seconds per configuration, and the episodes a target affords."""
    lines = ["| `results.json` key | configuration | updates an episode | seconds an episode | vs the default "
             "| episodes in the target's minutes |", "|---|---|---|---|---|---|"]
    for key in sorted((k for k in data if k.startswith("budget/")), key=lambda k: data[k]["arms"]):
        e = data[key]
        for row in e["rows"]:
            lines.append(f"| `{key}` | {row['variant']} | {row['updates_an_episode']:,} "
                         f"| {row['seconds']:.2f} | {row['ratio']:.2f}x "
                         f"| {row['affordable_episodes']} in {e['target_minutes']:g} |")
    return "\n".join(lines)


def archive_table(data: dict) -> str:
    """Runs of earlier sessions written by code (not typed in): what differed from today's ``ddpg`` preset, outcome."""
    sys.path.insert(0, ROOT)
    import agent

    lines = ["| run (`archive/runs/...`) | arms | differs from the `ddpg` preset | episodes 41-50 / 91-100 "
             "| outcome |", "|---|---|---|---|---|"]
    for key, e in sorted(data["archive"]["runs"].items()):
        if e["typed_in"] or "config" not in e or not e.get("scores"):
            continue
        base = dataclasses.asdict(agent.DDPGConfig.for_arms(e["arms"], "ddpg", seed=e["seed"]))
        diff = [f"{k}={v}" for k, v in sorted(e["config"].items()) if k in base and base[k] != _plain(v, base[k])]
        if e.get("critic", "paper") != "paper":
            diff.append(f"critic={e['critic']}")
        if e.get("final_init", 3e-3) != 3e-3:
            diff.append(f"final_init={e['final_init']}")
        s = np.asarray(e["scores"])
        blocks = " / ".join(f"{s[a:a + 10].mean():.2f}" if len(s) >= a + 10 else "-" for a in (40, 90))
        best = max(np.mean(s[max(0, i - 99):i + 1]) for i in range(len(s)))
        outcome = (f"solved at {e['solved_episode']}" if e["solved_episode"] is not None
                   else f"not solved in {len(s)} (best trailing mean {best:.2f})")
        lines.append(f"| `{key}` | {e['arms']} | {', '.join(diff) or 'nothing'} | {blocks} | {outcome} |")
    return "\n".join(lines)


def _plain(value: object, like: object) -> object:
    """A JSON value as the config field's type (JSON has lists where the config has tuples)."""
    return tuple(value) if isinstance(like, tuple) and isinstance(value, list) else value


def by_goal_table(data: dict) -> str:
    """score_by_goal.py's records: greedy scores by the goal's speed, beside the controller's."""
    lines = ["| weights (`results.json` key) | goal speed u, degrees a tick | episodes | weights | controller |",
             "|---|---|---|---|---|"]
    for key in sorted(k for k in data if k.startswith("by_goal_speed/")):
        for b in data[key]["bins"]:
            lines.append(f"| `{key}` | {b['speeds'][0]:+.1f} to {b['speeds'][1]:+.1f} | {b['episodes']} "
                         f"| {b['weights']:.2f} | {b['controller']:.2f} |")
    return "\n".join(lines)


def tables(data: dict) -> dict[str, str]:
    """Every table by name."""
    sys.path.insert(0, ROOT)
    import agent

    return {
        "config": agent.DDPGConfig().to_markdown(),
        "by_goal": by_goal_table(data),
        "headline": sweep_table(data, [FINAL_1ARM, FURTHER_1ARM, FINAL_20ARM]),
        "seeds_1arm": per_seed_table(data, (FINAL_1ARM[0], TWIN_1ARM[1])),  # seeds 0-13
        "seeds_20arm": per_seed_table(data, FINAL_20ARM),
        "ablation": sweep_table(data, [("default, one arm", of_seeds(FINAL_1ARM[1], range(5))),
                                       *ABLATIONS,  # the same five seeds in every one-arm row
                                     FINAL_20ARM, *ABLATIONS_20ARM]),  # and six in every twenty-arm row
        # 264: the episode at which the original report's run solved the Unity arm.
        "report_preset": curve_table(data, [REPORT_PRESET, *REPORT_PRESET_PROBES,
                                            ("default", of_seeds(FINAL_1ARM[1], [0, 1]))],
                                     at=(50, 100, 150, 200, 264, 300)),
        "probes": sweep_table(data, PROBES),
        "twin": sweep_table(data, [TWIN_1ARM, TWIN_DEFAULT]),
        "twin_seeds": paired_table(data, TWIN_COLUMNS),
        "harness": harness_table(data),
        "sb3": sb3_table(data),
        "speed": speed_table(data),
        "budget": budget_table(data),
        "archive": archive_table(data),
    }


def render(report: str, generated: dict[str, str]) -> str:
    """``report`` with each table block replaced by its generated text; raises on an unknown name."""
    def swap(m: re.Match) -> str:
        if m.group(2) not in generated:
            raise KeyError(f"Report.md names table {m.group(2)!r}; this script makes {sorted(generated)}")
        return f"{m.group(1)}{generated[m.group(2)]}\n{m.group(4)}"

    return BLOCK.sub(swap, report)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rewrite the table blocks of Report.md")
    args = parser.parse_args()
    with open(RESULTS) as f:
        generated = tables(json.load(f))
    if args.write:
        with open(REPORT) as f:
            text = render(f.read(), generated)
        tmp = REPORT + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, REPORT)
        print(f"rewrote the tables of {REPORT}")
        return
    for name, table in generated.items():
        print(f"<!-- table: {name} -->\n{table}\n<!-- /table -->\n")


if __name__ == "__main__":
    main()
