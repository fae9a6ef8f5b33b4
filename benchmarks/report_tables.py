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
import json
import os
import re
from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np
import report_rows as rr
from course import COURSE_RECIPES, FIT_LEVEL, PUBLIC_RANDOM
from records import (
    NEVER_LEARNT_BELOW,
    aggregates,
    fmt,
    interval_text,
    load_entries,
    recorded,
    seconds_an_episode,
    seeds_text,
    solve_episodes,
    summarise,
    summary_row,
    unsolved_kinds,
)
from report_rows import Row

import agent
import reacher_env
import training
import unity_env
from training import trailing_means

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "results.json")
REPORT = os.path.join(ROOT, "Report.md")
BLOCK = re.compile(r"(<!-- (table): (\S+) -->\n)(.*?)(<!-- /\2 -->)", re.S)
FIGURE = re.compile(r"(<!-- fig: (\S+) -->)(.*?)(<!-- /fig -->)")
"""A figure in a sentence of Report.md: the generator fills it from :func:`figures`."""


COURSE_AT = (25, 50, 75, 100)
"""The episodes at which appendix C's table gives each course run's episode score."""
BENCHMARK_PAGE = {"source": "the course's Benchmark Implementation page, read from its plot (../shared/reference.md)",
                  "at": {25: "about 1", 50: "about 20", 75: "37-39", 100: "37-39"}, "solved": "near 130"}
"""The published curve of the course's benchmark recipe on the Unity build (20 arms): outside figures."""
PAGE_NEAR_AT50 = 10.0
"""A reading of the benchmark page comes near it if one of its runs scores at least this at episode 50 (the page:
about 20)."""


def score_at(entry: dict, episode: int) -> str:
    """A run's score in ``episode`` (counted from 1) to two places, or "-" if the run stopped before it."""
    return f"{entry['scores'][episode - 1]:.2f}" if len(entry["scores"]) >= episode else "-"


def course_table(data: dict) -> str:
    """Appendix C: each course recipe's episode scores at 25, 50, 75 and 100, seed by seed, beside the published."""
    head = " | ".join(f"at {a}" for a in COURSE_AT)
    lines = [f"| recipe (dynamics) | seeds | {head} | solved |", "|---" * (len(COURSE_AT) + 3) + "|"]
    for row in rr.course_rows(data):
        runs = sorted(load_entries(data, row.keys), key=lambda e: e["seed"])
        cells = [", ".join(score_at(e, a) for e in runs) for a in COURSE_AT]
        solved = [str(e["solved_episode"]) for e in runs if e["solved_episode"] is not None]
        within = max(e["budget"] for e in runs)
        outcome = f"{len(solved)} of {len(runs)} in {within}" + (f" (at {', '.join(solved)})" if solved else "")
        lines.append(f"| {row.name} | {seeds_text(runs)} | {' | '.join(cells)} | {outcome} |")
    page = " | ".join(BENCHMARK_PAGE["at"][a] for a in COURSE_AT)
    lines.append(f"| benchmark, published (Unity) | one run | {page} "
                 f"| {BENCHMARK_PAGE['solved']} |")
    return "\n".join(lines)


FACADE_AT = (10, 20, 40, 50, 60, 100, 150)
"""The episodes at which the facade recipes' table gives each run's episode score."""
CRITERION_B = (41, 60)
"""Issue 48's criterion (b), stated before its runs: ``physx`` beats ``damped`` on the mean episode score over
these episodes (first and last, counted from 1), with the benchmark recipe per arm, on every seed run on both."""
FACADE_RECIPES = {"benchmark_per_arm": "per arm", "benchmark": "10 a phase"}
"""The benchmark recipe's two readings run with Unity's numbers, each with its name in the table."""


def facade_runs(data: dict, variant: str = "benchmark_per_arm") -> dict[str, list[dict]]:
    """A benchmark reading's runs with Unity's numbers, by dynamics (those with runs), each by seed."""
    out = {dyn: sorted(load_entries(data, rr.seed_keys(data, f"reproduce/{variant}_unity_numbers/{dyn}/")),
                       key=lambda e: e["seed"]) for dyn in reacher_env.DYNAMICS}
    return {dyn: runs for dyn, runs in out.items() if runs}


