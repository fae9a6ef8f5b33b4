"""One-off: give every entry of results.json its ``kind`` and that kind's fields (run once, then deleted).

Entries were open records: each writer added keys of its own, so fields that came later are missing from older
entries, and the machine was one line of text that readers parsed. This writes, into each entry, the value its
writer used without recording it, from what the entry holds:

- ``kind``: from the script in the entry's command (``results.KINDS``);
- ``cpu``, ``cores``, ``threads``, ``torch``: parsed from ``machine``, which goes;
- a training run's fields that its writer did not record: the critic, its layer norm and last-layer bound (the
  paper's critic, no layer norm, 3e-3: the only model the code built then, the course template's included),
  ``achieved_at`` (the circle: the only place before ``--achieved-at``), the env's settings (the defaults:
  only ``reproduce_report``'s probes change them), the preset (``--preset``, else the default; none for
  ``reproduce_report``, which builds its config itself), ``overrides`` (none: only ``--set`` gives them), no
  checkpoint where the command kept none, no evaluation where none ran, and None for the fields of other writers
  (a reproduction's, a diagnosis's, the notebook's);
- a config's ``saturation_penalty`` and ``saturation_bound`` (0, off, and 2.0) where they predate it;
- a transfer run's ``map``: the facade's, the one map before ``--map``;
- in the archive, each run's machine fields, and for a run of the agent (it has a config) its critic's settings.

It fails, naming the entry, on one it cannot migrate, and leaves an entry that already has its kind as it is, so
it can run again on a results file that gained entries from code before it:

    python benchmarks/migrate_records.py [--results results.json]
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import re

import results
from agent import atomic_write

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MACHINE_LINE = re.compile(r"(?P<cpu>.+), (?P<cores>\d+) cores, torch (?P<torch>\S+) with (?P<threads>\d+) threads")
WRITERS = {"bench_solve.py": "run", "diagnose.py": "run", "reproduce_report.py": "run", "sweep.py": "harness",
           "unity_policy.py": "transfer", "probe_dynamics.py": "dynamics", "random_play.py": "random_play",
           "score_by_goal.py": "by_goal_speed", "bench_budget.py": "budget", "bench_env.py": "env_speed",
           "bench_sb3.py": "sb3"}
"""Each writer's kind, by its script's name (bench_learner's has two shapes: see :func:`kind_of`)."""
NOTEBOOK_COMMAND = "jupyter nbconvert --to notebook --execute --inplace Continuous_Control.ipynb"
OTHER_WRITERS = {"reproduce": ("variant", "quirks", "mean_at"), "diagnose": ("diagnostics", "diagnostics_fixed"),
                 "notebook": ("select_seed", "baseline_episodes", "random_mean", "controller_mean")}
"""The run fields that one writer records and the others leave None."""
CRITIC = {"critic": "paper", "layer_norm": False, "final_init": 3e-3}
ENV = {"hand_obs": "shoulder", "goal_size": 5.0, "goal_speed": 1.0}
SATURATION = {"saturation_penalty": 0.0, "saturation_bound": 2.0}
EVAL = ("eval_mean", "eval_std", "eval_episodes", "eval_seed", "eval_weights")


class Unmigratable(ValueError):
    """An entry this script cannot derive its kind's fields for."""


def script(entry: dict) -> str:
    """The writer of ``entry``: its command's script name, or "notebook"."""
    command = entry["command"]
    if command == NOTEBOOK_COMMAND:
        return "notebook"
    words = command.split()
    if len(words) < 2 or words[0] != "python":
        raise Unmigratable(f"a command of no known writer: {command!r}")
    return os.path.basename(words[1])


def kind_of(entry: dict) -> str:
    """The kind of an entry written before kinds, from its writer."""
    writer = script(entry)
    if writer == "notebook":
        return "run"
    if writer == "bench_learner.py":  # its entries before the phases' profile timed one batch size
        return "learner_phases" if "profile" in entry else "learner_speed"
    if writer not in WRITERS:
        raise Unmigratable(f"no kind for the writer {writer!r}")
    return WRITERS[writer]


def flag(command: str, name: str) -> str | None:
    """The value after ``name`` in ``command``, or None where it is not given."""
    words = command.split()
    return words[words.index(name) + 1] if name in words else None


def set_once(entry: dict, name: str, value: object) -> None:
    """Give ``entry`` the field ``name`` where it lacks it."""
    if name not in entry:
        entry[name] = value


def machine_fields(entry: dict) -> None:
    """Replace ``entry``'s machine line by its fields; a thread count the entry recorded itself must agree."""
    m = MACHINE_LINE.fullmatch(entry["machine"])
    if m is None:
        raise Unmigratable(f"a machine line of no known form: {entry['machine']!r}")
    fields = {"cpu": m["cpu"], "cores": int(m["cores"]), "threads": int(m["threads"]), "torch": m["torch"]}
    if "threads" in entry and entry["threads"] != fields["threads"]:
        raise Unmigratable(f"it recorded {entry['threads']} threads, its machine line {fields['threads']}")
    del entry["machine"]
    entry.update(fields)


def config_fields(config: dict) -> None:
    """A config of before the saturation penalty: the penalty off, at the bound it came with."""
    present = [name for name in SATURATION if name in config]
    if len(present) == 1:
        raise Unmigratable(f"a config with {present[0]} alone")
    for name, value in SATURATION.items():
        set_once(config, name, value)


def run_fields(key: str, entry: dict) -> None:
    """Write in the fields of a training run that its writer used without recording them."""
    writer = script(entry)
    command = entry["command"]
    own = {"reproduce_report.py": "reproduce", "diagnose.py": "diagnose", "notebook": "notebook"}.get(writer)
    for group, names in OTHER_WRITERS.items():
        missing = [name for name in names if name not in entry]
        if group == own and missing:
            raise Unmigratable(f"a {group} run without {missing}")
        for name in missing:
            entry[name] = None
    for name, value in {**CRITIC, **ENV, "achieved_at": "circle"}.items():
        set_once(entry, name, value)
    if writer == "reproduce_report.py":
        set_once(entry, "preset", None)
    elif writer in ("bench_solve.py", "diagnose.py"):
        set_once(entry, "preset", flag(command, "--preset") or "default")
    if "overrides" not in entry:
        if "--set" in command.split():
            raise Unmigratable("a run with --set that did not record its overrides")
        entry["overrides"] = {}
    if "checkpoint_episode" not in entry or "selection" not in entry:
        if "--checkpoint-dir" in command.split():
            raise Unmigratable("a run that kept checkpoints without recording them")
        set_once(entry, "checkpoint_episode", None)
        set_once(entry, "selection", [])
    evaluated = [name for name in EVAL if name in entry]
    if evaluated and len(evaluated) < len(EVAL):
        raise Unmigratable(f"an evaluation with {evaluated} alone")
    for name in EVAL:
        set_once(entry, name, None)
    config_fields(entry["config"])


def migrate_entry(key: str, entry: dict) -> bool:
    """Give one entry its kind's fields; False where it had them already."""
    if "kind" in entry:
        return False
    kind = kind_of(entry)
    entry["kind"] = kind
    machine_fields(entry)
    if kind == "run":
        run_fields(key, entry)
    elif kind == "transfer":
        if key.startswith("transfer_map/") and "map" not in entry:
            raise Unmigratable("a run of another map that did not record it")
        set_once(entry, "map", "facade")
    elif kind == "budget":
        config_fields(entry["default_config"])
    return True


def migrate_archive(runs: dict) -> int:
    """Give the archive's runs their machine's fields, and a run of the agent its critic's; returns how many changed.

    The runs keep their shapes otherwise: they are earlier sessions' records, some typed in.
    """
    n = 0
    for key, entry in runs.items():
        if "machine" not in entry:
            continue
        try:
            machine_fields(entry)
            if "config" in entry:
                for name, value in CRITIC.items():
                    set_once(entry, name, value)
        except Unmigratable as e:
            raise Unmigratable(f"archive/runs/{key}: {e}") from None
        n += 1
    return n


def migrate(data: dict) -> tuple[int, int]:
    """Migrate a results dict in place; returns the entries and archived runs changed.

    Raises:
        Unmigratable: an entry whose fields cannot be derived, or that ends up not of its kind's fields.
    """
    n = 0
    for key, entry in data.items():
        if key == "archive":
            continue
        try:
            n += migrate_entry(key, entry)
        except (Unmigratable, KeyError) as e:
            raise Unmigratable(f"{key}: {e!r}") from None
        problems = results.kind_problems(entry)
        if problems:
            raise Unmigratable(f"{key}: {'; '.join(problems)}")
    return n, migrate_archive(data["archive"]["runs"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args()
    with open(args.results + ".lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # a run that ends meanwhile writes this file too
        with open(args.results) as f:
            data = json.load(f)
        n, archived = migrate(data)
        text = json.dumps(data, indent=1, sort_keys=True) + "\n"
        atomic_write(args.results, lambda f: f.write(text.encode()))
    print(f"migrated {n} entries and {archived} archived runs of {args.results}")


if __name__ == "__main__":
    main()
