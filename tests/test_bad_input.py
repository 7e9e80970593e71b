"""Hostile and broken inputs: one clear error line and exit 2, never a traceback; nothing lost."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from qpbench.cli import main
from qpbench.exceptions import ProblemError, ProblemFileError
from qpbench.io import load_mat, load_qp, save_qp
from qpbench.qp import QP


def _npz(path, **arrays):
    np.savez(path, **arrays)
    return path


def _declared(path, shape, compress=False):
    """A ``.npz`` whose ``P`` declares ``shape``: a header and no data (or zeros, compressed)."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": shape})
    data = b"\0" * (8 * int(np.prod(shape))) if compress else b""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED) as archive:
        archive.writestr("P.npy", header.getvalue() + data)
        archive.writestr("q.npy", b"")
    return path


BAD_FILES = {
    "empty": (lambda p: p.write_bytes(b"") or p, "not a readable .npz"),
    "object P": (lambda p: _npz(p, P=np.array([None, 1], dtype=object), q=np.zeros(2)), "missing key 'P'"),
    "list metadata": (lambda p: _npz(p, P=np.eye(2), q=np.zeros(2), qpbench=np.array("[1, 2]")), "is a JSON list"),
    "unhashable id": (
        lambda p: _npz(
            p, P=np.eye(2), q=np.zeros(2), qpbench=np.array(json.dumps({"metadata": {"problem_id": ["x"]}}))
        ),
        "metadata.problem_id is ['x']",
    ),
    "typed-wrong block": (
        lambda p: _npz(p, P=np.eye(2), q=np.zeros(2), qpbench=np.array(json.dumps({"eq_blocks": [{"name": 1}]}))),
        "eq_blocks.name",
    ),
    "invalid json": (lambda p: _npz(p, P=np.eye(2), q=np.zeros(2), qpbench=np.array("{no")), "JSONDecodeError"),
    "declared 1e6 x 1e6": (lambda p: _declared(p, (1_000_000, 1_000_000)), "declares shape (1000000, 1000000)"),
    "zip bomb": (lambda p: _declared(p, (1200, 1200), compress=True), "inflates to"),
    "P = 1e308 I": (lambda p: _npz(p, P=1e308 * np.eye(2), q=np.zeros(2)), "overflow double precision"),
    "strings": (lambda p: _npz(p, P=np.array([["a", "b"], ["c", "d"]]), q=np.zeros(2)), "cannot be read as a float"),
}


@pytest.mark.parametrize("case", BAD_FILES, ids=list(BAD_FILES))
def test_bad_problem_files_are_one_error_line(tmp_path, monkeypatch, capsys, case):
    monkeypatch.setenv("QPBENCH_MAX_ELEMENTS", "1000000")
    make, text = BAD_FILES[case]
    path = make(tmp_path / "bad.npz")
    with pytest.raises(
        (ProblemFileError, ProblemError),
        match=text.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]"),
    ):
        load_qp(path)
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qpbench: error:") and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_mat_file_declaring_too_much_is_refused_before_reading(tmp_path, monkeypatch):
    import scipy.io

    monkeypatch.setenv("QPBENCH_MAX_ELEMENTS", "100")
    scipy.io.savemat(tmp_path / "big.mat", {"P": np.eye(20), "q": np.zeros(20)})
    with pytest.raises(ProblemFileError, match=r"declares shape \(20, 20\)"):
        load_mat(tmp_path / "big.mat")
    (tmp_path / "empty.mat").write_bytes(b"")
    with pytest.raises(ProblemFileError, match="not a readable .mat"):
        load_mat(tmp_path / "empty.mat")


def test_a_file_name_that_is_not_utf8_is_one_error_line(tmp_path, capsys):
    import os

    name = os.fsdecode(b"bad\xff.npz")
    with pytest.raises(ProblemFileError, match="not valid UTF-8"):
        load_qp(tmp_path / name)


