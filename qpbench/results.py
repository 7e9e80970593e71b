"""Results on disk: an append-only journal (``results.jsonl``) and a columnar ``results.parquet``.

The journal makes runs resumable; the parquet file, loadable with :func:`pandas.read_parquet`,
carries the machine and package versions in its schema metadata (key ``qpbench``) and beside
it in ``environment.json``.
"""

from __future__ import annotations

import fcntl
import json
import logging
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .cache import write_atomically
from .environment import describe_environment
from .exceptions import ResultsError

log = logging.getLogger(__name__)

JOURNAL = "results.jsonl"
#: What makes two results comparable: a journal row with the same first three and different
#: others is not resumed but reported (:meth:`Journal.has`).
KEY_FIELDS = ("problem", "solver", "profile", "problem_hash", "solver_version", "repeats_asked")
#: Fields of a result that are numbers (or null) on every line of a results journal.
NUMBER_FIELDS = (
    "n", "n_eq", "n_ineq", "iterations", "build_time", "solve_time", "wall_time", "wall_time_min",
    "wall_time_max", "reported_wall_time", "repeats",
)  # fmt: skip
#: The field of a journal line that stores the answer its certificate judged (``x, y, z, z_box``
#: as lists, exactly: JSON's numbers round-trip binary64); :meth:`Journal.frame` leaves it out.
ANSWER = "answer"
LOCK = ".qpbench.lock"
PARQUET = "results.parquet"
ENVIRONMENT = "environment.json"


