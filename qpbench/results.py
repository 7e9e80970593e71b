"""Results on disk: an append-only journal (``results.jsonl``) and a columnar ``results.parquet``.

The journal makes runs resumable; the parquet file, loadable with :func:`pandas.read_parquet`,
carries the machine and package versions in its schema metadata (key ``qpbench``) and beside
it in ``environment.json``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .environment import describe_environment
from .exceptions import ResultsError

JOURNAL = "results.jsonl"
PARQUET = "results.parquet"
ENVIRONMENT = "environment.json"


class Journal:
    """Append-only record of finished results in ``out_dir/results.jsonl``."""

    def __init__(self, out_dir: str | Path) -> None:
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.out_dir / JOURNAL
        self.rows: list[dict] = self._read()
        self._keys = {(r["problem"], r["solver"], r["profile"]) for r in self.rows}

    def _read(self) -> list[dict]:
        if not self.path.exists():
            return []
        rows, lines = [], self.path.read_text().splitlines()
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                if number != len(lines):
                    raise ResultsError(f"{self.path}: line {number} is not valid JSON") from None
                # A run killed mid-write leaves a partial last line: drop it, it is redone.
                self.path.write_text("".join(json.dumps(row) + "\n" for row in rows))
        return rows

    def has(self, problem: str, solver: str, profile: str) -> bool:
        """Whether that result is already recorded."""
        return (problem, solver, profile) in self._keys

    def append(self, row: dict) -> None:
        """Record one finished result (written and flushed at once)."""
        clean = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
        with self.path.open("a") as stream:
            stream.write(json.dumps(clean) + "\n")
        self.rows.append(clean)
        self._keys.add((row["problem"], row["solver"], row["profile"]))

    def frame(self) -> pd.DataFrame:
        """All recorded results as a DataFrame."""
        return pd.DataFrame(self.rows)


def write_results(frame: pd.DataFrame, out_dir: str | Path) -> Path:
    """Write ``results.parquet`` (environment in its metadata) and ``environment.json``."""
    out_dir = Path(out_dir)
    environment = describe_environment()
    (out_dir / ENVIRONMENT).write_text(json.dumps(environment, indent=2))
    table = pa.Table.from_pandas(frame, preserve_index=False)
    metadata = dict(table.schema.metadata or {})
    metadata[b"qpbench"] = json.dumps(environment).encode()
    path = out_dir / PARQUET
    pq.write_table(table.replace_schema_metadata(metadata), path)
    return path


def load_results(path: str | Path) -> pd.DataFrame:
    """Results of a run directory (or its parquet file); ``frame.attrs["environment"]`` holds the versions."""
    path = Path(path)
    if path.is_dir():
        path = path / PARQUET
    if not path.is_file():
        raise ResultsError(f"{path}: no results file")
    table = pq.read_table(path)
    frame = table.to_pandas()
    raw = (table.schema.metadata or {}).get(b"qpbench")
    frame.attrs["environment"] = json.loads(raw) if raw else {}
    return frame