def test_a_bad_file_in_a_suite_directory_costs_that_problem_only(tmp_path, default_suite, capsys):
    suite = tmp_path / "suite"
    for qp in default_suite[:2]:
        save_qp(qp, suite / qp.problem_id)
    (suite / "broken.npz").write_bytes(b"junk")
    out = tmp_path / "out"
    assert (
        main(
            [
                "run",
                "--suite",
                str(suite),
                "--solver",
                "daqp",
                "--profile",
                "mid",
                "--repeats",
                "1",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    captured = capsys.readouterr()
    assert "skipped broken.npz" in captured.err and "2 results for 2 problems" in captured.out
    assert "broken.npz" in (out / "summary.md").read_text()


@pytest.mark.parametrize(
    "args, text",
    [
        (["simulate", "ch4-single-obstacle", "--duration", "1e-9"], "control periods"),
        (["simulate", "ch4-single-obstacle", "--duration", "inf"], "finite positive number"),
        (["simulate", "ch4-single-obstacle", "--duration", "1e7"], "control periods"),
        (["verify-rnn", "--variant", "nosuch"], "unknown network(s) ['nosuch']"),
        (["check", "--solver", "no_such_module_xyz:Solver"], "cannot import module"),
        (["run", "--solver", "daqp", "--time-limit", "nan"], "finite positive number"),
        (["list", "problems", "--chapter", "9"], "no problem of suite 'default' is in chapter(s) [9]"),
        (["list", "cars"], "invalid choice: 'cars'"),
        (["bench", "loop", "--duration", "-1"], "finite positive number"),
        (["bench", "loop", "--duration", "1e-9"], "0 control periods"),
    ],
)
def test_bad_command_lines_are_one_error_and_exit_2(args, text, capsys, tmp_path):
    with pytest.raises(SystemExit) as exit_info:
        raise SystemExit(main([*args, *(["--out", str(tmp_path / "o")] if args[0] in ("simulate",) else [])]))
    assert exit_info.value.code == 2
    assert text in capsys.readouterr().err


def test_a_module_that_raises_on_import_is_one_error(tmp_path, monkeypatch, capsys):
    (tmp_path / "explodes.py").write_text("raise RuntimeError('boom at import')\n")
    monkeypatch.chdir(tmp_path)
    assert main(["check", "--solver", "explodes:Solver", "--chapter", "2", "--no-progress"]) == 2
    assert "RuntimeError: boom at import" in capsys.readouterr().err


@pytest.mark.parametrize(
    "content, text",
    [
        (b"\xff\xfe\x00binary", "not a readable text file"),
        (b'{"anchor": "daqp", "solvers": []}', "'solvers' an object"),
        (
            b'{"qpbench_baseline": 2, "anchor": "daqp", "solvers": {"x": {"ratios": {"p": "fast"}}}}',
            "solvers.x.ratios must map problems to positive numbers",
        ),
        (b'{"qpbench_baseline": 1, "anchor": "daqp", "solvers": {}}', "format 1, expected 2: save it again"),
        (b'{"anchor": "sys:exit", "solvers": {}}', "anchor 'sys:exit' is not a registered solver"),
        (b'{"anchor": "builtins:breakpoint", "solvers": {}}', "is not a registered solver"),
        (b"[" * 100_000 + b"]" * 100_000, "not valid JSON"),
        (b'{"anchor": "daqp", "solvers": {}, "x": ' + b"9" * 5000 + b"}", "not valid JSON"),
    ],
)
def test_malformed_baselines_are_one_error(tmp_path, capsys, content, text):
    path = tmp_path / "baseline.json"
    path.write_bytes(content)
    assert main(["check", "--solver", "daqp", "--chapter", "2", "--baseline", str(path), "--no-progress"]) == 2
    assert text in capsys.readouterr().err


def test_a_baseline_that_is_a_directory_is_one_error(tmp_path, capsys):
    assert main(["check", "--solver", "daqp", "--chapter", "2", "--baseline", str(tmp_path), "--no-progress"]) == 2
    assert "not a readable text file" in capsys.readouterr().err


@pytest.mark.parametrize("where, text", [("file", "is not a directory"), ("under-file", "is a file")])
def test_an_out_that_cannot_be_a_directory_is_refused_before_any_work(tmp_path, capsys, where, text):
    blocker = tmp_path / "blocker"
    blocker.write_text("a file")
    out = blocker if where == "file" else blocker / "sub"
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "--solver", "daqp", "--out", str(out), "--no-progress"])
    assert exit_info.value.code == 2 and text in capsys.readouterr().err
    assert blocker.read_text() == "a file"


def test_report_of_an_interrupted_run_reads_its_journal(tmp_path, default_suite):
    from qpbench.results import load_results
    from qpbench.runner import RunConfig, run

    run(default_suite[:2], RunConfig(("daqp",), ("mid",), repeats=1, in_process=True), tmp_path, progress=False)
    frame = load_results(tmp_path)  # no results.parquet: the run was never finished
    assert len(frame) == 2 and set(frame["solver"]) == {"daqp"}


def test_a_qp_cannot_hold_values_that_overflow():
    with pytest.raises(ProblemError, match="P: has an entry of magnitude 1e\\+200"):
        QP(1e200 * np.eye(2), np.zeros(2))


def test_a_parquet_file_that_is_not_one_is_a_typed_error(tmp_path):
    from qpbench.export import read_parquet

    (tmp_path / "empty.parquet").write_bytes(b"")
    with pytest.raises(ProblemFileError, match="not a readable Parquet file"):
        read_parquet(tmp_path / "empty.parquet")


def test_a_user_solver_may_not_take_a_built_in_name(tmp_path, monkeypatch, capsys):
    (tmp_path / "impostor.py").write_text(
        "from qpbench.solvers import QpsolversSolver\n"
        "def Impostor():\n    solver = QpsolversSolver('osqp')\n    solver.name = 'daqp'\n    return solver\n"
    )
    monkeypatch.chdir(tmp_path)
    assert main(["check", "--solver", "impostor:Impostor", "--chapter", "2", "--no-progress"]) == 2
    assert "the name of a built-in solver" in capsys.readouterr().err


def test_resuming_with_other_repeats_is_refused_not_mixed(tmp_path, default_suite):
    from qpbench.exceptions import ResultsError
    from qpbench.runner import RunConfig, run

    run(default_suite[:1], RunConfig(("daqp",), ("mid",), repeats=1, in_process=True), tmp_path, progress=False)
    with pytest.raises(ResultsError, match="differs in repeats_asked 1 \\(asked 2\\)"):
        run(default_suite[:1], RunConfig(("daqp",), ("mid",), repeats=2, in_process=True), tmp_path, progress=False)


def test_a_bad_size_limit_variable_is_one_error(tmp_path, monkeypatch, capsys, small_qp):
    path = save_qp(small_qp, tmp_path / "ok.npz")
    monkeypatch.setenv("QPBENCH_MAX_ELEMENTS", "lots")
    assert main(["show", str(path)]) == 2
    assert "$QPBENCH_MAX_ELEMENTS must be a whole number" in capsys.readouterr().err
