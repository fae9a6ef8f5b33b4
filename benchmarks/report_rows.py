"""The configurations Report.md compares: each a :class:`Row` naming its runs' keys and the config they trained.

``tests/test_product.py`` checks each row's runs against the config the row names, field by field as each run
recorded it, so a row cannot quote runs of another config. ``report_tables.py`` turns the rows into tables.
Beside the rows: the course's recipes' rows, found in the results by their keys (:func:`course_rows`), and
the rule that chose the default's schedule among its candidates (:func:`choice`).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from course import COURSE_RECIPES, VARIANTS, run_key
from records import minutes_to_solve, recorded, run_keys

import agent
import reacher_env


def of_seeds(keys: list[str], seeds: Iterable[int]) -> list[str]:
    """The keys (``.../seed<N>``) of ``keys`` whose seed is one of ``seeds``."""
    wanted = set(seeds)
    return [k for k in keys if int(k.rsplit("/seed", 1)[1]) in wanted]


@dataclass
class Row:
    """A configuration the report compares: its runs, and the config they trained with."""

    name: str
    """The row's name in the report."""
    keys: list[str]
    """The results keys of its runs, one a seed."""
    arms: int = 1
    """Arms each run trained."""
    preset: str = "default"
    """The ``DDPGConfig.for_arms`` preset of the config ..."""
    fields: dict[str, Any] = field(default_factory=dict)
    """... and the fields set over it: a run's config is ``DDPGConfig.for_arms(arms, preset, seed=..., **fields)``."""
    dynamics: str = "damped"
    """The env's ``dynamics`` (``reacher_env.DYNAMICS``) its runs trained on."""
    probe: dict[str, Any] = field(default_factory=dict)
    """The settings of ``reproduce_report``'s probes its runs changed (``hand_obs``, ``goal_size``, ``goal_speed``)."""
    note: str = ""
    """How its runs came about, where that is not plain from the keys (a probe cut short, runs under another key)."""
    achieved_at: str = "circle"
    """Where its runs' relabelled goals near the hand went (``relabel.relabel_goals``)."""
    removed: dict[str, Any] = field(default_factory=dict)
    """Fields its runs set that the code no longer has (a candidate not chosen), with the values they held."""

    def config(self, seed: int) -> dict[str, Any]:
        """The config the row's run on ``seed`` trained with, as results.json holds it (tuples as lists)."""
        cfg = agent.DDPGConfig.for_arms(self.arms, self.preset, seed=seed, **self.fields)
        return {**json.loads(json.dumps(dataclasses.asdict(cfg))), **self.removed}

    def seeds(self, *seeds: int) -> Row:
        """This row with the runs of ``seeds`` only."""
        return dataclasses.replace(self, keys=of_seeds(self.keys, seeds))


SCHEDULE_5X256 = dict(learn_updates=5, batch_size=256)
"""5 updates of batch 256 every 10 steps: the cheaper schedule, which the choice set against the default."""
TD3_OFF = dict(twin_critics=False, target_noise=0.0, policy_delay=1)

# One arm. The default's schedule (15 updates of batch 128 every 10 steps): the twin-critic probe on seeds 0-13,
# then the choice's control on seeds 100-119, which chose it back over the cheaper schedule below.
DEFAULT_1ARM = Row("default, one arm, tuning seeds",
                   run_keys("tuning", 1, "_twin", [*range(14), 100, 101, 102, 103, 107]),
                   note="the twin-critic probe: seeds 10, 2, 1, 9, 0 and 3-7 in that order, then 8 and 11-13; "
                        "then the choice's control: 100, then 103, 107, 101 and 102")
U5B256_1ARM = Row("5 updates of batch 256 every 10 steps (the cheaper schedule)",
                  run_keys("tuning", 1, "_u5b256", list(range(5))), fields=SCHEDULE_5X256,
                  note="chosen over the default's schedule on seeds 0-4; the choice chose back")
SMALL_1ARM = Row("one arm, 5 updates of batch 256, networks of 128/64", run_keys("tuning", 1, "_u5b256_n128x64", [0]),
                 fields=dict(SCHEDULE_5X256, actor_units=(128, 64), critic_units=(128, 64)),
                 note="a cheaper candidate; it failed its first seed, so it stopped there")
SCHEDULE_20ARM = Row("twenty arms, 5 updates of batch 256 every 10 steps", run_keys("tuning", 20, "_u5b256", [0, 1]),
                     arms=20, fields=SCHEDULE_5X256,
                     note="seed 0 failed, so seed 1 was stopped by hand (flagged) and the probe ended")
