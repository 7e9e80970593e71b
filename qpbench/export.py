"""Export a suite: one ``.npz`` or ``.mat`` file per problem, or one Parquet file for qpbenchmark.

The Parquet layout is qpbenchmark's :class:`~qpbenchmark.problem_list.ProblemList` (columns
``P, q, G, h, A, b, lb, ub, name``, matrices flattened row-major), written by qpbenchmark
itself, plus a ``qpbench`` column with each problem's blocks and metadata (JSON). Next to it
goes a test-set file ``qpbench_<suite>.py`` (a :class:`~qpbenchmark.parquet_test_set.ParquetTestSet`)
so that ``qpbenchmark DIR/qpbench_<suite>.py run`` benchmarks the suite with qpbenchmark.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
from qpbenchmark.problem import Problem
from qpbenchmark.problem_list import ProblemList

from .defaults import EXPORT_FORMATS
from .exceptions import ProblemFileError, QPBenchError
from .io import META_KEY, qp_from_arrays, qp_meta, save_mat, save_qp
from .qp import QP
from .tolerances import QPBENCHMARK_SETTINGS

FORMATS = EXPORT_FORMATS

TEST_SET_TEMPLATE = '''"""qpbench suite '{suite}' as a qpbenchmark test set: ``qpbenchmark {file} run``.

Written by ``qpbench export {suite} --format parquet``; the problems are in {parquet}.
"""

from pathlib import Path

from qpbenchmark.parquet_test_set import ParquetTestSet


class {class_name}(ParquetTestSet):
    """The {count} velocity-level QPs of qpbench's '{suite}' suite (book chapters {chapters})."""

    @property
    def description(self) -> str:
        return "{count} QPs of redundant-manipulator control (qpbench suite '{suite}')"

    @property
    def title(self) -> str:
        return "qpbench {suite} suite"

    @property
    def sparse_only(self) -> bool:
        return False

    def define_solver_settings(self) -> None:
        """qpbenchmark's low, mid and high accuracy settings and tolerances, without "default": qpbench
        asks solvers at those three only (its profiles), and its results.csv holds those three."""
        super().define_solver_settings()
        del self.solver_settings["default"], self.tolerances["default"]

    def __init__(self):
        super().__init__(Path(__file__).with_name("{parquet}"))
