"""Report.md's tables and its sentences with figures, generated from results.json.

Each table sits in Report.md between ``<!-- table: NAME -->`` and
``<!-- /table -->`` (:func:`tables`), and each figure in a sentence, written
in Report.md itself, between ``<!-- fig: NAME -->`` and ``<!-- /fig -->`` on
one line (:func:`figures`); ``tests/test_product.py`` checks that every such
table and figure equals what this script makes for it now, so no figure in
the report is typed in. The sentences and their verdicts are Report.md's:
edit them there, and add a figure here when a new sentence quotes one. The
configurations the report compares are :data:`ROWS`: each names its runs'
keys and the config they trained with, which the tests check against what
each run recorded. After new runs:

    python benchmarks/report_tables.py            # print every block
    python benchmarks/report_tables.py --write    # rewrite the blocks in Report.md
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
from collections import Counter
from collections.abc import Callable
from typing import Any

import diagnose
import numpy as np
from random_play import FIT_LEVEL, PUBLIC_RANDOM
from records import (
    NEVER_LEARNT_BELOW,
    aggregates,
    find_entry,
    fmt,
    interval_text,
    load_entries,
    never_learnt,
    solve_episodes,
    summarise,
    summary_row,
    unsolved_kinds,
)
from report_rows import (
    ABLATIONS,
    ABLATIONS_20ARM,
    CHEAPER_UNITY_1ARM,
    CHOICE_AT_HAND,
    CHOICE_BUDGET,
    CHOICE_CHEAPER,
    CHOICE_CONTROL,
    CHOICE_MIN_SEEDS,
    CHOICE_PERCENTILE,
    CHOICE_SATURATION,
    CHOICE_SEEDS,
    CHOICE_SOLVED_SHARE,
    CHOICES,
    DEFAULT_1ARM,
    EVAL_1ARM,
    EVAL_20ARM,
    EVAL_CHEAPER_1ARM,
    EVAL_SEEDS100_20ARM,
    FINAL_20ARM,
    GOAL_PROBE,
    HAND_PROBE,
    ONE_CRITIC_1ARM,
    ORIGINAL_CURVE,
    PROBE_EPISODES,
    PROBES,
    REPORT_PRESET,
    REPORT_PRESET_PROBES,
    REPRODUCE,
    SCHEDULE_5X256,
    SCHEDULE_20ARM,
    STILL_LONG,
    STILL_PROBE,
    TD3_1ARM,
    TEMPLATE_PROBES,
    TEMPLATE_TABLE,
    TEMPLATE_TEXT,
    TEMPLATE_UNITY,
    TUNING_SEEDS,
    U5B256_1ARM,
    Row,
)

import agent
import reacher_env
import relabel
import training
from training import trailing_means

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "results.json")
REPORT = os.path.join(ROOT, "Report.md")
BLOCK = re.compile(r"(<!-- (table): (\S+) -->\n)(.*?)(<!-- /\2 -->)", re.S)
FIGURE = re.compile(r"(<!-- fig: (\S+) -->)(.*?)(<!-- /fig -->)")
"""A figure in a sentence of Report.md: the generator fills it from :func:`figures`."""


# The course's own recipes (benchmarks/reproduce_report.py --variant template / benchmark / ...), on each dynamics.
COURSE_VARIANTS = {"benchmark": "benchmark, per-arm noise", "benchmark_template_noise": "benchmark, one draw",
                   "template": "template, one arm"}
"""The course recipes the report shows, by ``reproduce_report`` variant, in its order."""
COURSE_AT = (25, 50, 75, 100)
"""The episodes at which section 5's table gives each course run's episode score."""
BENCHMARK_PAGE = {"source": "the course's Benchmark Implementation page, read from its plot (../shared/reference.md)",
                  "at": {25: "about 1", 50: "about 20", 75: "37-39", 100: "37-39"}, "solved": "near 130"}
"""The published curve of the course's benchmark recipe on the Unity build (20 arms): outside figures."""


def course_rows(data: dict) -> list[Row]:
    """One row per course recipe and dynamics with runs recorded (reproduce/<variant>/<dynamics>/seed<N>)."""
    from reproduce_report import COURSE_RECIPES

    rows = []
    for variant in COURSE_VARIANTS:
        recipe = COURSE_RECIPES[variant]
        for dynamics in reacher_env.DYNAMICS:
            keys = _seed_keys(data, f"reproduce/{variant}/{dynamics}/")
            if keys:
                rows.append(Row(f"{COURSE_VARIANTS[variant]} ({dynamics})", keys, arms=recipe.arms,
                                fields=dict(recipe.fields), dynamics=dynamics))
    return rows


def course_table(data: dict) -> str:
    """Section 5: each course recipe's episode scores at 25, 50, 75 and 100, seed by seed, beside the published."""
    head = " | ".join(f"at {a}" for a in COURSE_AT)
    lines = [f"| recipe (dynamics) | seeds | {head} | solved |", "|---" * (len(COURSE_AT) + 3) + "|"]
    for row in course_rows(data):
        runs = sorted(load_entries(data, row.keys), key=lambda e: e["seed"])
        cells = [", ".join(f"{e['scores'][a - 1]:.2f}" if len(e["scores"]) >= a else "-" for e in runs)
                 for a in COURSE_AT]
        solved = [str(e["solved_episode"]) for e in runs if e["solved_episode"] is not None]
        within = max(e["budget"] for e in runs)
        outcome = f"{len(solved)} of {len(runs)} in {within}" + (f" (at {', '.join(solved)})" if solved else "")
        lines.append(f"| {row.name} | {_seeds_text(runs)} | {' | '.join(cells)} | {outcome} |")
    page = " | ".join(BENCHMARK_PAGE["at"][a] for a in COURSE_AT)
    lines.append(f"| benchmark, published (Unity) | one run | {page} "
                 f"| {BENCHMARK_PAGE['solved']} |")
    return "\n".join(lines)


PHYSICS_PROBES = {"unity:joint_damping=20,joint_armature=1": ("Unity's arm with hinge damping 20 and armature 1",
                                                             "unity_damping20"),
                  "damped:joint_damping=40": ("the damped arm with hinge damping 40", "damping40")}
"""The dynamics probed between the damped arm and Unity's (does the benchmark recipe learn on any?), chosen
because random play on them fits the public figures: each spec's name in the report and in figure names."""


def _short(dynamics: str) -> str:
    """A dynamics' name in figure names: its key, or a probe's short name."""
    return PHYSICS_PROBES[dynamics][1] if dynamics in PHYSICS_PROBES else dynamics


def _seed_keys(data: dict, prefix: str) -> list[str]:
    """The keys ``<prefix>seed<N>`` of ``data``, by seed."""
    return sorted((k for k in data if k.startswith(prefix)), key=lambda k: int(k.rsplit("/seed", 1)[1]))


PHYSICS_RULE_SCORE, PHYSICS_RULE_EPISODE, PHYSICS_RULE_CONTROLLER = 30.0, 100, 37.0
"""The rule, stated before the probes ran: a dynamics becomes the default if (a) the benchmark recipe scores at
least 30 in an episode by episode 100 on most seeds, (b) random play fits the public ten, and (c) the
controller scores at least 37."""