ONE_CRITIC_1ARM = Row("the default without twin critics",
                      run_keys("sweep", 1, "", [0, 1, 3, 5, 6, 7, 8, 9, 10, 11, 12, 13])
                      + run_keys("tuning", 1, "_relabel0.8_achieved0.5", [2, 4]),
                      fields=dict(twin_critics=False),
                      note="seeds 2 and 4 ran first, as a probe under another key")
# The default with its additions taken away, one or more at a time, on seeds 0-4.
ABLATIONS = [
    ONE_CRITIC_1ARM.seeds(*range(5)),
    Row("without goals near the hand (`relabel_achieved` 0)", run_keys("tuning", 1, "_twin_achieved0", list(range(5))),
        fields=dict(relabel_achieved=0.0)),
    Row("without either", run_keys("tuning", 1, "_achieved0", list(range(5))),
        fields=dict(twin_critics=False, relabel_achieved=0.0)),
    Row("without relabelling (`relabel_share` 0)", run_keys("tuning", 1, "_twin_relabel0", list(range(5))),
        fields=dict(relabel_share=0.0, relabel_achieved=0.0)),
    Row("without any addition (the `ddpg` preset)", run_keys("tuning", 1, "_ddpg", list(range(5))), preset="ddpg"),
]
# Twenty arms: the default (TD3's three tricks, 15 updates of batch 128 every 10 steps).
FINAL_20ARM = Row("default, twenty arms, tuning seeds", run_keys("tuning", 20, "_td3", list(range(6))), arms=20,
                  note="it ran first as a probe, its settings given by --set")
ABLATIONS_20ARM = [Row("twenty arms without TD3's tricks", run_keys("tuning", 20, "_learn10x15", list(range(6))),
                       arms=20, fields=TD3_OFF)]
TD3_1ARM = Row("one arm with TD3's three tricks", run_keys("tuning", 1, "_td3", [0, 1, 2, 3, 4, 9]),
               fields=dict(target_noise=0.2, policy_delay=2))
# The frozen default, run once on seeds that chose nothing: the headline's runs.
TUNING_SEEDS = (*range(14), *range(100, 120))
"""The seeds every config was chosen on: 0-13, then 100-119 (the evaluation seeds before the choice)."""
EVAL_SEEDS = {1: range(200, 220), 20: range(200, 210)}
"""The evaluation seeds, by arms: run once with the frozen default after the choice (a new default reruns them)."""
EVAL_1ARM = Row("default, one arm, evaluation seeds", run_keys("eval", 1, "", list(EVAL_SEEDS[1])))
EVAL_20ARM = Row("default, twenty arms, evaluation seeds", run_keys("eval", 20, "", list(EVAL_SEEDS[20])), arms=20)
EVAL_CHEAPER_1ARM = Row("the cheaper schedule, evaluated before", run_keys("eval", 1, "", list(range(100, 120))),
                       fields=SCHEDULE_5X256,
                       note="the default then, frozen and run once on these seeds before they were tuning seeds, "
                            "on the update with flat weight vectors (Intel Xeon)")
EVAL_SEEDS100_20ARM = Row("default, twenty arms, evaluated before", run_keys("eval", 20, "", list(range(100, 110))),
                        arms=20, note="frozen and run once on these seeds before they were tuning seeds (Intel Xeon)")
# Issue 36's choice: candidates on tuning seeds 100-119 (the evaluation seeds before, now seen), by the rule below,
# stated before their runs (commit aee424d). A candidate's row lists every seed; the runs so far count.
CHOICE_SEEDS = range(100, 120)
"""The tuning seeds issue 36's candidates run on, in this order."""
CHOICE_SOLVED_SHARE = 0.95
"""The rule's condition: at least this share of a candidate's seeds solved within the budget ..."""
CHOICE_PERCENTILE = 90
"""... and, among those that meet it, the smallest this percentile of minutes to solve (unsolved: the budget's)."""
CHOICE_MIN_SEEDS = 5
"""A candidate is judged on at least this many seeds ..."""
CHOICE_BUDGET = 200
"""... each given this many episodes."""
CHOICE_CHEAPER = Row("the cheaper schedule: 5 updates of batch 256",
                         run_keys("tuning", 1, "_u5b256", list(CHOICE_SEEDS)), fields=SCHEDULE_5X256,
                         note="extends its tuning row (seeds 0-4); on the update without flat vectors")
CHOICE_CONTROL = Row("15 updates of batch 128 every 10 steps (the control, now the default)",
                     run_keys("tuning", 1, "_twin", list(CHOICE_SEEDS)),
                     note="extends the default's tuning row (seeds 0-13) to seeds 100-119")
CHOICE_AT_HAND = Row("the cheaper schedule, relabelled goals at the hand",
                     run_keys("tuning", 1, "_at_hand", list(CHOICE_SEEDS)), fields=SCHEDULE_5X256, achieved_at="hand",
                     note="stopped after its first seed, which it did not solve where the default did")