def window_mean(entry: dict, window: tuple[int, int] = CRITERION_B) -> float | None:
    """The mean episode score over ``window`` (episodes counted from 1), None if the run stopped before its end."""
    first, last = window
    return float(np.mean(entry["scores"][first - 1:last])) if len(entry["scores"]) >= last else None


def criterion_b(data: dict) -> tuple[list[int], list[int]]:
    """Criterion (b) seed by seed: the seeds run to the window's end on both dynamics, and those where physx won."""
    runs = {dyn: {e["seed"]: window_mean(e) for e in entries} for dyn, entries in facade_runs(data).items()}
    physx, damped = runs.get("physx", {}), runs.get("damped", {})
    both = sorted(s for s in physx if s in damped and physx[s] is not None and damped[s] is not None)
    return both, [s for s in both if physx[s] > damped[s]]


PHYSICS_RULE_SCORE, PHYSICS_RULE_EPISODE, PHYSICS_RULE_CONTROLLER = 30.0, 100, 37.0
"""The rule, stated before the probes ran: a dynamics becomes the default if (a) the benchmark recipe scores at
least 30 in an episode by episode 100 on most seeds, (b) random play fits the public ten, and (c) the
controller scores at least 37."""

TRANSFER_BAR, FACADE_SEEDS = 35.0, 2
"""Issue 48's rule, stated before its runs: ``physx`` becomes the default if (a) the shared Unity-trained actor
scores at least ``TRANSFER_BAR`` on it through the facade, (b) :func:`criterion_b` holds on each of
``FACADE_SEEDS`` seeds and (c) the controller scores at least ``PHYSICS_RULE_CONTROLLER`` on it."""


def controller_mean(data: dict, dynamics: str) -> float | None:
    """The Jacobian controller's mean score on ``dynamics`` (``probe_dynamics.py policies``), None if not probed."""
    probe = data.get(f"dynamics/{dynamics}")
    return None if probe is None else probe["policies"]["controller"]["mean"]


def default_rule(data: dict) -> dict[str, bool | None]:
    """Issue 48's criteria (a), (b) and (c) for ``physx`` (None: not yet measured), and ``"met"``, all three."""
    transfer, controller = data.get("transfer/physx"), controller_mean(data, "physx")
    both, won = criterion_b(data)
    rule = {"a": None if transfer is None else transfer["mean"] >= TRANSFER_BAR,
            "b": False if won != both else None if len(both) < FACADE_SEEDS else True,
            "c": None if controller is None else controller >= PHYSICS_RULE_CONTROLLER}
    return {**rule, "met": all(rule.values())}


PHYSX_CHECK = {1: range(5), 20: range(3)}
"""Issue 48's check before ``physx`` becomes the default: our learner on it, tuning seeds by arm count (one arm:
0-4, budget 200; twenty arms: 0-2, budget 150); it must solve every one."""


def physx_check(data: dict) -> dict[int, tuple[int, int]]:
    """Our learner on ``physx``: (solved, run) of :data:`PHYSX_CHECK`'s seeds so far, by arm count."""
    out = {}
    for arms, seeds in PHYSX_CHECK.items():
        keys = (f"tuning/{arms}arm_physx/seed{s}" for s in seeds)
        runs = [data[k] for k in keys if k in data and not data[k]["stopped"]]  # a run stopped early: not yet
        out[arms] = (_solved(runs), len(runs))
    return out


def default_verdict(data: dict) -> str:
    """The rule's verdict in words, for section 5, with our learner's check on ``physx`` where the rule is met."""
    rule = default_rule(data)
    if rule["met"]:
        check = physx_check(data)
        (one, one_run), (twenty, twenty_run) = check[1], check[20]
        tally = f"{one} of {one_run} one-arm and {twenty} of {twenty_run} twenty-arm tuning seeds"
        if one < one_run or twenty < twenty_run:
            return f"all three hold, but on it our learner, unchanged, solved {tally}, so it is to be tuned there first"
        return f"all three hold: `physx` becomes the default once our learner solves every tuning seed there " \
               f"(so far {tally})"
    failed = [k for k in "abc" if rule[k] is False]
    open_ = [k for k in "abc" if rule[k] is None]
    if failed:
        return f"({') and ('.join(failed)}) failed, so `damped` stays the default and `physx` an option"
    return f"({') and ('.join(open_)}) not yet measured, so `damped` stays the default for now"