def physics_rows(data: dict) -> list[dict]:
    """Each dynamics the benchmark recipe ran on, against the rule's three criteria (section 5's decision)."""
    rows = []
    for dynamics in [*reacher_env.DYNAMICS, *PHYSICS_PROBES]:
        keys = _seed_keys(data, f"reproduce/benchmark/{dynamics}/")
        if not keys:
            continue
        runs = load_entries(data, keys)
        best = [max(e["scores"][:PHYSICS_RULE_EPISODE]) for e in runs]  # each run's best episode by then
        reached = sum(b >= PHYSICS_RULE_SCORE for b in best)
        random = data.get(f"random_play/{dynamics}")
        probe = data.get(f"dynamics/{dynamics}")
        controller = probe["policies"]["controller"]["mean"] if probe else None
        a = reached > len(runs) / 2
        b = bool(random and random["fit"]["1"]["fits"])
        c = controller is not None and controller >= PHYSICS_RULE_CONTROLLER
        name = PHYSICS_PROBES[dynamics][0] if dynamics in PHYSICS_PROBES else dynamics
        rows.append({"dynamics": dynamics, "name": name, "runs": runs, "reached": reached, "random": random,
                     "controller": controller, "a": a, "b": b, "c": c, "best100": max(best)})
    return rows


def physics_rule_table(data: dict) -> str:
    """Section 5's decision: per dynamics, the benchmark recipe by episode 100, random play's fit, the controller."""
    lines = [f"| dynamics | benchmark seeds | scoring {PHYSICS_RULE_SCORE:g} by episode {PHYSICS_RULE_EPISODE} "
             "| best episode by then | random play fits | controller | meets all three |", "|---" * 7 + "|"]
    for r in physics_rows(data):
        fit = r["random"]["fit"]["1"] if r["random"] else None
        fits = f"{'yes' if r['b'] else 'no'} ({fit['p_low']:.2f}, {fit['p_high']:.2f})" if fit else "-"
        controller = f"{r['controller']:.2f}" if r["controller"] is not None else "-"
        verdict = "yes" if r["a"] and r["b"] and r["c"] else "no"
        lines.append(f"| {r['name']} | {_seeds_text(r['runs'])} | {r['reached']} of {len(r['runs'])} "
                     f"| {r['best100']:.2f} | {fits} | {controller} | {verdict} |")
    return "\n".join(lines)


UNITY_POLICY_LOG = "37.7-38.9"
"""The shared Unity-trained DDPG actor's last ten training episodes on the Unity build, with noise (its training
log; ``../shared/unity_policies/README.md``): a published figure, not a run of ours."""


def transfer_table(data: dict) -> str:
    """Section 5: a policy trained on Unity, played greedily through the facade (``benchmarks/unity_policy.py``)."""
    lines = ["| physics | mean score | episodes (20 arms each) | each episode's mean over the arms | commit |",
             "|---|---|---|---|---|"]
    for dynamics in reacher_env.DYNAMICS:
        e = data.get(f"transfer/{dynamics}")
        if e is None:
            continue
        default = " (the default)" if dynamics == reacher_env.DEFAULT_DYNAMICS else ""
        lines.append(f"| `{dynamics}`{default} | {e['mean']:.2f} | {e['episodes']} | "
                     f"{', '.join(f'{m:.2f}' for m in e['episode_means'])} | {e['commit'][:7]} |")
    lines.append(f"| Unity (its training log's last ten episodes, with noise) | {UNITY_POLICY_LOG} | 10 | | |")
    return "\n".join(lines)


def random_play_table(data: dict) -> str:
    """Section 5: the course notebook's random agent on each dynamics, and how well the public ten fit it."""
    lines = ["| random play | episodes | mean | median | 90th percentile | max | P(ten as low as the public) "
             "| P(ten as high) | fits |", "|---" * 9 + "|"]
    for dynamics in (d for d in reacher_env.DYNAMICS if f"random_play/{d}" in data):  # those random_play.py ran on
        e = data[f"random_play/{dynamics}"]
        s, fit = np.asarray(e["scores"]), e["fit"]["1"]
        lines.append(f"| {dynamics} | {len(s)} | {s.mean():.2f} | {np.median(s):.2f} | {np.percentile(s, 90):.2f} "
                     f"| {s.max():.2f} | {fit['p_low']:.3f} | {fit['p_high']:.3f} | {'yes' if fit['fits'] else 'no'} |")
    pub = np.asarray(PUBLIC_RANDOM)
    lines.append(f"| ten public notebooks (Unity) | {len(pub)} | {pub.mean():.2f} | {np.median(pub):.2f} "
                 f"| {np.percentile(pub, 90):.2f} | {pub.max():.2f} | | | |")
    return "\n".join(lines)


def _seeds_text(entries: list[dict]) -> str:
    """The entries' seeds, three or more consecutive ones as a range: "0-13, 100-103, 107"."""
    seeds, parts, start = sorted(e["seed"] for e in entries), [], 0
    for i in range(1, len(seeds) + 1):
        if i == len(seeds) or seeds[i] != seeds[i - 1] + 1:
            run = seeds[start:i]
            parts += [f"{run[0]}-{run[-1]}"] if len(run) > 2 else [str(seed) for seed in run]
            start = i
    return ", ".join(parts)


def _threads(machine: str) -> str:
    """The torch threads of a results entry's ``machine`` line, as a sentence says them: "1 thread", "2 threads"."""
    count = int(machine.split(" with ")[-1].split()[0])
    return f"{count} thread" + ("s" if count != 1 else "")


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


def sweep_table(data: dict, rows: list[Row]) -> str:
    """A summary row per configuration, from the runs recorded so far, under the sweep header."""
    lines = ["| configuration | seeds (budget) | solved | median episodes | worst episodes | median minutes "
             "| greedy eval | machine |", "|---|---|---|---|---|---|---|---|"]
    for name, keys in ((r.name, r.keys) for r in rows):
        entries = load_entries(data, [k for k in keys if _has(data, k)])
        if not entries:
            lines.append(f"| {name} | none recorded yet | - | - | - | - | - | - |")
            continue
        s = summarise(entries)
        row = summary_row(name, s)
        budgets = sorted({e["budget"] for e in entries})
        budget = f"{budgets[0]}" if len(budgets) == 1 else f"{budgets[0]}-{budgets[-1]}"
        lines.append(row.replace(" | ", f" | {_seeds_text(entries)} ({budget}) | ", 1) + f" {machines_text(entries)} |")
    return "\n".join(lines)


def _has(data: dict, key: str) -> bool:
    return find_entry(data, key) is not None


def _runs_so_far(data: dict, row: Row) -> list[dict]:
    """The runs of ``row`` recorded so far (a candidate's sweep may stop or still be going)."""
    return load_entries(data, [k for k in row.keys if _has(data, k)])


def per_seed_table(data: dict, row: Row) -> str:
    """One line per run of a configuration: solved at, minutes, best trailing mean, greedy evaluation."""
    lines = ["| seed | `results.json` key | solved at episode | minutes to solve | best trailing-100 mean "
             "| greedy eval (100 episodes) | machine |", "|---|---|---|---|---|---|---|"]
    entries = sorted(load_entries(data, [k for k in row.keys if _has(data, k)]), key=lambda e: e["seed"])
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


def paired_table(data: dict, columns: list[Row]) -> str:
    """One row per seed of the first column's runs, one column per configuration: its solving episode or best mean."""
    runs = [{e["seed"]: e for e in load_entries(data, [k for k in c.keys if _has(data, k)])} for c in columns]
    lines = ["| seed | " + " | ".join(c.name for c in columns) + " |", "|---" * (len(columns) + 1) + "|"]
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


def _mean_at(trailing: np.ndarray, episode: int) -> str:
    """A table cell: a run's trailing-100 mean at ``episode``, or "-" where the run stopped before it."""
    return f"{trailing[episode - 1]:.2f}" if len(trailing) >= episode else "-"


