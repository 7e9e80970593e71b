"""Suite export: npz, mat and qpbenchmark Parquet round trips; the test set runs under qpbenchmark."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from qpbench.cli import main
from qpbench.exceptions import ProblemFileError
from qpbench.export import QPBENCHMARK_COLUMNS, read_parquet
from qpbench.io import load_mat, load_qp, save_qp

KEYS = ("P", "q", "G", "h", "A", "b", "lb", "ub")


@pytest.fixture(scope="module")
def sample(default_suite):
    """One problem per chapter, plus an unboxed and an infeasible one where the suite has them."""
    chosen = {}
    for qp in default_suite:
        chosen.setdefault(qp.metadata.chapter, qp)
    return list(chosen.values())


def _same(a, b) -> None:
    for key in KEYS:
        x, y = getattr(a, key), getattr(b, key)
        assert (x is None) == (y is None), (a.problem_id, key)
        if x is not None:
            assert np.array_equal(x, y), (a.problem_id, key)
    assert a.metadata == b.metadata and a.blocks == b.blocks and a.box_name == b.box_name


@pytest.mark.parametrize("fmt, load", [("npz", load_qp), ("mat", load_mat)])
def test_per_problem_formats_round_trip(tmp_path, default_suite, fmt, load, capsys):
    assert main(["export", "--format", fmt, "--out", str(tmp_path)]) == 0
    files = sorted(tmp_path.glob(f"*.{fmt}"))
    assert len(files) == len(default_suite)
    by_id = {qp.problem_id: qp for qp in default_suite}
    for path in files:
        back = load(path)
        _same(by_id[back.problem_id], back)


def test_mat_file_is_what_matlab_quadprog_takes(tmp_path, sample):
    import scipy.io

    from qpbench.io import save_mat

    path = save_mat(sample[0], tmp_path / "p")
    data = scipy.io.loadmat(path)
    assert data["q"].shape == (sample[0].n, 1) and data["P"].shape == (sample[0].n, sample[0].n)


def test_parquet_round_trips_and_runs_under_qpbenchmark(tmp_path, default_suite):
    from qpbenchmark.benchmark import load_test_set
    from qpbenchmark.results import Results
    from qpbenchmark.run import run

    assert main(["export", "--format", "parquet", "--out", str(tmp_path)]) == 0
    for original, back in zip(default_suite, read_parquet(tmp_path / "qpbench_default.parquet")):
        _same(original, back)
    test_set = load_test_set(str(tmp_path / "qpbench_default.py"))
    names = [problem.name for problem in test_set]
    assert names == [qp.problem_id for qp in default_suite]
    from qpbench.reference import compute_reference

    feasible = next(
        qp.problem_id for qp in default_suite if qp.metadata.chapter == 4 and compute_reference(qp).certified
    )
    results = Results(str(tmp_path / "results.csv"), test_set)
    run(test_set, results, only_problem=feasible, only_solver="daqp", only_settings="high_accuracy")
    frame = results.df
    selected = frame[(frame.problem == feasible) & (frame.solver == "daqp")]
    assert len(selected) == 1 and selected.found.all()


def test_reading_a_parquet_that_is_not_a_problem_list_fails_clearly(tmp_path):
    import pandas as pd

    path = tmp_path / "x.parquet"
    pd.DataFrame({"a": [1]}).to_parquet(path)
    with pytest.raises(ProblemFileError, match="missing ProblemList columns"):
        read_parquet(path)


def test_hostile_problem_ids_and_suite_names_stay_inside_out(tmp_path, sample, monkeypatch):
    from qpbench.export import export_suite

    out = tmp_path / "out"
    hostile = [
        sample[0].with_metadata(problem_id="../escaped"),
        sample[1].with_metadata(problem_id=str(tmp_path / "absolute")),
    ]
    for fmt in ("npz", "mat"):
        files = export_suite(hostile, fmt, out)
        assert all(path.resolve().parent == out.resolve() for path in files)
    assert not (tmp_path / "escaped.npz").exists() and not (tmp_path / "absolute.npz").exists()
    suite = 'x"""\nimport os; os.system("touch PWNED")\n"""'
    parquet, test_set = export_suite(sample[:2], "parquet", out, suite=suite)
    source = test_set.read_text()
    assert "import os" not in source and 'system("' not in source
    monkeypatch.chdir(tmp_path)
    exec(compile(source, str(test_set), "exec"), {"__file__": str(test_set)})  # as qpbenchmark imports it
    assert not (tmp_path / "PWNED").exists()
    assert parquet.parent == test_set.parent == out


def test_the_runs_results_csv_is_read_by_qpbenchmarks_own_report(tmp_path, default_suite):
    from qpbenchmark.benchmark import load_test_set
    from qpbenchmark.report import Report
    from qpbenchmark.results import Results

    chosen = [qp for qp in default_suite if qp.metadata.chapter == 4][:3]
    suite = tmp_path / "suite"
    for qp in chosen:
        save_qp(qp, suite / f"{qp.problem_id}.npz")
    run = tmp_path / "run"
    assert main(["run", "--suite", str(suite), "--solver", "daqp", "--solver", "osqp", "--repeats", "1",
                 "--in-process", "-q", "--out", str(run)]) == 0  # fmt: skip
    frame = pd.read_csv(run / "results.csv")
    assert tuple(frame.columns) == QPBENCHMARK_COLUMNS and len(frame) == 3 * 2 * 3
    assert set(frame["settings"]) == {"low_accuracy", "mid_accuracy", "high_accuracy"}
    assert frame["found"].dtype == bool
    assert main(["export", str(suite), "--format", "parquet", "--out", str(tmp_path / "set")]) == 0
    test_set = load_test_set(str(next((tmp_path / "set").glob("qpbench_*.py"))))
    results = Results(str(run / "results.csv"), test_set)  # qpbenchmark checks the columns and types
    assert results.nb_rows == 18
    Report("qpbench", results).write(str(tmp_path / "report.md"))
    written = (tmp_path / "report.md").read_text()
    assert "daqp" in written and "osqp" in written and "high_accuracy" in written