CHOICE_SATURATION = Row("the cheaper schedule, the saturation penalty",
                        run_keys("tuning", 1, "_saturation", list(CHOICE_SEEDS)),
                        fields=SCHEDULE_5X256, removed=dict(saturation_penalty=1.0, saturation_bound=2.0),
                        note="hardest seeds first: 103 and 107, then 100-102; the penalty, not chosen, has gone")
CHOICES = [EVAL_CHEAPER_1ARM, CHOICE_CHEAPER, CHOICE_CONTROL, CHOICE_AT_HAND, CHOICE_SATURATION]
"""Issue 36's candidates, as far as their runs go (report_tables.choice_table)."""
# Probes of other settings, hardest seeds first; a probe stopped once those failed lists its full runs only.
CHEAPER_UNITY_1ARM = Row("one arm, 5 updates of batch 256, on Unity's dynamics",
                         run_keys("tuning", 1, "_unity", [0, 1]), fields=SCHEDULE_5X256, dynamics="unity")
PROBES = [
    SMALL_1ARM,
    CHEAPER_UNITY_1ARM,
    SCHEDULE_20ARM,
    Row("one arm, 5 updates of batch 128 every 10 steps, learning rates 3e-4, tau 3e-3",
        run_keys("tuning", 1, "_utd0.5_lr3e-4_tau3e-3", [2, 4]),
        fields=dict(twin_critics=False, learn_updates=5, batch_size=128, lr_actor=3e-4, lr_critic=3e-4, tau=3e-3)),
    Row("one arm, networks 128/64, 10 updates of batch 64 every 10 steps",
        run_keys("tuning", 1, "_u128x64_b64_upd10", [1, 4]),
        fields=dict(twin_critics=False, actor_units=(128, 64), critic_units=(128, 64), batch_size=64,
                    learn_updates=10)),
    TD3_1ARM,
    Row("twenty arms without TD3's tricks, 10 updates every 20 steps", run_keys("sweep", 20, "", list(range(5))),
        arms=20, fields=dict(TD3_OFF, learn_every=20, learn_updates=10)),
    Row("twenty arms without TD3's tricks, the critic's learning rate 1e-3 (the paper's)",
        run_keys("tuning", 20, "_lr_critic1e-3", [0, 5]), arms=20, fields=dict(TD3_OFF, lr_critic=1e-3)),
]
REPORT_PRESET = Row("the original report's settings (`report` preset)", run_keys("sweep", 1, "_report", [0, 1, 2]),
                    preset="report")
# Why the report preset stalls: it differs from the `ddpg` preset in its schedule, raw observations, constant
# noise and no warmup; each probe gives it one of the `ddpg` preset's settings, on seed 0, for 100 episodes.
REPORT_PRESET_PROBES = [
    Row("`report` with normalised observations", run_keys("tuning", 1, "_report_normalize_obs", [0]),
        preset="report", fields=dict(normalize_obs=True)),
    Row("`report` learning 15 times every 10 steps", run_keys("tuning", 1, "_report_learn10x15", [0]),
        preset="report", fields=dict(learn_every=10, learn_updates=15)),
    Row("`report` with decaying noise", run_keys("tuning", 1, "_report_sigma_decay", [0]),
        preset="report", fields=dict(ou_sigma_decay=0.98, ou_sigma_min=0.02)),
    Row("`report` with a warmup of 1000", run_keys("tuning", 1, "_report_warmup1000", [0]),
        preset="report", fields=dict(warmup=1000)),
    Row("the `ddpg` preset (all four)", of_seeds(ABLATIONS[-1].keys, [0, 1]), preset="ddpg"),
]
# The original report's DDPG as the course template ran it (benchmarks/reproduce_report.py), two readings of it.
TEMPLATE_SEEDS = (0, 1, 2)
TEMPLATE_TEXT = Row("the template, as the report's text has it (every 5 steps, sigma 0.1)",
                    [run_key("text", seed) for seed in TEMPLATE_SEEDS], preset="report", fields=VARIANTS["text"])
TEMPLATE_UNITY = dataclasses.replace(TEMPLATE_TEXT, name="the same, on the Unity arm's dynamics", dynamics="unity",
                                     keys=[run_key("text", seed, dynamics="unity") for seed in TEMPLATE_SEEDS])
TEMPLATE_TABLE = Row("the template, as the report's table has it (every 4 steps, sigma 0.01)",
                     [run_key("table", seed) for seed in TEMPLATE_SEEDS], preset="report", fields=VARIANTS["table"])