def curve_table(data: dict, rows: list[Row], at: tuple[int, ...] = (50, 100, 150, 200)) -> str:
    """Each run's trailing-100 mean at a few episodes (a run stopped by hand included, flagged), and its outcome."""
    head = " | ".join(f"mean at {a}" for a in at)
    lines = [f"| run (`results.json` key) | {head} | outcome |", "|---" * (len(at) + 2) + "|"]
    for name, keys in ((r.name, r.keys) for r in rows):
        for e in sorted(load_entries(data, [k for k in keys if _has(data, k)]), key=lambda e: e["seed"]):
            trailing = trailing_means(e["scores"])
            cells = " | ".join(_mean_at(trailing, a) for a in at)
            if e["solved_episode"] is not None:
                outcome = f"solved at {e['solved_episode']}"
            elif e.get("stopped"):
                outcome = f"stopped by hand at {e['episodes_run']} of {e['budget']}"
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
        best = trailing_means(s).max()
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


def reproduce_table(data: dict) -> str:
    """Each reproduction run's trailing-100 mean at episodes 100, 200 and 264, beside the original report's."""
    at = tuple(ORIGINAL_CURVE)
    lines = curve_table(data, [*REPRODUCE, REPORT_PRESET], at=at).splitlines()
    original = " | ".join(f"{ORIGINAL_CURVE[a]:.2f}" for a in at)
    return "\n".join([*lines, f"| the original report, on the Unity arm (one run) | {original} | solved at 264 |"])


def reproduce_summary_table(data: dict) -> str:
    """Section 5's table: each reproduction's trailing-100 means at 100, 200 and 264, seed by seed."""
    at = tuple(ORIGINAL_CURVE)
    lines = ["| run | seeds | " + " | ".join(f"mean at {a}" for a in at) + " | solved |", "|---" * (len(at) + 3) + "|"]
    names = {TEMPLATE_TEXT.name: "text's reading (every 5 steps, sigma 0.1)",
             TEMPLATE_UNITY.name: "the same, Unity's dynamics",
             TEMPLATE_TABLE.name: "table's reading (every 4 steps, sigma 0.01)",
             STILL_LONG.name: "text's reading, a still goal",
             REPORT_PRESET.name: "`report` preset (bugs fixed)"}
    for row in [*REPRODUCE, STILL_LONG, REPORT_PRESET]:
        runs = sorted(load_entries(data, [k for k in row.keys if _has(data, k)]), key=lambda e: e["seed"])
        trailing = [trailing_means(e["scores"]) for e in runs]
        means = [", ".join(_mean_at(t, a) for t in trailing) for a in at]
        solved = _solved(runs)
        lines.append(f"| {names[row.name]} | {_seeds_text(runs)} | {' | '.join(means)} | {solved} of {len(runs)} |")
    original = " | ".join(f"{ORIGINAL_CURVE[a]:.2f}" for a in at)
    return "\n".join([*lines, f"| the original report, Unity arm | one run | {original} | at 264 |"])


def _probe_stats(runs: list[dict]) -> dict[str, list[float]]:
    """Each run's mean score over the probes' episodes, over their first 10 and over their last 10 (by seed)."""
    scores = [np.asarray(e["scores"][:PROBE_EPISODES]) for e in sorted(runs, key=lambda e: e["seed"])]
    if any(len(s) < PROBE_EPISODES for s in scores):
        raise ValueError(f"a probe's run has fewer than {PROBE_EPISODES} episodes: {[len(s) for s in scores]}")
    return {"mean": [s.mean() for s in scores], "first10": [s[:10].mean() for s in scores],
            "last10": [s[-10:].mean() for s in scores]}


def template_probe_table(data: dict) -> str:
    """Appendix B: each probe of the template beside the text's reading, over the same seeds' first episodes."""
    n = PROBE_EPISODES
    lines = [f"| run | seeds | mean of episodes 1-{n} | of episodes 1-10 | of episodes {n - 9}-{n} |",
             "|---|---|---|---|---|"]
    for row in [TEMPLATE_TEXT, *TEMPLATE_PROBES]:
        runs = _runs(data, row)
        stats = _probe_stats(runs)
        cells = [", ".join(f"{v:.2f}" for v in stats[name]) for name in ("mean", "first10", "last10")]
        lines.append(f"| {row.name} | {_seeds_text(runs)} | {' | '.join(cells)} |")
    return "\n".join(lines)


def _diagnosed(data: dict) -> list[dict]:
    """The runs of ``benchmarks/diagnose.py`` on one arm, by seed."""
    return load_entries(data, _seed_keys(data, "diagnose/1arm/"))


def tables(data: dict) -> dict[str, str]:
    """Every table by name."""
    return {
        "config": agent.DDPGConfig().to_markdown(),
        "by_goal": by_goal_table(data),
        "headline": aggregate_table(data, [EVAL_1ARM, EVAL_20ARM, DEFAULT_1ARM, FINAL_20ARM]),
        "seeds_eval_1arm": per_seed_table(data, EVAL_1ARM),
        "seeds_eval_20arm": per_seed_table(data, EVAL_20ARM),
        "schedule_seeds": paired_table(data, [DEFAULT_1ARM.seeds(*range(14)), U5B256_1ARM]),
        "seeds_1arm": per_seed_table(data, DEFAULT_1ARM),
        "seeds_20arm": per_seed_table(data, FINAL_20ARM),
        "ablation": sweep_table(data, [DEFAULT_1ARM.seeds(*range(5)), *ABLATIONS,  # five seeds in each one-arm row
                                       FINAL_20ARM, *ABLATIONS_20ARM]),  # and six in each twenty-arm row
        # 264: the episode at which the original report's run solved the Unity arm.
        "report_preset": curve_table(data, [REPORT_PRESET, *REPORT_PRESET_PROBES,
                                            DEFAULT_1ARM.seeds(0, 1)],
                                     at=(50, 100, 150, 200, 264, 300)),
        "probes": sweep_table(data, PROBES),
        "twin": sweep_table(data, [DEFAULT_1ARM.seeds(*range(14)), ONE_CRITIC_1ARM]),
        "twin_seeds": paired_table(data, [DEFAULT_1ARM.seeds(*range(14)), ONE_CRITIC_1ARM, TD3_1ARM]),
        "harness": harness_table(data),
        "sb3": sb3_table(data),
        "speed": speed_table(data),
        "budget": budget_table(data),
        "archive": archive_table(data),
        "physics": physics_table(),
        "dynamics": dynamics_table(data),
        "reproduce": reproduce_table(data),
        "reproduce_summary": reproduce_summary_table(data),
        "template_probes": template_probe_table(data),
        "course_recipes": course_table(data),
        "diagnose": diagnose.summary_table(_diagnosed(data)),
        "choice": choice_table(data),
        "control_seeds": paired_table(data, [CHOICE_CONTROL, CHOICE_CHEAPER, EVAL_CHEAPER_1ARM]),
        "algorithm": algorithm_text(),
        "profile": profile_table(data),
        "physics_rule": physics_rule_table(data),
        "random_play": random_play_table(data),
        "transfer": transfer_table(data),
    }


# --- aggregates and sentences ---------------------------------------------------------
def seconds_an_episode(entries: list[dict]) -> float:
    """Wall seconds an episode over recorded runs, each weighted by its episodes."""
    return 60 * sum(e["wall_minutes"] for e in entries) / sum(e["episodes_run"] for e in entries)


def minutes_to_solve(entries: list[dict]) -> np.ndarray:
    """Each run's minutes to solve, an unsolved run's at its whole budget (issue 36's rule), (runs,).

    A run that stopped unsolved before its budget counts at its budget in its own seconds an episode.
    """
    return np.array([e["solved_minutes"] if e["solved_minutes"] is not None
                     else e["wall_minutes"] * e["budget"] / e["episodes_run"] for e in entries])