@contextmanager
def locked(out_dir: str | Path, name: str = LOCK) -> Iterator[Path]:
    """Hold the exclusive lock ``name`` of ``out_dir`` (created if missing) while the block runs
    (a sweep locks its own study's files only: ``.NAME.lock``).

    Raises
    ------
    ResultsError
        If another process holds it (a second ``qpbench run`` on the same directory).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / name, "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ResultsError(
                f"{out_dir}: another qpbench run is writing there; wait for it to end or choose another --out"
            ) from None
        for stale in out_dir.glob(".results.*"):  # left by a process killed while it rewrote a file
            stale.unlink(missing_ok=True)
        try:
            yield out_dir
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class Journal:
    """Append-only record of finished results in ``out_dir/results.jsonl``.

    ``filename``, ``key_fields`` and ``numbers`` serve other records (a sweep's episodes): the
    first three key fields name a record, the others must match for it to be resumed; the
    ``numbers`` fields of every line are numbers >= 0 or null. A line that repeats an earlier
    line's record is dropped (with a warning): each record counts once. ``read_only`` (a report)
    reads and never writes: a partial last line is left out, not repaired.
    """

    def __init__(
        self,
        out_dir: str | Path,
        filename: str = JOURNAL,
        key_fields: tuple[str, ...] = KEY_FIELDS,
        numbers: tuple[str, ...] = NUMBER_FIELDS,
        read_only: bool = False,
    ) -> None:
        self.out_dir = Path(out_dir)
        if not read_only:
            self.out_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.out_dir / filename
        self.key_fields, self.numbers, self.read_only = key_fields, numbers, read_only
        self._keys: dict[tuple, dict] = {}
        self.rows: list[dict] = self._read()

    def _short_key(self, row: dict) -> tuple:
        return tuple(row.get(field) for field in self.key_fields[:3])

    def _read(self) -> list[dict]:
        if not self.path.exists():
            return []
        try:
            lines = self.path.read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as error:
            raise ResultsError(f"{self.path}: not a readable journal ({error})") from None
        rows: list[dict] = []
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                row = None
                if number != len(lines):
                    raise ResultsError(f"{self.path}: line {number} is not valid JSON") from None
                # A run killed mid-write leaves a partial last line: drop it (it is redone), writing
                # the repaired journal beside it and renaming it over: a kill now loses nothing.
                if not self.read_only:
                    text = "".join(json.dumps(row) + "\n" for row in rows)
                    write_atomically(self.path, partial(_write_synced, text=text))
                continue
            if not isinstance(row, dict) or not all(isinstance(row.get(k), str) for k in self.key_fields[:3]):
                raise ResultsError(
                    f"{self.path}: line {number} is not a qpbench record (no {', '.join(self.key_fields[:3])})"
                )
            self._check_numbers(row, number)
            key = self._short_key(row)
            if key in self._keys:
                log.warning("%s: line %d repeats the record of %s; counted once", self.path, number, " / ".join(key))
                continue
            self._keys[key] = row
            rows.append(row)
        return rows

    def _check_numbers(self, row: dict, number: int) -> None:
        for field in self.numbers:
            value = row.get(field)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int | float) or value < 0):
                raise ResultsError(
                    f"{self.path}: line {number}: field '{field}' is {value!r}, expected a number >= 0 or null"
                )

    def has(self, key: dict) -> bool:
        """Whether the record of ``key`` (the key fields, :data:`KEY_FIELDS` for results) is already recorded.

        Raises
        ------
        ResultsError
            If a record of the same name (for a result: problem, solver and profile) is recorded with
            other comparable fields (problem content, solver version, repeats): resuming would mix
            incomparable results.
        """
        row = self._keys.get(self._short_key(key))
        if row is None:
            return False
        differing = [
            f"{field} {row.get(field)!r} (asked {key[field]!r})"
            for field in self.key_fields[3:]
            if row.get(field) != key[field]
        ]
        if differing:
            name = " / ".join(str(key[field]) for field in self.key_fields[:3])
            raise ResultsError(
                f"{self.path}: the recorded result of {name} differs in {', '.join(differing)}; "
                "resume with the same inputs, solver versions and settings, or choose another --out"
            )
        return True

    def append(self, row: dict) -> None:
        """Record one finished result (written and flushed at once)."""
        clean = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
        with self.path.open("a") as stream:
            stream.write(json.dumps(clean) + "\n")
        self.rows.append(clean)
        self._keys[self._short_key(clean)] = clean

    def frame(self) -> pd.DataFrame:
        """All recorded results as a DataFrame (the stored answers aside: :meth:`answers`)."""
        return pd.DataFrame([{k: v for k, v in row.items() if k != ANSWER} for row in self.rows])

    def answers(self, problem: str) -> list[dict]:
        """The records of ``problem`` that store an answer (field :data:`ANSWER`), in journal order."""
        return [row for row in self.rows if row.get("problem") == problem and isinstance(row.get(ANSWER), dict)]


def _write_synced(path: str, text: str) -> None:
    with open(path, "w") as stream:
        stream.write(text)
        stream.flush()
        os.fsync(stream.fileno())


def write_results(frame: pd.DataFrame, out_dir: str | Path) -> Path:
    """Write ``results.parquet`` (environment in its metadata) and ``environment.json``.

    Each file is written beside its place and renamed over it: an interrupted write leaves the
    previous file, never a truncated one.
    """
    out_dir = Path(out_dir)
    environment = describe_environment()
    write_atomically(
        out_dir / ENVIRONMENT, lambda temporary: _write_synced(temporary, json.dumps(environment, indent=2))
    )
    table = pa.Table.from_pandas(frame, preserve_index=False)
    metadata = dict(table.schema.metadata or {})
    metadata[b"qpbench"] = json.dumps(environment).encode()
    path = out_dir / PARQUET
    write_atomically(path, lambda temporary: pq.write_table(table.replace_schema_metadata(metadata), temporary))
    return path


def write_frame(frame: pd.DataFrame, path: Path) -> Path:
    """Write ``frame`` as Parquet or CSV (by ``path``'s suffix) through a temporary file; return the path."""
    if path.suffix == ".csv":
        write_atomically(path, lambda temporary: frame.to_csv(temporary, index=False))
    else:
        write_atomically(path, lambda temporary: frame.to_parquet(temporary, index=False))
    return path


def load_results(path: str | Path) -> pd.DataFrame:
    """Results of a run directory (or its parquet file); ``frame.attrs["environment"]`` holds the versions.

    A directory with a journal but no parquet file (a run that was interrupted) gives what the
    journal holds.
    """
    path = Path(path)
    if path.is_dir() and not (path / PARQUET).is_file() and (path / JOURNAL).is_file():
        frame = Journal(path, read_only=True).frame()  # an interrupted run: what its journal holds
        if frame.empty:
            raise ResultsError(f"{path}: the run's journal holds no result yet")
        frame.attrs["environment"] = {}
        return frame
    if path.is_dir():
        path = path / PARQUET
    if not path.is_file():
        raise ResultsError(f"{path}: no results file ({PARQUET} or {JOURNAL})")
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as error:  # pyarrow's errors derive from these
        raise ResultsError(f"{path}: not a readable results file ({type(error).__name__}: {error})") from None
    frame = table.to_pandas()
    raw = (table.schema.metadata or {}).get(b"qpbench")
    frame.attrs["environment"] = json.loads(raw) if raw else {}
    return frame