REPRODUCE = [TEMPLATE_TEXT, TEMPLATE_UNITY, TEMPLATE_TABLE]
"""The template's runs to 300 episodes: appendix C's table."""


def _template_probe(name: str, **probe: Any) -> Row:
    """The text's reading with one env setting changed (``reproduce_report``'s probes), on the same seeds."""
    return dataclasses.replace(TEMPLATE_TEXT, name=name, keys=[run_key("text", s, **probe) for s in TEMPLATE_SEEDS],
                               probe=probe)


HAND_PROBE = _template_probe("the original's hand columns, always (0, 1, 0)", hand_obs="segment")
STILL_PROBE = _template_probe("a goal that stands still (speed 0)", goal_speed=0.0)
GOAL_PROBE = _template_probe("twice the goal's diameter (10)", goal_size=10.0)
TEMPLATE_PROBES = [HAND_PROBE, STILL_PROBE, GOAL_PROBE]
"""Why the template stalls: each probe changes one thing of the task (issue 25's candidates)."""
STILL_LONG = dataclasses.replace(STILL_PROBE, keys=STILL_PROBE.keys[:2])
"""The still goal's seeds 0 and 1 ran on to 300 episodes (seed 1 rose late in its first 100): appendix C's table."""
ORIGINAL_CURVE = {100: 3.37, 200: 16.97, 264: 30.07}
"""The original report's printed trailing-100 means on the Unity arm (its one run), by episode."""

# The course's own recipes (benchmarks/reproduce_report.py --variant template / benchmark / ...), on each dynamics.
# The course's own recipes (benchmarks/reproduce_report.py --variant template / benchmark / ...), on each dynamics.
COURSE_VARIANTS = {"benchmark": "benchmark, per-arm noise", "benchmark_template_noise": "benchmark, one draw",
                   "template": "template, one arm"}
"""The course recipes the report shows, by ``reproduce_report`` variant, in its order."""


def seed_keys(data: dict, prefix: str) -> list[str]:
    """The keys ``<prefix>seed<N>`` of ``data``, by seed."""
    return sorted((k for k in data if k.startswith(prefix)), key=lambda k: int(k.rsplit("/seed", 1)[1]))


def course_rows(data: dict) -> list[Row]:
    """One row per course recipe and dynamics with runs recorded (reproduce/<variant>/<dynamics>/seed<N>)."""
    rows = []
    for variant in COURSE_VARIANTS:
        recipe = COURSE_RECIPES[variant]
        for dynamics in reacher_env.DYNAMICS:
            keys = seed_keys(data, f"reproduce/{variant}/{dynamics}/")
            if keys:
                rows.append(Row(f"{COURSE_VARIANTS[variant]} ({dynamics})", keys, arms=recipe.arms,
                                fields=dict(recipe.fields), dynamics=dynamics))
    return rows


ROWS: list[Row] = [EVAL_1ARM, EVAL_20ARM, EVAL_CHEAPER_1ARM, EVAL_SEEDS100_20ARM, *REPRODUCE, *TEMPLATE_PROBES,
                   DEFAULT_1ARM, U5B256_1ARM, SCHEDULE_20ARM, ONE_CRITIC_1ARM, *ABLATIONS, FINAL_20ARM,
                   *ABLATIONS_20ARM, *PROBES, REPORT_PRESET, *REPORT_PRESET_PROBES]
"""Every configuration the report quotes."""


def choice(data: dict, rows: list[Row]) -> list[dict[str, Any]]:
    """The schedule's rule on each candidate's runs so far: solved share, percentile minutes, and which one it picks.

    Among the rows with at least ``CHOICE_MIN_SEEDS`` runs and at least ``CHOICE_SOLVED_SHARE`` of them solved,
    the one with the smallest ``CHOICE_PERCENTILE``-th percentile of :func:`minutes_to_solve` is ``chosen``.
    """
    out = []
    for row in rows:
        runs = recorded(data, row.keys)
        if any(e["budget"] != CHOICE_BUDGET for e in runs):
            raise ValueError(f"{row.name}: the rule compares runs of {CHOICE_BUDGET} episodes, got budgets "
                             f"{sorted({e['budget'] for e in runs})}")
        share = sum(e["solved_episode"] is not None for e in runs) / len(runs) if runs else 0.0
        minutes = float(np.percentile(minutes_to_solve(runs), CHOICE_PERCENTILE)) if runs else math.inf
        out.append(dict(row=row, runs=runs, share=share, minutes=minutes, chosen=False,
                        eligible=len(runs) >= CHOICE_MIN_SEEDS and share >= CHOICE_SOLVED_SHARE))
    eligible = [c for c in out if c["eligible"]]
    if eligible:
        min(eligible, key=lambda c: c["minutes"])["chosen"] = True
    return out
