"""Are two runs' artefacts the same, times and machine aside? ``python scripts/compare_runs.py BEFORE AFTER``.

For a change that must not change behaviour (a refactor, a fast path): run ``make run`` and
``make studies`` in a fresh clone before and after, then compare the two ``results/`` folders.
Every table (``.parquet``, ``.csv``) and record (``.json``) of BEFORE must be in AFTER with the
same rows and the same values, bit for bit, once the columns and keys that measure time or name
the machine are set aside (:data:`TIMING`). Prints one line per file; exit 1 where any differs.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

#: Columns and keys that measure time or name the machine: they differ between any two runs.
TIMING = {
    "build_time", "solve_time", "wall_time", "wall_time_min", "wall_time_max", "reported_wall_time",
    "wall_time_s", "real_time_factor", "host", "cpu", "seconds", "elapsed_s", "started", "finished",
}  # fmt: skip

#: Parts of a column name that make it a measure of time (a sweep summary's ``median_real_time_factor``).
TIMED = ("wall_time", "real_time_factor", "_seconds", "time_us")


def timed(name: str) -> bool:
    """Whether a column or key measures time or names the machine."""
    return name in TIMING or any(part in name for part in TIMED)


#: Files that describe the run rather than its results (the machine, the times, the journal's order).
SKIPPED = {"environment.json", "summary.md"}


def frame(path: Path) -> pd.DataFrame:
    """The table at ``path``, timing columns dropped, rows in a canonical order."""
    table = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    table = table.drop(columns=[c for c in table.columns if timed(c)])
    keys = table.astype(str)
    return table.iloc[keys.sort_values(list(keys.columns)).index].reset_index(drop=True)


def record(path: Path) -> object:
    """The JSON at ``path``, timing keys dropped at every depth."""

    def strip(value: object) -> object:
        if isinstance(value, dict):
            return {k: strip(v) for k, v in value.items() if not timed(k)}
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    return strip(json.loads(path.read_text(encoding="utf-8")))


def compare(before: Path, after: Path) -> str | None:
    """None where the two files hold the same results, else what differs."""
    if not after.exists():
        return "missing after"
    if before.suffix == ".json":
        return None if record(before) == record(after) else "records differ"
    old, new = frame(before), frame(after)
    if old.shape != new.shape or list(old.columns) != list(new.columns):
        return f"shape {old.shape} -> {new.shape}, columns {sorted(set(old.columns) ^ set(new.columns))}"
    differing = [c for c in old.columns if not old[c].astype(str).equals(new[c].astype(str))]
    return f"{len(differing)} columns differ: {differing[:8]}" if differing else None


def main(argv: list[str]) -> int:
    if len(argv) != 2 or not all(Path(a).is_dir() for a in argv):
        print("usage: compare_runs.py BEFORE_DIR AFTER_DIR", file=sys.stderr)
        return 2
    before, after = (Path(a) for a in argv)
    files = sorted(p for p in before.rglob("*") if p.suffix in {".parquet", ".csv", ".json"} and p.name not in SKIPPED)
    differences = 0
    for path in files:
        found = compare(path, after / path.relative_to(before))
        differences += found is not None
        print(f"{'DIFFERS' if found else 'same   '} {path.relative_to(before)}{': ' + found if found else ''}")
    print(f"{len(files) - differences} of {len(files)} files hold the same results")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
