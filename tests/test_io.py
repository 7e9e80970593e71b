"""npz files in qpsolvers' key layout, read and written without pickle."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from qpbench.exceptions import ProblemError, ProblemFileError
from qpbench.io import load_qp, save_qp
from qpbench.tolerances import CHECKS


def test_round_trip_keeps_matrices_blocks_and_metadata(tmp_path, default_suite):
    qp = next(p for p in default_suite if p.n_ineq)
    loaded = load_qp(save_qp(qp, tmp_path / "problem"))
    for key in ("P", "q", "G", "h", "A", "b", "lb", "ub"):
        assert np.array_equal(getattr(loaded, key), getattr(qp, key))
    assert loaded.blocks == qp.blocks and loaded.box_name == qp.box_name
    assert loaded.metadata == qp.metadata


def test_no_pickle_and_qpsolvers_reads_our_file(tmp_path, default_suite):
    qp = next(p for p in default_suite if p.n_ineq == 0)  # an absent G must not be a pickled None
    path = save_qp(qp, tmp_path / "ch2.npz")
    with np.load(path, allow_pickle=False) as data:
        assert all(data[key].dtype != object for key in data.files)
    problem = qpsolvers.Problem.load(str(path))
    ours = qpsolvers.solve_problem(qp.to_qpsolvers(), solver="proxqp", eps_abs=1e-9)
    theirs = qpsolvers.solve_problem(problem, solver="proxqp", eps_abs=1e-9)
    assert np.max(np.abs(ours.x - theirs.x)) < CHECKS["solver_agreement"]


def test_absent_box_reads_back_as_absent(tmp_path):
    from qpbench.qp import QP

    qp = QP(np.eye(2), np.ones(2), A=np.ones((1, 2)), b=np.ones(1))
    loaded = load_qp(save_qp(qp, tmp_path / "nobox"))
    assert loaded.lb is None and loaded.ub is None and loaded.G is None


def test_reads_file_written_by_qpsolvers(tmp_path, small_qp):
    problem = qpsolvers.Problem(small_qp.P, small_qp.q, None, None, small_qp.A, small_qp.b)
    path = tmp_path / "theirs.npz"
    problem.save(str(path))  # G, h, lb, ub saved as pickled None: read as absent, never unpickled
    qp = load_qp(path)
    assert qp.G is None and qp.lb is None and np.array_equal(qp.A, small_qp.A)


def test_bad_files_raise_clear_errors(tmp_path):
    with pytest.raises(ProblemFileError, match="no such file"):
        load_qp(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(ProblemFileError, match="not a readable"):
        load_qp(tmp_path / "junk.npz")
    np.savez(tmp_path / "noP.npz", q=np.zeros(2))
    with pytest.raises(ProblemFileError, match="missing key 'P'"):
        load_qp(tmp_path / "noP.npz")
    np.savez(tmp_path / "bad.npz", P=np.eye(2), q=np.zeros(3))
    with pytest.raises(ProblemError, match="bad.npz"):
        load_qp(tmp_path / "bad.npz")