def facade_table(data: dict) -> str:
    """Appendix C: the benchmark recipe's readings through Unity's numbers, episode scores run by run."""
    first, last = CRITERION_B
    lines = [f"| updates | dynamics | seed | {' | '.join(f'at {a}' for a in FACADE_AT)} | mean of {first}-{last} "
             "| commit |", "|---" * (len(FACADE_AT) + 5) + "|"]
    for variant, name in FACADE_RECIPES.items():
        for dyn, entries in facade_runs(data, variant).items():
            for e in entries:
                cells = [score_at(e, a) for a in FACADE_AT]
                mean = window_mean(e)
                lines.append(f"| {name} | `{dyn}` | {e['seed']} | {' | '.join(cells)} | "
                             f"{'-' if mean is None else f'{mean:.2f}'} | {e['commit'][:7]} |")
    page = {50: BENCHMARK_PAGE["at"][50], 60: "35 by 60-65", 100: BENCHMARK_PAGE["at"][100]}
    lines.append(f"| Unity, published | | one run | {' | '.join(page.get(a, '-') for a in FACADE_AT)} | | |")
    return "\n".join(lines)


PHYSICS_PROBES = {"unity:joint_damping=20,joint_armature=1": "Unity's arm with hinge damping 20 and armature 1",
                  "damped:joint_damping=40": "the damped arm with hinge damping 40"}
"""The dynamics probed between the damped arm and Unity's (does the benchmark recipe learn on any?), chosen
because random play on them fits the public figures, each with its name in the report."""


def physics_rule_table(data: dict) -> str:
    """Appendix B's decision: per dynamics, the benchmark recipe by episode 100, random play's fit, the controller."""
    lines = [f"| dynamics | benchmark seeds | scoring {PHYSICS_RULE_SCORE:g} by episode {PHYSICS_RULE_EPISODE} "
             f"| best episode by then | random play fits | controller (at least {PHYSICS_RULE_CONTROLLER:g}) "
             "| meets all three |", "|---" * 7 + "|"]
    for dynamics in [*reacher_env.DYNAMICS, *PHYSICS_PROBES]:  # those the benchmark recipe ran on
        runs = load_entries(data, rr.seed_keys(data, f"reproduce/benchmark/{dynamics}/"))
        if not runs:
            continue
        best = [max(e["scores"][:PHYSICS_RULE_EPISODE]) for e in runs]  # each run's best episode by then
        reached = sum(b >= PHYSICS_RULE_SCORE for b in best)
        random, controller = data.get(f"random_play/{dynamics}"), controller_mean(data, dynamics)
        fit = random["fit"]["1"] if random else None
        meets = (reached > len(runs) / 2, bool(fit and fit["fits"]),
                 controller is not None and controller >= PHYSICS_RULE_CONTROLLER)
        fits = f"{'yes' if meets[1] else 'no'} ({fit['p_low']:.2f}, {fit['p_high']:.2f})" if fit else "-"
        lines.append(f"| {PHYSICS_PROBES.get(dynamics, dynamics)} | {seeds_text(runs)} | {reached} of {len(runs)} "
                     f"| {max(best):.2f} | {fits} | {'-' if controller is None else f'{controller:.2f}'} "
                     f"| {'yes' if all(meets) else 'no'} |")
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
    """Appendix B: the course notebook's random agent on each dynamics, and how well the public ten fit it."""
    lines = ["| random play | episodes | mean | median | 90th percentile | max | P(ten as low as the public) "
             f"| P(ten as high) | fits (both at least {FIT_LEVEL:g}) |", "|---" * 9 + "|"]
    for dynamics in (d for d in reacher_env.DYNAMICS if f"random_play/{d}" in data):  # those random play ran on
        e = data[f"random_play/{dynamics}"]
        s, fit = np.asarray(e["scores"]), e["fit"]["1"]
        lines.append(f"| {dynamics} | {len(s)} | {s.mean():.2f} | {np.median(s):.2f} | {np.percentile(s, 90):.2f} "
                     f"| {s.max():.2f} | {fit['p_low']:.3f} | {fit['p_high']:.3f} | {'yes' if fit['fits'] else 'no'} |")
    pub = np.asarray(PUBLIC_RANDOM)
    lines.append(f"| ten public notebooks (Unity) | {len(pub)} | {pub.mean():.2f} | {np.median(pub):.2f} "
                 f"| {np.percentile(pub, 90):.2f} | {pub.max():.2f} | | | |")
    return "\n".join(lines)