def choice(data: dict, rows: list[Row]) -> list[dict[str, Any]]:
    """Issue 36's rule on each candidate's runs so far: solved share, percentile minutes, and which one it picks.

    Among the rows with at least ``CHOICE_MIN_SEEDS`` runs and at least ``CHOICE_SOLVED_SHARE`` of them solved,
    the one with the smallest ``CHOICE_PERCENTILE``-th percentile of :func:`minutes_to_solve` is ``chosen``.
    """
    out = []
    for row in rows:
        runs = _runs_so_far(data, row)
        if any(e["budget"] != CHOICE_BUDGET for e in runs):
            raise ValueError(f"{row.name}: the rule compares runs of {CHOICE_BUDGET} episodes, got budgets "
                             f"{sorted({e['budget'] for e in runs})}")
        share = _solved(runs) / len(runs) if runs else 0.0
        minutes = float(np.percentile(minutes_to_solve(runs), CHOICE_PERCENTILE)) if runs else math.inf
        out.append(dict(row=row, runs=runs, share=share, minutes=minutes, chosen=False,
                        eligible=len(runs) >= CHOICE_MIN_SEEDS and share >= CHOICE_SOLVED_SHARE))
    eligible = [c for c in out if c["eligible"]]
    if eligible:
        min(eligible, key=lambda c: c["minutes"])["chosen"] = True
    return out


def choice_table(data: dict) -> str:
    """Appendix D: issue 36's candidates on the tuning seeds, with the rule's figures."""
    lines = [f"| configuration | seeds run | solved | median episodes (95% CI) | IQM (95% CI) "
             f"| {CHOICE_PERCENTILE}th-percentile minutes | seconds an episode | machine | meets the rule |",
             "|---" * 9 + "|"]
    for c in choice(data, CHOICES):
        runs = c["runs"]
        if not runs:
            continue
        a = aggregates(runs)
        verdict = "chosen" if c["chosen"] else "yes" if c["eligible"] else (
            f"no: fewer than {CHOICE_MIN_SEEDS} seeds" if len(runs) < CHOICE_MIN_SEEDS
            else f"no: under {CHOICE_SOLVED_SHARE:.0%} solved")
        lines.append(f"| {c['row'].name} | {_seeds_text(runs)} | {a['solved']}/{a['runs']} "
                     f"| {fmt(a['median'])} ({interval_text(a['median_ci'])}) | {fmt(a['iqm'])} "
                     f"({interval_text(a['iqm_ci'])}) | {c['minutes']:.1f} | {seconds_an_episode(runs):.2f} "
                     f"| {machines_text(runs)} | {verdict} |")
    return "\n".join(lines)


def control_standing(cands: list[dict[str, Any]]) -> tuple[str, str]:
    """Where the rule leaves the control on its runs so far: section 2's sentence and appendix D's.

    Args:
        cands: :func:`choice`'s candidates, ``CHOICE_CONTROL`` among them.

    Raises:
        ValueError: where the rule now picks another candidate: the Report's account of the choice is then wrong.
    """
    control = next(c for c in cands if c["row"] is CHOICE_CONTROL)
    other = [c["row"].name for c in cands if c["chosen"] and c is not control]
    if other:
        raise ValueError(f"the rule now picks {other[0]!r}, not the control; the Report says it chose the control")
    share, left = f"{control['share']:.0%}", len(CHOICE_SEEDS) - len(control["runs"])
    if left:
        return ("A rule stated before the runs chose it (appendix D).",
                f"On all its runs so far it solved {share}, with {left} of the {len(CHOICE_SEEDS)} seeds still "
                "to run; the choice table's last column applies the rule to the runs so far.")
    if control["chosen"]:
        return ("A rule stated before the runs chose it, and still does on all its seeds (appendix D).",
                f"On all {len(CHOICE_SEEDS)} seeds it solved {share}, at least the rule's "
                f"{CHOICE_SOLVED_SHARE:.0%}, and the rule still picks it (the choice table's last column).")
    return (f"A rule stated before the runs chose it; on all {len(CHOICE_SEEDS)} seeds no candidate meets "
            "the rule (appendix D).",
            f"On all {len(CHOICE_SEEDS)} seeds it solved {share}, under the rule's {CHOICE_SOLVED_SHARE:.0%}: "
            "applied to every tuning seed, the rule is met by no candidate (the choice table's last column).")


def _runs(data: dict, row: Row) -> list[dict]:
    return load_entries(data, row.keys)


def aggregate_table(data: dict, rows: list[Row]) -> str:
    """Section 5's table: solve rate, median and IQM with 95% intervals (rliable), worst seed, cost by machine.

    The cost is seconds an episode and median minutes to solve. Minutes compare only within one machine, so
    a row whose runs ran on several CPUs gives its cost for each, with that CPU's count of runs.
    """
    lines = ["| configuration | seeds (budget) | solved | median episodes (95% CI) | IQM (95% CI) | worst "
             "| seconds an episode | median minutes | machine |", "|---" * 9 + "|"]
    for row in rows:
        runs = _runs(data, row)
        a, s = aggregates(runs), summarise(runs)
        by_cpu = _group(runs, lambda e: cpu_name(e["machine"]))
        several = len(by_cpu) > 1
        seconds = "; ".join(f"{seconds_an_episode(r):.2f}" for r in by_cpu.values())
        minutes = "; ".join(fmt(summarise(r)["median_minutes"], 1) for r in by_cpu.values())
        cpus = "; ".join(f"{cpu} ({len(r)} runs)" if several else cpu for cpu, r in by_cpu.items())
        lines.append(f"| {row.name} | {_seeds_text(runs)} ({s['budget']}) | {a['solved']}/{a['runs']} "
                     f"| {fmt(a['median'])} ({interval_text(a['median_ci'])}) | {fmt(a['iqm'])} "
                     f"({interval_text(a['iqm_ci'])}) | {fmt(a['worst'])} | {seconds} | {minutes} | {cpus} |")
    return "\n".join(lines)


def algorithm_text() -> str:
    """Section 2's pseudo-code, with the default's schedule and settings."""
    c = agent.DDPGConfig()
    return ("```\n"
            "initialise actor mu, critics Q1, Q2, targets mu' <- mu, Qi' <- Qi, replay buffer R\n"
            "for each episode:\n"
            f"    reset the OU noise N (sigma {c.ou_sigma:g}, decayed by {c.ou_sigma_decay:g} an episode, "
            f"to {c.ou_sigma_min:g})\n"
            "    for each step t:\n"
            "        a_t = clip(mu(s_t) + N_t, -1, 1); step; store (s_t, a_t, r_t, s_t+1, terminal_t) in R\n"
            f"        every {c.learn_every} steps (once R holds {c.warmup}), {c.learn_updates} times:\n"
            f"            sample a batch of {c.batch_size} from R\n"
            f"            relabel {c.relabel_share:.0%} of it: a fresh goal in s and s' "
            f"({c.relabel_achieved:.0%} of them near the hand), r recomputed\n"
            f"            y = r + {c.gamma:g} * (1 - terminal) * min_i Qi'(s', mu'(s'))   "
            "# a time-limit cut is not terminal\n"
            "            update Q1, Q2 to minimise the sum of (Qi(s, a) - y)^2, their joint gradient norm "
            f"clipped at {c.critic_grad_clip:g}\n"
            "            update mu to maximise Q1(s, mu(s))\n"
            f"            mu' <- {c.tau:g} mu + (1 - {c.tau:g}) mu';  Qi' likewise\n"
            "```")


def _solved(runs: list[dict]) -> int:
    """How many of ``runs`` solved."""
    return sum(e["solved_episode"] is not None for e in runs)


def _beside(runs: list[dict], other: list[dict], name: str) -> str:
    """Each run's outcome by seed, beside ``other``'s run of that seed (``name``'s) where there is one."""
    other_of = {e["seed"]: e for e in other}
    return "; ".join(f"{e['seed']}: {_outcome(e)}" + (f" ({name}: {_outcome(other_of[e['seed']])})"
                                                      if e["seed"] in other_of else "")
                     for e in sorted(runs, key=lambda e: e["seed"]))


