"""Report.md's tables, generated from results.json.

Each table sits in Report.md between ``<!-- table: NAME -->`` and
``<!-- /table -->``; ``tests/test_product.py`` checks that every such block
equals what this script prints for it now. After new runs:

    python benchmarks/report_tables.py            # print every table
    python benchmarks/report_tables.py --write    # rewrite the blocks in Report.md
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from sweep import SUMMARY_HEADER, load_entries, summarise, summary_row  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "results.json")
REPORT = os.path.join(ROOT, "Report.md")
BLOCK = re.compile(r"(<!-- table: (\S+) -->\n)(.*?)(<!-- /table -->)", re.S)

# The configurations the report compares: (row name, results prefix, arms, label, seeds).
FINAL_1ARM = ("default, one arm", "sweep", 1, "", list(range(10)))
FINAL_20ARM = ("default, twenty arms", "sweep", 20, "", list(range(5)))
ABLATIONS = [
    ("default without goals near the hand (`relabel_achieved` 0)", "sweep", 1, "_no_achieved", list(range(5))),
    ("default without relabelling (the `ddpg` preset)", "sweep", 1, "_ddpg", list(range(5))),
]
REPORT_PRESET = ("the original report's settings (`report` preset)", "sweep", 1, "_report", [0, 1])


def _recorded(data: dict, prefix: str, arms: int, label: str, seeds: list[int]) -> list[int]:
    return [s for s in seeds if f"{prefix}/{arms}arm{label}/seed{s}" in data]


def sweep_table(data: dict, rows: list[tuple]) -> str:
    """A summary row per configuration (only the seeds recorded so far), under the sweep header."""
    lines = [SUMMARY_HEADER.replace("| configuration |", "| configuration (`results.json` key) | seeds |")
             .replace("|---|", "|---|---|", 1)]
    for name, prefix, arms, label, seeds in rows:
        done = _recorded(data, prefix, arms, label, seeds)
        if not done:
            lines.append(f"| {name} (`{prefix}/{arms}arm{label}`) | none yet | - | - | - | - | - |")
            continue
        s = summarise(load_entries(RESULTS, prefix, arms, label, done))
        row = summary_row(f"{name} (`{prefix}/{arms}arm{label}`)", s)
        contiguous = done == list(range(done[0], done[-1] + 1))
        seeds_text = f"{done[0]}-{done[-1]}" if contiguous else ", ".join(map(str, done))
        lines.append(row.replace(" | ", f" | {seeds_text}, budget {s['budget']} | ", 1))
    return "\n".join(lines)


def per_seed_table(data: dict, row: tuple) -> str:
    """One line per seed of a configuration: solved at, minutes, best trailing mean, greedy evaluation."""
    name, prefix, arms, label, seeds = row
    lines = ["| seed | solved at episode | minutes to solve | best trailing-100 mean | greedy eval (100 episodes) |",
             "|---|---|---|---|---|"]
    for seed in _recorded(data, prefix, arms, label, seeds):
        e = data[f"{prefix}/{arms}arm{label}/seed{seed}"]
        solved = e["solved_episode"] if e["solved_episode"] is not None else f"not in {e['episodes_run']}"
        minutes = f"{e['solved_minutes']:.1f}" if e["solved_minutes"] is not None else "-"
        lines.append(f"| {seed} | {solved} | {minutes} | {e['best_mean100']:.2f} | {e['eval_mean']:.2f} |")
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
    lines = ["| benchmark (`results.json` key) | ours | baseline | ratio |", "|---|---|---|---|"]
    for key in sorted(k for k in data if k.startswith("speed/")):
        e = data[key]
        for row in e["rows"]:
            lines.append(f"| `{key}`: {row['what']} | {row['ours']} | {row['baseline']} | {row['ratio']} |")
    return "\n".join(lines)


def tables(data: dict) -> dict[str, str]:
    """Every table by name."""
    return {
        "headline": sweep_table(data, [FINAL_1ARM, FINAL_20ARM]),
        "seeds_1arm": per_seed_table(data, FINAL_1ARM),
        "ablation": sweep_table(data, [FINAL_1ARM[:4] + (list(range(5)),), *ABLATIONS]),
        "report_preset": sweep_table(data, [REPORT_PRESET]),
        "sb3": sb3_table(data),
        "speed": speed_table(data),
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