def _threads(count: int) -> str:
    """A results entry's torch ``threads``, as a sentence says them: "1 thread", "2 threads"."""
    return f"{count} thread" + ("s" if count != 1 else "")


def cpu_name(cpu: str) -> str:
    """A results entry's ``cpu``, short: "AMD EPYC", "Intel Xeon" (marks, "Processor" and the clock dropped)."""
    cpu = cpu.split(" @ ")[0]
    for mark in ("(R)", "(TM)", " Processor"):
        cpu = cpu.replace(mark, "")
    return " ".join(cpu.split())


def machines_text(entries: list[dict]) -> str:
    """Where a row's runs ran: one CPU's name, or each CPU with its count of runs (minutes differ by CPU)."""
    counts = Counter(cpu_name(e["cpu"]) for e in entries)
    if len(counts) == 1:
        return next(iter(counts))
    return ", ".join(f"{cpu} ({n})" for cpu, n in sorted(counts.items()))


def sweep_table(data: dict, rows: list[Row]) -> str:
    """A summary row per configuration, from the runs recorded so far, under the sweep header."""
    lines = ["| configuration | seeds (budget) | solved | median episodes | worst episodes | median minutes "
             "| greedy eval | machine |", "|---|---|---|---|---|---|---|---|"]
    for name, keys in ((r.name, r.keys) for r in rows):
        entries = recorded(data, keys)
        if not entries:
            lines.append(f"| {name} | none recorded yet | - | - | - | - | - | - |")
            continue
        s = summarise(entries)
        row = summary_row(name, s)
        budgets = sorted({e["budget"] for e in entries})
        budget = f"{budgets[0]}" if len(budgets) == 1 else f"{budgets[0]}-{budgets[-1]}"
        lines.append(row.replace(" | ", f" | {seeds_text(entries)} ({budget}) | ", 1) + f" {machines_text(entries)} |")
    return "\n".join(lines)


def per_seed_table(data: dict, row: Row) -> str:
    """One line per run of a configuration: solved at, minutes, best trailing mean, greedy evaluation."""
    lines = ["| seed | `results.json` key | solved at episode | minutes to solve | best trailing-100 mean "
             "| greedy eval (100 episodes) | machine |", "|---|---|---|---|---|---|---|"]
    entries = sorted(recorded(data, row.keys), key=lambda e: e["seed"])
    for e in entries:
        solved = e["solved_episode"] if e["solved_episode"] is not None else f"not in {e['episodes_run']}"
        minutes = f"{e['solved_minutes']:.1f}" if e["solved_minutes"] is not None else "-"
        lines.append(f"| {e['seed']} | `{e['key']}` | {solved} | {minutes} | {e['best_mean100']:.2f} "
                     f"| {e['eval_mean']:.2f} | {cpu_name(e['cpu'])} |")
    return "\n".join(lines)


def paired_table(data: dict, columns: list[Row]) -> str:
    """One row per seed of the first column's runs, one column per configuration: its solving episode or best mean."""
    runs = [{e["seed"]: e for e in recorded(data, c.keys)} for c in columns]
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


def reproduce_summary_table(data: dict) -> str:
    """Appendix C: each reproduction's trailing-100 means at 100, 200 and 264, seed by seed."""
    at = tuple(rr.ORIGINAL_CURVE)
    lines = ["| run | seeds | " + " | ".join(f"mean at {a}" for a in at) + " | solved |", "|---" * (len(at) + 3) + "|"]
    names = {rr.TEMPLATE_TEXT.name: "text's reading (every 5 steps, sigma 0.1)",
             rr.TEMPLATE_UNITY.name: "the same, Unity's dynamics",
             rr.TEMPLATE_TABLE.name: "table's reading (every 4 steps, sigma 0.01)",
             rr.STILL_LONG.name: "text's reading, a still goal",
             rr.REPORT_PRESET.name: "`report` preset (bugs fixed)"}
    for row in [*rr.REPRODUCE, rr.STILL_LONG, rr.REPORT_PRESET]:
        runs = sorted(recorded(data, row.keys), key=lambda e: e["seed"])
        trailing = [trailing_means(e["scores"]) for e in runs]
        means = [", ".join(_mean_at(t, a) for t in trailing) for a in at]
        solved = _solved(runs)
        lines.append(f"| {names[row.name]} | {seeds_text(runs)} | {' | '.join(means)} | {solved} of {len(runs)} |")
    original = " | ".join(f"{rr.ORIGINAL_CURVE[a]:.2f}" for a in at)
    return "\n".join([*lines, f"| the original report, Unity arm | one run | {original} | at 264 |"])