def _row(entry: dict, matches: Callable[[str], bool]) -> dict:
    """The one row of a benchmark's entry whose ``what`` ``matches``; a clear error where none or several do."""
    found = [r for r in entry["rows"] if matches(r["what"])]
    if len(found) != 1:
        raise ValueError(f"{entry['command']!r}: expected one matching row, found {len(found)} among "
                         f"{[r['what'] for r in entry['rows']]}")
    return found[0]


def _check_one_config(runs: list[dict], name: str) -> None:
    """Raises unless ``runs`` recorded one config, bar the seed, on the fields they all record.

    A field that a later commit added (the saturation penalty's) is missing from older runs, which trained
    without it; a field that two runs record with different values means two configs under one name.
    """
    configs = [{k: v for k, v in e["config"].items() if k != "seed"} for e in runs]
    shared = set.intersection(*(set(c) for c in configs)) if configs else set()
    differ = sorted(k for k in shared if len({repr(c[k]) for c in configs}) > 1)
    if differ:
        raise ValueError(f"{name}: its runs recorded different configs, in {differ}; expected one config")


def _group(runs: list[dict], key: Callable[[dict], str]) -> dict[str, list[dict]]:
    """``runs`` grouped by ``key``, in the order each group first appears in ``runs``."""
    groups: dict[str, list[dict]] = {}
    for e in runs:
        groups.setdefault(key(e), []).append(e)
    return groups


def _by_commit(runs: list[dict]) -> list[tuple[str, list[dict]]]:
    """``runs`` grouped by the short commit they ran on, the group with the lowest seed first."""
    return list(_group(sorted(runs, key=lambda e: e["seed"]), lambda e: e["commit"][:7]).items())


def _outcome(run: dict) -> str:
    """A run in a few words: "solved at N", or "not solved, best trailing mean X"."""
    if run["solved_episode"] is not None:
        return f"solved at {run['solved_episode']}"
    return f"not solved, best trailing mean {run['best_mean100']:.2f}"


def _unsolved_text(runs: list[dict]) -> str:
    """The runs that did not solve, by seed, each "never learnt" or "cut off" with its best trailing mean."""
    return ", ".join(f"{e['seed']} ({'never learnt' if never_learnt(e) else 'cut off'}, "
                     f"best trailing mean {e['best_mean100']:.2f})"
                     for e in sorted(runs, key=lambda e: e["seed"]) if e["solved_episode"] is None) or "-"


def _best(runs: list[dict], episode: int) -> float:
    """The highest trailing-100 mean at ``episode`` among ``runs``."""
    return max(trailing_means(e["scores"])[episode - 1] for e in runs)


def _span(values: list[float]) -> str:
    return f"{min(values):.2f} to {max(values):.2f}"


COMPARE_AT = 200
"""The episode at which section 5 compares the template's runs with the original's printed trailing mean."""


TEMPLATE_STYLE = "ddpg config (baseline: the course template's style)"
"""bench_learner's row of the course template's style of update."""


def row_figures(tag: str, runs: list[dict]) -> dict[str, str]:
    """A row's aggregate figures, each named ``<tag>_<figure>``: what a sentence about its runs quotes.

    ``iqm`` and ``median`` read "> budget" where unsolved runs reach the middle (see :func:`records.fmt`);
    ``unsolved_bests`` spans the unsolved runs' best trailing means ("-" when all solved).
    """
    a, s = aggregates(runs), summarise(runs)
    bests = sorted(e["best_mean100"] for e in runs if e["solved_episode"] is None)
    solved_minutes = [e["solved_minutes"] for e in runs if e["solved_minutes"] is not None]
    cpus = sorted({cpu_name(e["machine"]) for e in runs})
    cores = sorted({e["machine"].split(", ")[1] for e in runs})
    never, cut_off = unsolved_kinds(runs)
    return {f"{tag}_{name}": value for name, value in dict(
        runs=str(a["runs"]), seeds=_seeds_text(runs), solved=str(a["solved"]), budget=str(s["budget"]),
        never_learnt=str(never), cut_off=str(cut_off),
        median=fmt(a["median"]), median_ci=interval_text(a["median_ci"]), iqm=fmt(a["iqm"]),
        iqm_ci=interval_text(a["iqm_ci"]), worst=fmt(a["worst"]), unsolved=str(len(bests)),
        unsolved_bests=_span(bests) if bests else "-", seconds=f"{seconds_an_episode(runs):.2f}",
        median_minutes=fmt(s["median_minutes"], 1),
        worst_minutes=f"{max(solved_minutes):.1f}" if len(solved_minutes) == len(runs) else "> budget",
        machine=", ".join(cpus), cores=", ".join(cores)).items()}


