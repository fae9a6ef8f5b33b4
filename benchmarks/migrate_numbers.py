"""One-off: give every run recorded before ``numbers`` existed its value, ``"port"``; then this script goes.

Every run until ``reproduce_report.py --numbers`` saw the port's observation, so the field's value is known.
Archived runs (``archive``) keep the fields they were recorded with.

    python benchmarks/migrate_numbers.py
"""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import results  # noqa: E402

path = os.path.join(results.ROOT, "results.json")
with open(path) as f:
    data = json.load(f)
runs = [e for k, e in data.items() if k != "archive" and e.get("kind") == "run" and "numbers" not in e]
for entry in runs:
    entry["numbers"] = "port"
problems = {k: p for k, e in data.items() if k != "archive" and (p := results.kind_problems(e))}
if problems:
    sys.exit(f"still not of their kind: {problems}")
text = json.dumps(data, indent=1, sort_keys=True) + "\n"
results.atomic_write(path, lambda f: f.write(text.encode()))
print(f"{len(runs)} runs given numbers='port'")