SCHEDULES = [Row(rr.DEFAULT_1ARM.name, list(dict.fromkeys(rr.DEFAULT_1ARM.keys + rr.CHOICE_CONTROL.keys))),
             Row(rr.CHOICE_CHEAPER.name, list(dict.fromkeys(rr.U5B256_1ARM.keys + rr.CHOICE_CHEAPER.keys))),
             rr.EVAL_CHEAPER_1ARM]
"""The appendix's schedule table: every seed the default's schedule and the cheaper one ran, and the cheaper
one's evaluation before those seeds were tuning seeds."""


def tables(data: dict) -> dict[str, str]:
    """Every table by name."""
    return {
        "config": agent.DDPGConfig().to_markdown(),
        "algorithm": algorithm_text(),
        "headline": aggregate_table(data, [rr.EVAL_1ARM, rr.EVAL_20ARM, rr.DEFAULT_1ARM, rr.FINAL_20ARM]),
        "transfer": transfer_table(data),
        "seeds_eval_1arm": per_seed_table(data, rr.EVAL_1ARM),
        "seeds_eval_20arm": per_seed_table(data, rr.EVAL_20ARM),
        "seeds_1arm": per_seed_table(data, rr.DEFAULT_1ARM),
        "seeds_20arm": per_seed_table(data, rr.FINAL_20ARM),
        "choice": choice_table(data),
        "schedules": paired_table(data, SCHEDULES),
        # Five seeds in each one-arm row, six in each twenty-arm row.
        "ablation": sweep_table(data, [rr.DEFAULT_1ARM.seeds(*range(5)), *rr.ABLATIONS, rr.FINAL_20ARM,
                                       *rr.ABLATIONS_20ARM]),
        "physics": unity_env.differences_table(),
        "random_play": random_play_table(data),
        "physics_rule": physics_rule_table(data),
        "reproduce_summary": reproduce_summary_table(data),
        "course_recipes": course_table(data),
        "facade_recipes": facade_table(data),
    }


def choice_table(data: dict) -> str:
    """Appendix A: the schedule's candidates on their tuning seeds, with the rule's conditions and figures."""
    lines = [f"| configuration | seeds run | solved (the rule: {rr.CHOICE_SOLVED_SHARE:.0%} of at least "
             f"{rr.CHOICE_MIN_SEEDS} seeds in {rr.CHOICE_BUDGET} episodes) | median episodes (95% CI) | IQM (95% CI) "
             f"| {rr.CHOICE_PERCENTILE}th-percentile minutes (the rule: the smallest; unsolved at its budget's) "
             "| seconds an episode | machine | meets the rule |",
             "|---" * 9 + "|"]
    for c in rr.choice(data, rr.CHOICES):
        runs = c["runs"]
        if not runs:
            continue
        a = aggregates(runs)
        verdict = "chosen" if c["chosen"] else "yes" if c["eligible"] else (
            f"no: fewer than {rr.CHOICE_MIN_SEEDS} seeds" if len(runs) < rr.CHOICE_MIN_SEEDS
            else f"no: under {rr.CHOICE_SOLVED_SHARE:.0%} solved")
        lines.append(f"| {c['row'].name} | {seeds_text(runs)} | {a['solved']}/{a['runs']} "
                     f"| {fmt(a['median'])} ({interval_text(a['median_ci'])}) | {fmt(a['iqm'])} "
                     f"({interval_text(a['iqm_ci'])}) | {c['minutes']:.1f} | {seconds_an_episode(runs):.2f} "
                     f"| {machines_text(runs)} | {verdict} |")
    return "\n".join(lines)