def paragraph_figures(data: dict) -> dict[str, str]:
    """The figures of the headline and of section 5's paragraphs (schedule, ablation, speed, reproduction)."""
    made: dict[str, str] = {}
    runs_of: dict[str, list[dict]] = {}  # each row's runs, by its tag
    c, cheap = agent.DDPGConfig(), agent.DDPGConfig(**SCHEDULE_5X256)
    made.update(cfg_updates=str(c.learn_updates), cfg_batch=str(c.batch_size), cfg_every=str(c.learn_every),
                cheap_updates=str(cheap.learn_updates), cheap_batch=str(cheap.batch_size),
                tuning_seeds=_seeds_text([{"seed": seed} for seed in TUNING_SEEDS]))
    for tag, row in (("eval_1arm", EVAL_1ARM), ("eval_20arm", EVAL_20ARM), ("before_1arm", EVAL_CHEAPER_1ARM),
                     ("before_20arm", EVAL_SEEDS100_20ARM), ("cheap04", U5B256_1ARM),
                     ("default04", DEFAULT_1ARM.seeds(*range(5))), ("schedule_20arm", SCHEDULE_20ARM)):
        runs_of[tag] = _runs(data, row)
        made.update(row_figures(tag, runs_of[tag]))
    control = _runs_so_far(data, CHOICE_CONTROL)
    before = {e["seed"]: e for e in runs_of["before_1arm"]}
    # The control's seeds that the cheaper schedule's evaluation left unsolved, and those of them it solved.
    hard = [e for e in control if before[e["seed"]]["solved_episode"] is None]
    rescued = [e for e in hard if e["solved_episode"] is not None]
    made.update(row_figures("choice_control", control), never_learnt_below=f"{NEVER_LEARNT_BELOW:g}",
                choice_control_hard=str(len(hard)), choice_control_rescued_count=str(len(rescued)),
                choice_control_rescued=_seeds_text(rescued) or "-",
                choice_control_unsolved_seeds=_unsolved_text(control))
    _check_one_config(control, CHOICE_CONTROL.name)  # the appendix says its commits trained one config
    made["control_commits"] = "; ".join(f"{_seeds_text(group)} at {commit}" for commit, group in _by_commit(control))
    made["choice_rule_said"], made["choice_control_standing"] = control_standing(choice(data, CHOICES))
    # The schedule's cost: bench_budget timed both schedules side by side in one process.
    budget = {r["variant"]: r for r in data["budget/1arm"]["rows"]}
    now, cheaper = budget["the default"], budget["5 updates of batch 256 every 10 steps"]
    made.update(schedule_ratio=f"{now['seconds'] / cheaper['seconds']:.2f}",
                budget_default_seconds=f"{now['seconds']:.2f}", budget_cheap_seconds=f"{cheaper['seconds']:.2f}")
    # The ablation: each row's solved seeds, and the seed that stalled worst without either addition.
    for tag, row in zip(("no_twin", "no_near", "no_either", "no_relabel", "no_addition"), ABLATIONS, strict=True):
        made[f"{tag}_solved"] = str(_solved(_runs(data, row)))
    stalled = min(_runs(data, ABLATIONS[2]), key=lambda e: e["best_mean100"])
    made.update(no_either_stalled_seed=str(stalled["seed"]), no_either_stalled_best=f"{stalled['best_mean100']:.2f}")
    # An update's cost (bench_learner) and the harness's throughput.
    e = data[SPEED_KEY]
    ms = {r["what"].removeprefix("ms an update, "): r for r in e["rows"]}
    default = ms["default config (baseline: the baseline checkout)"]
    floor = ms["default config (baseline: its matrix products alone, a floor)"]
    made.update(speed_commit=e["commit"][:7], speed_baseline=e["baseline"][:7], speed_machine=cpu_name(e["machine"]),
                speed_ratio=f"{default['ratio']:.2f}", speed_ours=f"{default['ours']:.2f}",
                speed_before=f"{default['baseline']:.2f}",
                speed_ddpg_ratio=f"{ms['ddpg config (baseline: the baseline checkout)']['ratio']:.2f}",
                speed_template_ratio=f"{ms[TEMPLATE_STYLE]['ratio']:.2f}",
                speed_floor=f"{floor['baseline']:.2f}", speed_over_floor=f"{1 / floor['ratio']:.2f}",
                speed_episode_1thread=f"{e['episode_seconds']['1']:.2f}",
                speed_episode_2threads=f"{e['episode_seconds']['2']:.2f}",
                **{f"speed_part_{k.split()[0]}": f"{v / 1e3:.2f}" for k, v in e["update_parts_us"].items()})
    h_before, h_after = data[HARNESS_BEFORE], data[HARNESS_AFTER]
    made.update(harness_episodes=str(h_after["episodes"] // 2), harness_after=f"{h_after['episodes_per_hour']:.0f}",
                harness_before=f"{h_before['episodes_per_hour']:.0f}",
                harness_ratio=f"{h_after['episodes_per_hour'] / h_before['episodes_per_hour']:.2f}")
    # Does the original report reproduce: the template's runs, the report preset, the template's probes.
    text, unity, table = (_runs(data, row) for row in REPRODUCE)
    fixed = load_entries(data, REPORT_PRESET.keys)
    made.update(template_runs=str(len(text + unity + table)), template_solved=str(_solved(text + unity + table)),
                compare_at=str(COMPARE_AT), template_best_at=f"{_best(text + unity + table, COMPARE_AT):.2f}",
                text_best_at=f"{_best(text, COMPARE_AT):.2f}", unity_best_at=f"{_best(unity, COMPARE_AT):.2f}",
                table_best_at=f"{_best(table, COMPARE_AT):.2f}", original_at=f"{ORIGINAL_CURVE[COMPARE_AT]:.2f}",
                report_preset_solved=str(_solved(fixed)), report_preset_runs=str(len(fixed)))
    made.update(probe_figures(data))
    return made


def probe_figures(data: dict) -> dict[str, str]:
    """The figures of section 5's sentence on the template's probes, each beside the text's reading's."""
    base = _runs(data, TEMPLATE_TEXT)  # the probes' seeds are its seeds (TEMPLATE_SEEDS), so their means pair
    plain = _probe_stats(base)
    hand, still, goal = (_probe_stats(_runs(data, row)) for row in (HAND_PROBE, STILL_PROBE, GOAL_PROBE))
    still_long = _runs(data, STILL_LONG)
    return dict(probe_seeds=_seeds_text(base), probe_length=str(PROBE_EPISODES),
                probe_hand_mean=_span(hand["mean"]), probe_still_mean=_span(still["mean"]),
                probe_plain_mean=_span(plain["mean"]), probe_original=f"{ORIGINAL_CURVE[PROBE_EPISODES]:.2f}",
                still_long_solved=str(_solved(still_long)), still_long_runs=str(len(still_long)),
                still_long_budget=str(min(e["budget"] for e in still_long)),
                touch_radius=f"{reacher_env.touch_distance():g}",
                probe_touch_radius=f"{reacher_env.touch_distance(GOAL_PROBE.probe['goal_size']):g}",
                probe_goal_first10=_span(goal["first10"]), probe_plain_first10=_span(plain["first10"]))


SPEED_KEY = "speed/learner_phases_1thread"


HARNESS_BEFORE, HARNESS_AFTER = "harness/throughput/1arm_before/jobs2/seeds50-51", \
    "harness/throughput/1arm_after/jobs2/seeds50-51"
"""The sweep harness on the same two seeds, before this schedule and code (an earlier commit's checkout) and after."""


def profile_table(data: dict) -> str:
    """The profile's top rows (torch.profiler), as a table."""
    lines = ["| op | input shapes | calls an update | us an update | share |", "|---|---|---|---|---|"]
    for r in data[SPEED_KEY]["profile"]:
        lines.append(f"| `{r['op']}` | {r['shapes']} | {r['calls_per_update']:g} | {r['us_per_update']:.0f} "
                     f"| {r['share']:.1%} |")
    return "\n".join(lines)

PROBE_POLICIES = {
    "random uniform": "random, U(-1, 1) each step",
    "random gaussian": "random, N(0, 1) clipped (the course notebooks')",
    "OU template 0.1": "the template's OU noise alone, sigma 0.1 (the report's text)",
    "OU template 0.01": "the template's OU noise alone, sigma 0.01 (the report's table)",
    "OU gaussian 0.1": "Gaussian OU noise alone, sigma 0.1",
    "controller": "the Jacobian-transpose controller, best gains",
}
"""probe_dynamics.py's policies, as the dynamics table names them, in its order."""


def dynamics_table(data: dict) -> str:
    """Appendix B: each policy on each of the arm's dynamics (probe_dynamics.py's records)."""
    probes = {name: data[f"dynamics/{name}"]["policies"] for name in ("damped", "unity")}
    head = ("| policy | damped: mean score | any reward | hand height | Unity's dynamics: mean score | any reward "
            "| hand height |")
    lines = [head, "|---" * 7 + "|"]
    for key, label in PROBE_POLICIES.items():
        cells = " | ".join(f"{p[key]['mean']:.2f} | {p[key]['any_reward']:.0%} | {p[key]['hand_height']:.1f}"
                           for p in probes.values())
        lines.append(f"| {label} | {cells} |")
    return "\n".join(lines)


def physics_table() -> str:
    """Appendix B: how our arm differs from the Unity one (``reacher_env.UNITY_DIFFERENCES``)."""
    return reacher_env.differences_table()


def profile_plot(data: dict, rows: list[Row], path: str, title: str) -> None:
    """A performance profile: the share of each row's seeds solved by episode N, with 95% bootstrap bands (rliable).

    Saved as PNG, atomically. An unsolved seed never counts as solved, so a curve that ends below 1 shows it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly

    runs = {r.name: solve_episodes(_runs(data, r)) for r in rows}
    budget = max(summarise(_runs(data, r))["budget"] for r in rows)
    episodes = np.arange(0, budget + 1)
    np.random.seed(0)  # rliable's bootstrap draws from numpy's global generator: the same bands each time
    # Solved by episode N: solve episode <= N, i.e. -episode >= -N (rliable counts scores above a threshold).
    shares, bands = rly.create_performance_profile({k: -v[:, None] for k, v in runs.items()}, -episodes - 0.5)
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=100)
    for (name, share), colour in zip(shares.items(), ("tab:blue", "tab:orange", "tab:green", "tab:purple"),
                                     strict=False):
        ax.step(episodes, share, where="post", color=colour, lw=2, label=f"{name} ({len(runs[name])} seeds)")
        ax.fill_between(episodes, bands[name][0], bands[name][1], step="post", color=colour, alpha=0.15)
    ax.set_xlabel("episode N")
    ax.set_ylabel("share of seeds solved by episode N")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    agent.atomic_write(path, lambda f: fig.savefig(f, format="png"))
    plt.close(fig)


PLOTS = {"seeds.png": ([EVAL_1ARM, DEFAULT_1ARM, EVAL_CHEAPER_1ARM],
                       "One arm: the default on evaluation and tuning seeds, and 5 updates of batch 256"),
         "seeds_20arm.png": ([EVAL_20ARM, FINAL_20ARM, SCHEDULE_20ARM],
                             "Twenty arms: the default on evaluation and tuning seeds, and one arm's schedule")}
"""The report's seed plots: file name, rows and title."""


OUTSIDE_FIGURES: dict[str, tuple[float | str, str]] = {
    "original_solved": (264, "the report this project follows: solved at 264 episodes (../shared/reference.md)"),
    "best_public_1arm": (197, "Muhsinka/Reacher: one arm, DDPG, 197 episodes (../shared/reference.md)"),
    "public_20arm_low": (100, "Zartris/TD3_continuous_control: 20 arms, TD3, 100 (../shared/reference.md)"),
    "public_20arm_high": (132, "danielnbarbosa/angela: 20 arms, DDPG, 132 (../shared/reference.md)"),
}
"""Figures from outside this project's runs that sentences quote, each with its source."""


def figures(data: dict) -> dict[str, str]:
    """Every figure that a sentence of Report.md quotes, by name, as the sentence shows it."""
    import reacher_env as R

    random = {d: data[f"random_play/{d}"] for d in reacher_env.DYNAMICS if f"random_play/{d}" in data}
    pub = np.asarray(PUBLIC_RANDOM)
    made = {"public_random_median": f"{np.median(pub):.2f}", "public_random_max": f"{pub.max():.2f}",
            "fit_level": f"{FIT_LEVEL:g}"}
    made.update({name: f"{value:g}" if isinstance(value, float) else str(value)
                 for name, (value, _) in OUTSIDE_FIGURES.items()})
    import bench_budget

    r = agent.DDPGConfig.report()
    made.update(report_updates=str(r.learn_updates), report_batch=str(r.batch_size), report_every=str(r.learn_every),
                report_sigma=f"{r.ou_sigma:g}", target_minutes_1arm=f"{bench_budget.TARGET_MINUTES[1]:g}",
                target_minutes_20arm=f"{bench_budget.TARGET_MINUTES[20]:g}", profile_key=SPEED_KEY)
    made.update(unity_com_shift=f"{R.lower_arm_com_shift(R.DYNAMICS['unity']):.2f}", tick=f"{R.TICK:g}")
    # Appendix B: the policies on each dynamics, and the default on Unity's.
    d, u = (data[f"dynamics/{name}"]["policies"] for name in ("damped", "unity"))
    made.update(angular_drag=f"{R.ANGULAR_DRAG:g}", drag_time=f"{1 / R.ANGULAR_DRAG:g}",
                max_speed=f"{R.MAX_JOINT_SPEED:g}", probe_episodes=str(d["random uniform"]["episodes"]))
    for tag, policies in (("d", d), ("u", u)):
        made[f"{tag}_random"] = f"{policies['random gaussian']['mean']:.2f}"
        made[f"{tag}_random_height"] = f"{policies['random gaussian']['hand_height']:.1f}"
        made[f"{tag}_template_height"] = f"{policies['OU template 0.1']['hand_height']:.1f}"
        made[f"{tag}_template_touch"] = f"{policies['OU template 0.1']['any_reward']:.0%}"
        made[f"{tag}_controller"] = f"{policies['controller']['mean']:.2f}"
    made.update(public_random_min=f"{pub.min():.1f}", public_random_max1=f"{pub.max():.1f}")
    on_unity = sorted(_runs(data, CHEAPER_UNITY_1ARM), key=lambda e: e["seed"])
    damped_runs = _runs(data, DEFAULT_1ARM)
    made.update(default_unity_solved=str(_solved(on_unity)), default_unity_runs=str(len(on_unity)),
                default_unity_seeds=_seeds_text(on_unity), default_unity_budget=str(on_unity[0]["budget"]),
                default_unity_bests=", ".join(f"{e['best_mean100']:.2f}" for e in on_unity),
                default_unity_evals=", ".join(f"{e['eval_mean']:.2f}" for e in on_unity),
                default_damped_solved=str(_solved(damped_runs)), default_damped_runs=str(len(damped_runs)),
                default_damped_seeds=_seeds_text(damped_runs))
    # Section 1: the task, from reacher_env's and agent's constants.
    made.update(obs_size=str(R.OBS_SIZE), action_size=str(R.ACTION_SIZE), torque=f"{R.TORQUE_SCALE:g}",
                reward_per_tick=f"{R.REWARD_PER_TICK:g}", ticks=str(R.TICKS_PER_STEP),
                max_step_reward=f"{R.MAX_STEP_REWARD:g}", max_episode_reward=f"{R.MAX_EPISODE_REWARD:g}",
                episode_steps=str(R.MAX_EPISODE_STEPS), solved_window=str(training.SOLVED_WINDOW),
                solved_score=f"{training.SOLVED_SCORE:g}")
    # The notebook's run: its baselines, its training and its weights.
    nb = data["notebook"]
    cfg, best = nb["config"], max(nb["selection"], key=lambda pair: pair[1])
    made.update(nb_baseline_episodes=str(nb["baseline_episodes"]), nb_random=f"{nb['random_mean']:.2f}",
                nb_controller=f"{nb['controller_mean']:.2f}", nb_seed=str(nb["seed"]),
                nb_updates=str(cfg["learn_updates"]), nb_batch=str(cfg["batch_size"]),
                nb_every=str(cfg["learn_every"]), nb_solved=str(nb["solved_episode"]),
                nb_minutes=f"{nb['solved_minutes']:.2f}", nb_cpu=cpu_name(nb["machine"]),
                nb_threads=_threads(nb["machine"]), nb_checkpoint=str(nb["checkpoint_episode"]),
                nb_selection=f"{best[1]:.2f}", nb_eval=f"{nb['eval_mean']:.2f}", nb_eval_std=f"{nb['eval_std']:.2f}",
                nb_eval_episodes=str(nb["eval_episodes"]))
    # How the evaluation seeds compare with the published results, and where the notebook's run falls among them.
    runs, twenty = _runs(data, EVAL_1ARM), summarise(_runs(data, EVAL_20ARM))
    made["nb_eval_sooner"] = str(sum(e["solved_episode"] is not None and e["solved_episode"] < nb["solved_episode"]
                                     for e in runs))
    # The notebook's seed with another thread count: another run.
    other = [e for e in _runs(data, DEFAULT_1ARM)
             if e["seed"] == nb["seed"] and _threads(e["machine"]) != _threads(nb["machine"])]
    if other:
        made.update(nb_other_threads=_threads(other[0]["machine"]), nb_other_solved=str(other[0]["solved_episode"]))
    one = summarise(runs)
    original, best_public = OUTSIDE_FIGURES["original_solved"][0], OUTSIDE_FIGURES["best_public_1arm"][0]
    made.update(eval_1arm_median=fmt(one["median_episodes"]), eval_1arm_runs=str(one["runs"]),
                eval_1arm_below_original=f"{1 - one['median_episodes'] / original:.0%}",
                eval_1arm_before_best_public=str(sum(e["solved_episode"] is not None
                                                     and e["solved_episode"] < best_public for e in runs)),
                eval_20arm_median=fmt(twenty["median_episodes"]))
    for name, value in paragraph_figures(data).items():
        if made.get(name, value) != value:
            raise ValueError(f"figure {name!r} is made twice, as {made[name]!r} and {value!r}")
        made[name] = value
    import reproduce_report

    bench = reproduce_report.COURSE_RECIPES["benchmark"]
    made.update(bench_arms=str(bench.arms), bench_updates=str(bench.fields["learn_updates"]),
                bench_every=str(bench.fields["learn_every"]), bench_clip=f"{bench.fields['critic_grad_clip']:g}",
                nb_select_every=str(nb["selection"][1][0] - nb["selection"][0][0]))
    # bench_env since the one-arm fast path went: one arm steps through the N-arm path.
    env = data["speed/env"]
    one = _row(env, lambda what: what == "one arm, steps/s (baseline: Reacher-v5)")
    vec = _row(env, lambda what: what.endswith("arms, arm-steps/s (baseline: Reacher-v5)"))
    made.update(env_one_vs_v5=f"{one['ratio']:.2f}", env_vec_vs_v5=f"{vec['ratio']:.2f}",
                env_commit=env["commit"][:7], env_machine=cpu_name(env["machine"]),
                env_episode_seconds=f"{R.MAX_EPISODE_STEPS / one['ours']:.2f}")
    made.update(hand_spread=f"{relabel.HAND_GOAL_SPREAD:g}",
                choice_seeds=_seeds_text([{"seed": s} for s in CHOICE_SEEDS]),
                choice_percentile=str(CHOICE_PERCENTILE), choice_share=f"{CHOICE_SOLVED_SHARE:.0%}",
                choice_min_seeds=str(CHOICE_MIN_SEEDS), choice_budget=str(CHOICE_BUDGET))
    now = _runs_so_far(data, CHOICE_CHEAPER)
    made.update(choice_default_runs=str(len(now)), choice_default_unsolved=str(len(now) - _solved(now)),
                choice_default_at_most=str(len(CHOICE_SEEDS) - (len(now) - _solved(now))),
                choice_seed_count=str(len(CHOICE_SEEDS)),
                choice_default_unsolved_seeds=_unsolved_text(now))
    at_hand = _runs_so_far(data, CHOICE_AT_HAND)
    if at_hand:  # the candidate's first seed, beside the default's diagnosis run of that seed
        first = min(at_hand, key=lambda e: e["seed"])
        made.update(at_hand_seed=str(first["seed"]), at_hand_best=f"{first['best_mean100']:.2f}",
                    at_hand_solved=str(first["solved_episode"]),
                    at_hand_default_solved=str(data[f"diagnose/1arm/seed{first['seed']}"]["solved_episode"]))
    penalised = CHOICE_SATURATION.config(seed=0)  # the candidate's config, as its runs trained with
    made.update(saturation_weight=f"{penalised['saturation_penalty']:g}",
                saturation_bound=f"{penalised['saturation_bound']:g}")
    if runs := _runs_so_far(data, CHOICE_SATURATION):
        made["saturation_by_seed"] = _beside(runs, now, "the cheaper schedule")
    made.update(rule_score=f"{PHYSICS_RULE_SCORE:g}", rule_episode=str(PHYSICS_RULE_EPISODE),
                rule_controller=f"{PHYSICS_RULE_CONTROLLER:g}")
    for row in course_rows(data):
        runs = load_entries(data, row.keys)
        variant = row.keys[0].split("/")[1]
        name = f"{variant}_{_short(row.dynamics)}"
        made[f"{name}_seeds"] = str(len(runs))
        made[f"{name}_solved"] = str(_solved(runs))
        made[f"{name}_best"] = f"{max(max(e['scores']) for e in runs):.2f}"
        made[f"{name}_best_mean"] = f"{max(e['best_mean100'] for e in runs):.2f}"
        made[f"{name}_budget"] = str(max(e["budget"] for e in runs))
    for r in physics_rows(data):
        short = _short(r["dynamics"])
        made[f"rule_{short}_runs"] = str(len(r["runs"]))
        made[f"rule_{short}_reached"] = str(r["reached"])
        made[f"rule_{short}_best100"] = f"{r['best100']:.2f}"
    made.update(page_at50=BENCHMARK_PAGE["at"][50], page_at75=BENCHMARK_PAGE["at"][75])
    diagnosed = {e["seed"]: e for e in _diagnosed(data)}
    made.update(diagnose_machine=", ".join(sorted({cpu_name(e["machine"]) for e in diagnosed.values()})),
                diagnose_commit=", ".join(sorted({e["commit"][:7] for e in diagnosed.values()})),
                diagnose_seeds=_seeds_text(list(diagnosed.values())))
    early = diagnose.WINDOWS[1][1]  # the first two windows: the start of learning
    bounds = [np.mean(e["diagnostics"]["actor_at_bounds"][:early]) for e in diagnosed.values()]
    made.update(diagnose_rows=str(diagnose.FIXED_BATCH), diagnose_early=str(early),
                diagnose_bounds=f"{math.floor(min(bounds) * 100):.0f}-{math.ceil(max(bounds) * 100):.0f}%")
    for seed, e in diagnosed.items():
        made[f"diagnose_{seed}_solved"] = str(e["solved_episode"])
        made[f"diagnose_{seed}_final"] = f"{trailing_means(e['scores'])[-1]:.2f}"
        made[f"diagnose_{seed}_episodes"] = str(e["episodes_run"])
        if f"eval/1arm/seed{seed}" in data:  # the same seed's evaluation run, of the code and machine before
            before = data[f"eval/1arm/seed{seed}"]
            made[f"diagnose_{seed}_before_best"] = f"{before['best_mean100']:.2f}"
            made[f"diagnose_{seed}_before_solved"] = str(before["solved_episode"])
            made["diagnose_before_machine"] = cpu_name(before["machine"])
        made[f"diagnose_{seed}_best"] = f"{e['best_mean100']:.2f}"
    for d, e in [*random.items(), *((p, data[f"random_play/{p}"]) for p in PHYSICS_PROBES
                                    if f"random_play/{p}" in data)]:
        d = _short(d)
        made[f"random_episodes_{d}"] = str(len(e["scores"]))
        made[f"random_mean_{d}"] = f"{np.mean(e['scores']):.2f}"
        made[f"random_median_{d}"] = f"{np.median(e['scores']):.2f}"
        made[f"random_p_low_{d}"] = f"{e['fit']['1']['p_low']:.3f}"
        made[f"random_p_low20_{d}"] = f"{e['fit']['20']['p_low']:.3f}"
        made[f"random_p_high_{d}"] = f"{e['fit']['1']['p_high']:.3f}"
    return made


def render(report: str, generated: dict[str, str], figs: dict[str, str] | None = None) -> str:
    """``report`` with each generated block and marked figure replaced by its value now; raises on an unknown name."""
    def swap(m: re.Match) -> str:
        if m.group(3) not in generated:
            raise KeyError(f"Report.md names block {m.group(3)!r}; this script makes {sorted(generated)}")
        return f"{m.group(1)}{generated[m.group(3)]}\n{m.group(5)}"

    def fill(m: re.Match) -> str:
        if m.group(2) not in (figs or {}):
            raise KeyError(f"Report.md marks figure {m.group(2)!r}; this script makes {sorted(figs or {})}")
        return f"{m.group(1)}{figs[m.group(2)]}{m.group(4)}"

    return FIGURE.sub(fill, BLOCK.sub(swap, report))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rewrite the table blocks of Report.md")
    args = parser.parse_args()
    with open(RESULTS) as f:
        data = json.load(f)
    generated = tables(data)
    if args.write:
        with open(REPORT) as f:
            text = render(f.read(), generated, figures(data))
        agent.atomic_write(REPORT, lambda f: f.write(text.encode()))
        for name, (rows, title) in PLOTS.items():
            profile_plot(data, rows, os.path.join(ROOT, name), title)
        print(f"rewrote the generated blocks of {REPORT} and the plots {', '.join(PLOTS)}")
        return
    for name, text in generated.items():
        print(f"<!-- {name} -->\n{text}\n")
    for name, text in figures(data).items():
        print(f"<!-- fig: {name} -->{text}<!-- /fig -->")


if __name__ == "__main__":
    main()