'''


def export_suite(problems: Sequence[QP], fmt: str, out_dir: str | Path, suite: str = "default") -> list[Path]:
    """Write ``problems`` to ``out_dir`` in format ``fmt``; return the files written.

    Raises
    ------
    QPBenchError
        If ``fmt`` is not one of :data:`FORMATS`; before anything is written, if two problem ids
        give one file name (``dup id`` and ``dup_id``).
    """
    if fmt not in FORMATS:
        raise QPBenchError(f"unknown export format '{fmt}', expected one of {FORMATS}")
    out = Path(out_dir)
    if fmt in ("npz", "mat"):
        paths = _file_names(out, problems)
        out.mkdir(parents=True, exist_ok=True)
        save = save_qp if fmt == "npz" else save_mat
        return [save(qp, path) for qp, path in zip(problems, paths)]
    out.mkdir(parents=True, exist_ok=True)
    if fmt == "parquet":
        parquet = write_parquet(problems, out / f"qpbench_{_identifier(suite)}.parquet")
        return [parquet, write_test_set(parquet, problems, suite)]
    raise AssertionError(f"format {fmt} is in FORMATS but not written")  # unreachable: FORMATS is checked above


def write_parquet(problems: Sequence[QP], path: Path) -> Path:
    """qpbenchmark's ProblemList Parquet file of ``problems``, with the ``qpbench`` column."""
    problem_list = ProblemList()
    for qp in problems:
        problem_list.append(Problem.from_qpsolvers(qp.to_qpsolvers(), qp.problem_id))
    frame = pd.DataFrame(problem_list.data)
    frame[META_KEY] = [qp_meta(qp) for qp in problems]
    frame.to_parquet(path, engine="pyarrow", index=False)
    return path


def read_parquet(path: str | Path) -> list[QP]:
    """The QPs of a Parquet file written by :func:`write_parquet` (or any ProblemList file).

    Raises
    ------
    ProblemFileError
        If the file is missing or lacks the ProblemList columns.
    """
    path = Path(path)
    if not path.is_file():
        raise ProblemFileError(f"{path}: no such file")
    try:
        frame = pd.read_parquet(path, engine="pyarrow")
    except (OSError, ValueError, pa.ArrowException) as error:
        raise ProblemFileError(f"{path}: not a readable Parquet file ({type(error).__name__}: {error})") from None
    missing = set(ProblemList.KEYS) - set(frame.columns)
    if missing:
        raise ProblemFileError(f"{path}: missing ProblemList columns {sorted(missing)}")
    problems = []
    for row in frame.itertuples(index=False):
        source = f"{path}:{row.name}"
        try:
            n = np.asarray(row.q).size
            arrays = {
                key: _matrix(getattr(row, key), n) if key in ("P", "G", "A") else getattr(row, key)
                for key in ("P", "q", "G", "h", "A", "b", "lb", "ub")
            }
            meta = (
                json.loads(getattr(row, META_KEY))
                if META_KEY in frame.columns
                else {"metadata": {"problem_id": str(row.name)}}
            )
        except (TypeError, ValueError) as error:  # json errors are ValueErrors
            raise ProblemFileError(f"{source}: bad row ({type(error).__name__}: {error})") from None
        problems.append(qp_from_arrays(arrays, meta, source))
    return problems


def write_test_set(parquet: Path, problems: Sequence[QP], suite: str) -> Path:
    """The qpbenchmark test-set file beside ``parquet`` (its class name follows qpbenchmark's rule)."""
    name = parquet.stem
    path = parquet.with_suffix(".py")
    chapters = ", ".join(str(c) for c in sorted({qp.metadata.chapter for qp in problems if qp.metadata.chapter}))
    path.write_text(
        TEST_SET_TEMPLATE.format(  # every inserted text is a safe identifier or a number
            suite=_identifier(suite),
            file=path.name,
            parquet=parquet.name,
            class_name=name.title().replace("_", ""),
            count=len(problems),
            chapters=chapters or "-",
        )
    )
    return path


def _matrix(flat: np.ndarray | None, n: int) -> np.ndarray | None:
    return None if flat is None else np.asarray(flat, dtype=float).reshape(-1, n)


def inside(out: Path, problem_id: str) -> Path:
    """``out / <problem id>`` with the id reduced to ``[A-Za-z0-9._-]``, never a path outside ``out``.

    Raises
    ------
    QPBenchError
        If nothing of the id is left (``..``, ``/``).
    """
    stem = re.sub(r"[^A-Za-z0-9._-]", "_", problem_id).lstrip(".")
    path = (out / stem).resolve()
    if not stem or path.parent != out.resolve():
        raise QPBenchError(f"problem id {problem_id!r} gives no file name inside {out}")
    return out / stem


def _file_names(out: Path, problems: Sequence[QP]) -> list[Path]:
    """Each problem's file stem in ``out`` (:func:`inside`), refused where two ids give one name."""
    paths = [inside(out, qp.problem_id) for qp in problems]
    first: dict[Path, str] = {}
    for qp, path in zip(problems, paths):
        other = first.setdefault(path, qp.problem_id)
        if other != qp.problem_id:
            raise QPBenchError(
                f"problem ids {other!r} and {qp.problem_id!r} give one file name, {path.name}: rename one of them"
            )
    return paths


def _identifier(suite: str) -> str:
    """A Python-module-safe version of a suite name (qpbenchmark imports the test-set file)."""
    return re.sub(r"\W", "_", Path(suite).name) or "suite"


#: The results file in qpbenchmark's layout that ``qpbench run`` writes beside ``results.parquet``.
RESULTS_CSV = "results.csv"

#: qpbenchmark's results columns (:class:`qpbenchmark.results.Results`).
QPBENCHMARK_COLUMNS = (
    "problem", "solver", "settings", "runtime", "found", "primal_residual", "dual_residual", "duality_gap",
)  # fmt: skip


def qpbenchmark_results(frame: pd.DataFrame) -> pd.DataFrame:
    """A run's rows in qpbenchmark's results layout, which its report reads.

    ``settings`` is qpbenchmark's name of the profile's solver settings
    (:data:`~qpbench.tolerances.QPBENCHMARK_SETTINGS`); where
    a run holds a profile judged both ways (``mid`` and ``mid-absolute``: the same settings), the
    absolute rows are kept, qpbenchmark's convention. ``runtime`` is qpbench's wall time (s),
    ``found`` whether the solver returned a solution, and the residuals are the certificate's
    absolute ones (NaN where none was found, as qpbenchmark writes them).
    """
    base = frame["profile"].str.removesuffix("-absolute")
    rows = frame[base.isin(list(QPBENCHMARK_SETTINGS))].assign(settings=base.map(QPBENCHMARK_SETTINGS))
    absolute = rows["profile"].str.endswith("-absolute")
    keys = ["problem", "solver", "settings"]
    rows = rows.assign(absolute=absolute).sort_values([*keys, "absolute"]).drop_duplicates(keys, keep="last")
    found = rows["status"] == "solved"
    table = pd.DataFrame(
        {
            "problem": rows["problem"].astype(str),
            "solver": rows["solver"].astype(str),
            "settings": rows["settings"],
            "runtime": rows["wall_time"].astype(float),
            "found": found.astype(bool),
            **{name: rows[name].astype(float).where(found) for name in QPBENCHMARK_COLUMNS[5:]},
        }
    )
    return table.sort_values(keys).reset_index(drop=True)