def control_standing(cands: list[dict[str, Any]]) -> str:
    """Where the rule leaves the control on all its seeds, as section 2 says it.

    Args:
        cands: :func:`report_rows.choice`'s candidates, ``rr.CHOICE_CONTROL`` among them.

    Raises:
        ValueError: where the rule now picks another candidate: the Report's account of the choice is then wrong.
    """
    control = next(c for c in cands if c["row"] is rr.CHOICE_CONTROL)
    other = [c["row"].name for c in cands if c["chosen"] and c is not control]
    if other:
        raise ValueError(f"the rule now picks {other[0]!r}, not the control; the Report says it chose the control")
    if control["chosen"]:
        return "A rule stated before the runs chose it, and still does on all its seeds (appendix A)."
    return (f"A rule stated before the runs chose it; on all {len(rr.CHOICE_SEEDS)} seeds no candidate meets "
            "the rule (appendix A).")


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
        by_cpu = _group(runs, lambda e: cpu_name(e["cpu"]))
        several = len(by_cpu) > 1
        seconds = "; ".join(f"{seconds_an_episode(r):.2f}" for r in by_cpu.values())
        minutes = "; ".join(fmt(summarise(r)["median_minutes"], 1) for r in by_cpu.values())
        cpus = "; ".join(f"{cpu} ({len(r)} runs)" if several else cpu for cpu, r in by_cpu.items())
        lines.append(f"| {row.name} | {seeds_text(runs)} ({s['budget']}) | {a['solved']}/{a['runs']} "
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


def _group(runs: list[dict], key: Callable[[dict], str]) -> dict[str, list[dict]]:
    """``runs`` grouped by ``key``, in the order each group first appears in ``runs``."""
    groups: dict[str, list[dict]] = {}
    for e in runs:
        groups.setdefault(key(e), []).append(e)
    return groups


TEMPLATE_STYLE = "ddpg config (baseline: the course template's style)"
"""``speed.py learner``'s row of the course template's style of update."""


def row_figures(tag: str, runs: list[dict]) -> dict[str, str]:
    """A row's aggregate figures, each named ``<tag>_<figure>``: what a sentence about its runs quotes.

    ``iqm`` and ``median`` read "> budget" where unsolved runs reach the middle (see :func:`records.fmt`).
    """
    a, s = aggregates(runs), summarise(runs)
    cpus = sorted({cpu_name(e["cpu"]) for e in runs})
    cores = sorted({f"{e['cores']} cores" for e in runs})
    never, cut_off = unsolved_kinds(runs)
    return {f"{tag}_{name}": value for name, value in dict(
        runs=str(a["runs"]), seeds=seeds_text(runs), solved=str(a["solved"]), budget=str(s["budget"]),
        never_learnt=str(never), cut_off=str(cut_off),
        median=fmt(a["median"]), median_ci=interval_text(a["median_ci"]), iqm=fmt(a["iqm"]),
        iqm_ci=interval_text(a["iqm_ci"]), worst=fmt(a["worst"]), seconds=f"{seconds_an_episode(runs):.2f}",
        median_minutes=fmt(s["median_minutes"], 1), machine=", ".join(cpus), cores=", ".join(cores)).items()}


def paragraph_figures(data: dict) -> dict[str, str]:
    """The figures of the headline, of section 2's schedule and of appendix A's paragraph on an update's cost."""
    made: dict[str, str] = {}
    c, cheap = agent.DDPGConfig(), agent.DDPGConfig(**rr.SCHEDULE_5X256)
    made.update(cfg_updates=str(c.learn_updates), cfg_batch=str(c.batch_size), cfg_every=str(c.learn_every),
                cheap_updates=str(cheap.learn_updates), cheap_batch=str(cheap.batch_size),
                tuning_seeds=seeds_text([{"seed": seed} for seed in rr.TUNING_SEEDS]))
    for tag, row in (("eval_1arm", rr.EVAL_1ARM), ("eval_20arm", rr.EVAL_20ARM), ("before_1arm", rr.EVAL_CHEAPER_1ARM),
                     ("cheap04", rr.U5B256_1ARM)):
        made.update(row_figures(tag, _runs(data, row)))
    control = recorded(data, rr.CHOICE_CONTROL.keys)
    before = {e["seed"]: e for e in _runs(data, rr.EVAL_CHEAPER_1ARM)}
    # The control's seeds that the cheaper schedule's evaluation left unsolved, and those of them it solved.
    hard = [e for e in control if before[e["seed"]]["solved_episode"] is None]
    made.update(row_figures("choice_control", control), never_learnt_below=f"{NEVER_LEARNT_BELOW:g}",
                choice_control_hard=str(len(hard)),
                choice_control_rescued_count=str(sum(e["solved_episode"] is not None for e in hard)),
                choice_rule_said=control_standing(rr.choice(data, rr.CHOICES)))
    # The schedule's cost: the budget benchmark timed both schedules side by side in one process.
    budget = {r["variant"]: r for r in data["budget/1arm"]["rows"]}
    now, cheaper = budget["the default"], budget["5 updates of batch 256 every 10 steps"]
    made.update(schedule_ratio=f"{now['seconds'] / cheaper['seconds']:.2f}",
                budget_default_seconds=f"{now['seconds']:.2f}", budget_cheap_seconds=f"{cheaper['seconds']:.2f}")
    # An update's cost (the learner benchmark).
    e = data[SPEED_KEY]
    ms = {r["what"].removeprefix("ms an update, "): r for r in e["rows"]}
    default = ms["default config (baseline: the baseline checkout)"]
    floor = ms["default config (baseline: its matrix products alone, a floor)"]
    made.update(speed_commit=e["commit"][:7], speed_baseline=e["baseline"][:7], speed_machine=cpu_name(e["cpu"]),
                speed_ratio=f"{default['ratio']:.2f}", speed_ours=f"{default['ours']:.2f}",
                speed_before=f"{default['baseline']:.2f}",
                speed_ddpg_ratio=f"{ms['ddpg config (baseline: the baseline checkout)']['ratio']:.2f}",
                speed_template_ratio=f"{ms[TEMPLATE_STYLE]['ratio']:.2f}",
                speed_floor=f"{floor['baseline']:.2f}", speed_over_floor=f"{floor['ours'] / floor['baseline']:.2f}",
                speed_episode_1thread=f"{e['episode_seconds']['1']:.2f}",
                speed_episode_2threads=f"{e['episode_seconds']['2']:.2f}",
                **{f"speed_part_{k.split()[0]}": f"{v / 1e3:.2f}" for k, v in e["update_parts_us"].items()})
    levers = {r["what"].removeprefix("lever: ").split(" (")[0]: r for r in e["rows"] if r["what"].startswith("lever: ")}
    made.update({f"speed_lever_{LEVER_FIGURES[k]}": f"{r['ratio']:.2f}" for k, r in levers.items()})
    return made


SPEED_KEY = "speed/learner_phases_1thread"
"""The learner benchmark's record that appendix A quotes."""
LEVER_FIGURES = {"batched critics": "critics", "the actor's backward alone": "actor", "one foreach Polyak": "polyak",
                 "fused Adam": "adam", "all": "all"}
"""Each of ``speed.LEVERS`` (and ``all``) by the name of its figure, ``speed_lever_<name>``: the update's time
without it over its time with it."""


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


PLOTS = {"seeds.png": ([rr.EVAL_1ARM, rr.DEFAULT_1ARM, rr.EVAL_CHEAPER_1ARM],
                       "One arm: the default on evaluation and tuning seeds, and 5 updates of batch 256"),
         "seeds_20arm.png": ([rr.EVAL_20ARM, rr.FINAL_20ARM, rr.SCHEDULE_20ARM],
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
    R = reacher_env
    made = {name: f"{value:g}" if isinstance(value, float) else str(value)
            for name, (value, _) in OUTSIDE_FIGURES.items()}
    # Section 1: the task, from reacher_env's and training's constants.
    made.update(obs_size=str(R.OBS_SIZE), action_size=str(R.ACTION_SIZE), torque=f"{R.TORQUE_SCALE:g}",
                reward_per_tick=f"{R.REWARD_PER_TICK:g}", ticks=str(R.TICKS_PER_STEP),
                max_step_reward=f"{R.MAX_STEP_REWARD:g}", max_episode_reward=f"{R.MAX_EPISODE_REWARD:g}",
                episode_steps=str(R.MAX_EPISODE_STEPS), solved_window=str(training.SOLVED_WINDOW),
                solved_score=f"{training.SOLVED_SCORE:g}")
    # The notebook's run: its baselines, its training and its weights.
    nb = data["notebook"]
    best = max(nb["selection"], key=lambda pair: pair[1])
    made.update(nb_baseline_episodes=str(nb["baseline_episodes"]), nb_random=f"{nb['random_mean']:.2f}",
                nb_controller=f"{nb['controller_mean']:.2f}", nb_seed=str(nb["seed"]),
                nb_solved=str(nb["solved_episode"]), nb_minutes=f"{nb['solved_minutes']:.2f}",
                nb_cpu=cpu_name(nb["cpu"]), nb_threads=_threads(nb["threads"]),
                nb_checkpoint=str(nb["checkpoint_episode"]), nb_selection=f"{best[1]:.2f}",
                nb_eval=f"{nb['eval_mean']:.2f}", nb_eval_std=f"{nb['eval_std']:.2f}",
                nb_eval_episodes=str(nb["eval_episodes"]),
                nb_select_every=str(nb["selection"][1][0] - nb["selection"][0][0]))
    # Where the notebook's run falls among the evaluation seeds, and its seed with another thread count.
    runs = _runs(data, rr.EVAL_1ARM)
    made["nb_eval_sooner"] = str(sum(e["solved_episode"] is not None and e["solved_episode"] < nb["solved_episode"]
                                     for e in runs))
    other = [e for e in _runs(data, rr.DEFAULT_1ARM)
             if e["seed"] == nb["seed"] and e["threads"] != nb["threads"]]
    if other:
        made.update(nb_other_threads=_threads(other[0]["threads"]), nb_other_solved=str(other[0]["solved_episode"]))
    # How the evaluation seeds compare with the published results.
    one, twenty = summarise(runs), summarise(_runs(data, rr.EVAL_20ARM))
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
    # Section 5: the course's recipes.
    bench = COURSE_RECIPES["benchmark"]
    made.update(bench_arms=str(bench.arms), bench_updates=str(bench.fields["learn_updates"]),
                bench_every=str(bench.fields["learn_every"]), bench_clip=f"{bench.fields['critic_grad_clip']:g}",
                page_at50=BENCHMARK_PAGE["at"][50], page_at75=BENCHMARK_PAGE["at"][75])
    both, won = criterion_b(data)
    made.update(criterion_b_seeds=str(len(both)), criterion_b_won=str(len(won)),
                criterion_b_window=f"{CRITERION_B[0]}-{CRITERION_B[1]}",
                per_arm_updates=str(COURSE_RECIPES["benchmark_per_arm"].fields["learn_updates"]),
                transfer_bar=f"{TRANSFER_BAR:g}", controller_bar=f"{PHYSICS_RULE_CONTROLLER:g}",
                facade_seeds=str(FACADE_SEEDS), default_verdict=default_verdict(data),
                physx_transfer=f"{data['transfer/physx']['mean']:.2f}",
                physx_controller=f"{controller_mean(data, 'physx'):.2f}")
    at50 = {v: [e["scores"][49] for runs in facade_runs(data, v).values() for e in runs if len(e["scores"]) >= 50]
            for v in FACADE_RECIPES}
    near = [FACADE_RECIPES[v] for v, scores in at50.items() if scores and max(scores) >= PAGE_NEAR_AT50]
    made.update(facade_best_at50=f"{max(max(s) for s in at50.values() if s):.2f}",
                facade_match=f"The {' and '.join(near)} reading comes near the page" if near
                else "Neither reading matches the page")
    per_arm = facade_runs(data)
    for dyn in ("damped", "physx"):
        done = [e for e in per_arm.get(dyn, []) if window_mean(e) is not None]
        made[f"facade_{dyn}_means"] = ", ".join(f"{window_mean(e):.2f}" for e in done) or "-"
        made[f"facade_{dyn}_seeds"] = seeds_text(done) if done else "-"
    for row in rr.course_rows(data):
        course_runs = load_entries(data, row.keys)
        name = f"{row.keys[0].split('/')[1]}_{row.dynamics}"
        made[f"{name}_seeds"] = str(len(course_runs))
        made[f"{name}_solved"] = str(_solved(course_runs))
        made[f"{name}_budget"] = str(max(e["budget"] for e in course_runs))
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

