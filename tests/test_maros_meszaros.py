"""Maros-Meszaros ``.mat`` files, as the public set lays them out, read beside qpsolvers ``.npz`` files.

The files are written here (the project ships no third-party data): ``P, q, r, A, l, u, n, m`` with
``A = [C; I]``, sparse matrices and 1e20 for infinity, as ``sif2mat.m`` of proxqp_benchmark writes them.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io
import scipy.sparse

from qpbench.cli import main
from qpbench.exceptions import ProblemFileError
from qpbench.io import load_mat, save_qp
from qpbench.qp import QP
from qpbench.solvers import get_solver
from qpbench.suites import load_suite
from qpbench.tolerances import PROFILES

INFINITY = 1e20


def write_mm(path, C, l_c, u_c, lb, ub, P=None, q=None):
    """A Maros-Meszaros file of ``min 1/2 x'Px + q'x + r  s.t.  l_c <= C x <= u_c, lb <= x <= ub``."""
    n = C.shape[1]
    P = np.eye(n) if P is None else P
    q = np.zeros(n) if q is None else q
    A = scipy.sparse.vstack([scipy.sparse.csc_matrix(C), scipy.sparse.eye(n)]).tocsc()
    l, u = np.concatenate([l_c, lb]), np.concatenate([u_c, ub])
    scipy.io.savemat(
        path,
        {"P": scipy.sparse.csc_matrix(P), "q": q[:, None], "r": 3.5, "A": A, "l": l[:, None], "u": u[:, None],
         "n": float(n), "m": float(A.shape[0])},
    )  # fmt: skip
    return path


C = np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 1.0]])


def test_a_maros_meszaros_file_is_converted_as_qpbenchmark_converts_it(tmp_path):
    # row 0 an equality (l = u), row 1 two-sided, row 2 with an upper bound only (1e20 below)
    path = write_mm(
        tmp_path / "TOY.mat", C, np.array([1.0, -1.0, -INFINITY]), np.array([1.0, 2.0, 0.5]),
        np.array([-INFINITY, 0.0, -1.0]), np.array([INFINITY, 1.0, 1.0]), q=np.array([1.0, -1.0, 0.0]),
    )  # fmt: skip
    qp = load_mat(path)
    assert qp.problem_id == "TOY" and "Maros-Meszaros" in qp.metadata.description
    assert np.array_equal(qp.A, C[[0]]) and np.array_equal(qp.b, [1.0])
    # C x <= u for rows 1 and 2, then -C x <= -l for rows 1 and 2, without row 2's infinite -l
    assert np.array_equal(qp.G, np.vstack([C[1], C[2], -C[1]])) and np.array_equal(qp.h, [2.0, 0.5, 1.0])
    assert np.array_equal(qp.lb, [-np.inf, 0.0, -1.0]) and np.array_equal(qp.ub, [np.inf, 1.0, 1.0])
    assert np.array_equal(qp.P, np.eye(3)) and np.array_equal(qp.q, [1.0, -1.0, 0.0])
    result = get_solver("daqp").solve(qp, PROFILES["mid"])
    assert result.found and abs(result.x[0] + result.x[1] - 1.0) < 1e-9  # the equality row holds


def test_a_file_that_is_not_in_the_layout_names_what_is_wrong(tmp_path):
    path = write_mm(tmp_path / "BAD.mat", C, np.zeros(3), np.ones(3), -np.ones(3), np.ones(3))
    data = scipy.io.loadmat(path)
    data["m"] = np.array([[4.0]])  # A has 6 rows
    scipy.io.savemat(path, {k: v for k, v in data.items() if not k.startswith("__")})
    with pytest.raises(ProblemFileError, match=r"BAD.mat: 'A' is \(6, 3\).*expected A of \(m, n\) = \(4, 3\)"):
        load_mat(path)


def test_a_suite_directory_reads_mat_beside_npz_and_lists_every_other_file(tmp_path, capsys, small_qp):
    directory = tmp_path / "suite"
    directory.mkdir()
    write_mm(directory / "TOY.mat", C, np.ones(3) * -1, np.ones(3), -np.ones(3), np.ones(3))
    save_qp(small_qp, directory / "small.npz")
    (directory / "README.txt").write_text("notes")
    (directory / "broken.mat").write_bytes(b"not a mat file")
    invalid: list = []
    problems = load_suite(str(directory), invalid=invalid)
    assert sorted(qp.problem_id for qp in problems) == sorted(["TOY", small_qp.problem_id])
    assert [name for name, _ in invalid] == ["README.txt", "broken.mat"]
    assert "not a problem file (expected .npz or .mat)" in dict(invalid)["README.txt"]
    assert main(["list", "problems", "--suite", str(directory)]) == 0
    captured = capsys.readouterr()
    assert "TOY" in captured.out
    assert "skipped README.txt: " in captured.err and "skipped broken.mat: " in captured.err  # never silently


def test_the_run_certifies_answers_on_a_maros_meszaros_directory(tmp_path, capsys):
    directory = tmp_path / "mm"
    directory.mkdir()
    write_mm(directory / "TOY.mat", C, -np.ones(3), np.ones(3), -np.ones(3), np.ones(3), q=np.array([1.0, 2.0, 3.0]))
    out = tmp_path / "run"
    code = main(["run", "--suite", str(directory), "--solver", "daqp", "--solver", "osqp", "--profile", "mid",
                 "--repeats", "1", "--in-process", "-q", "--out", str(out)])  # fmt: skip
    assert code == 0
    summary = (out / "summary.md").read_text()
    assert "daqp" in summary and "osqp" in summary
    assert isinstance(load_suite(str(directory))[0], QP)


def test_the_report_shows_the_networks_on_a_test_set_and_leaves_it_out_of_the_book(tmp_path):
    directory = tmp_path / "mm"
    directory.mkdir()
    for k, scale in enumerate((1.0, 10.0, 100.0)):  # three sizes of one family: an exponent to fit
        n = 3 * (k + 1)
        C_k = np.kron(np.eye(k + 1), C)
        write_mm(directory / f"TOY{n}.mat", C_k, -np.ones(n), np.ones(n), -np.ones(n), np.ones(n),
                 q=scale * np.linspace(1.0, 3.0, n))  # fmt: skip
    out = tmp_path / "run"
    args = ["--solver", "daqp", "--solver", "rnn-generic", "--profile", "low", "--repeats", "1", "--in-process", "-q"]
    assert main(["run", "--suite", str(directory), *args, "--out", str(out)]) == 0
    assert main(["report", str(out), "--out", str(tmp_path / "report")]) == 0
    page = (tmp_path / "report" / "report.md").read_text()
    section = page.split("## Networks on standard problems")[1].split("\n## ")[0]
    assert "Of 3 problems," in section and "| rnn-generic" in section and "standard-time-size-low.png" in section
    assert "| daqp" not in section.split("standard-time-size")[0]  # the table holds the networks only
    assert (tmp_path / "report" / "figures" / "standard-time-size-low.png").is_file()
    book = tmp_path / "book"
    assert main(["run", "--problem", "ch1-random-00", *args, "--out", str(book)]) == 0
    assert main(["report", str(book), "--out", str(tmp_path / "book-report")]) == 0
    assert "Networks on standard problems" not in (tmp_path / "book-report" / "report.md").read_text()
