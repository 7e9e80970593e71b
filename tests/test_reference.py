"""Reference optimum by consensus of two solver families, polished, cached with its provenance."""

from __future__ import annotations

import numpy as np
import pandas as pd

from qpbench import reference as reference_module
from qpbench.check import check_rows
from qpbench.cli import main
from qpbench.qp import QP, Metadata
from qpbench.reference import compute_reference
from qpbench.solvers.qpsolvers_backend import FAMILIES
from qpbench.tolerances import PROFILES


def test_degenerate_qp_gets_the_exact_optimum_agreed_by_two_families():
    # min 1/2 |x - c|^2 with c on the boundary of both rows: weakly active, zero multipliers.
    c = np.array([0.0, 1.0, 0.5])
    G = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    qp = QP(np.eye(3), -c, G, np.array([0.0, 1.0]), lb=-np.ones(3), ub=np.ones(3), metadata=Metadata("weak"))
    reference = compute_reference(qp, use_cache=False)
    assert reference.certified and reference.unique
    assert np.max(np.abs(reference.x - c)) <= 1e-12
    assert len({FAMILIES[name] for name in reference.agreed_by}) >= 2
    assert reference.z is not None and reference.z_box is not None  # stored with its duals


def test_a_set_of_optima_is_flagged_and_judged_by_objective_not_distance():
    # Linear objective along a face: every point of x0 + x1 = 1 in the box is optimal.
    qp = QP(
        np.zeros((2, 2)),
        np.array([-1.0, -1.0]),
        np.array([[1.0, 1.0]]),
        np.array([1.0]),
        lb=np.zeros(2),
        ub=np.ones(2),
        metadata=Metadata("face"),
    )
    reference = compute_reference(qp, use_cache=False)
    assert reference.certified and not reference.unique and "not unique" in reference.status
    row = {
        "solver": "rnn-x",
        "problem": "face",
        "status": "solved",
        "violations": "[]",
        "convex": True,
        "unique_optimum": False,
        "reference_certified": True,
        "primal_distance": 0.4,
        "objective": -1.0,
        "objective_gap": 1e-9,
        "reason": "",
    }
    rows = pd.DataFrame([row, {**row, "problem": "face-worse", "objective_gap": 1e-3}])
    findings = check_rows(rows, PROFILES["mid"], against_reference={"rnn-x"})
    assert [(f.problem, f.field) for f in findings] == [("face-worse", "objective_gap")]


def test_references_are_cached_on_disk_with_provenance(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("QPBENCH_CACHE", str(tmp_path))
    qp = QP(np.eye(2), np.array([1.0, -1.0]), lb=-0.5 * np.ones(2), ub=0.5 * np.ones(2), metadata=Metadata("box"))
    first = compute_reference(qp)
    files = list((tmp_path / "references").glob("*.npz"))
    assert len(files) == 1
    monkeypatch.setattr(reference_module, "_MEMORY", {})
    monkeypatch.setattr(reference_module, "_solve_reference", lambda *a: (_ for _ in ()).throw(AssertionError))
    again = compute_reference(qp)  # read back from disk, not solved again
    assert np.array_equal(again.x, first.x) and np.array_equal(again.z_box, first.z_box)
    assert again.provenance == first.provenance and again.agreed_by == first.agreed_by and again.unique
    files[0].write_bytes(b"not an npz")  # a damaged cache entry is recomputed, not fatal
    monkeypatch.setattr(reference_module, "_MEMORY", {})
    monkeypatch.undo()
    monkeypatch.setenv("QPBENCH_CACHE", str(tmp_path))
    assert np.array_equal(compute_reference(qp).x, first.x)


def test_show_prints_the_reference_and_its_provenance(capsys):
    assert main(["show", "ch4-single-obstacle-t03.000"]) == 0
    out = capsys.readouterr().out
    assert "reference optimum: agreed by two solver families" in out and "x* = [" in out


def test_an_absent_blocks_multipliers_are_empty_fresh_from_the_cache_and_in_the_kernel(tmp_path, monkeypatch):
    """One convention for a block the QP does not have: an empty array, from every reference
    solver (polished or not), through the cache, into the certificate and its compiled kernel;
    the certificate takes ``None`` there the same way."""
    from qpbench import kkt
    from qpbench.certificate import compute_certificate, kernel_arrays

    monkeypatch.setenv("QPBENCH_CACHE", str(tmp_path))
    equality_only = QP(np.eye(3), np.array([1.0, -2.0, 0.5]), A=np.array([[1.0, 1.0, 1.0]]), b=np.array([0.3]))
    inequality_only = QP(np.eye(2), np.array([-1.0, -1.0]), np.array([[1.0, 1.0]]), np.array([1.0]))
    for qp, absent in ((equality_only, ("z", "z_box")), (inequality_only, ("y", "z_box"))):
        for solvers in (("daqp",), ("proxqp",), ("clarabel",)):
            monkeypatch.setattr(reference_module, "_MEMORY", {})
            fresh = compute_reference(qp, solvers)
            monkeypatch.setattr(reference_module, "_MEMORY", {})
            cached = compute_reference(qp, solvers)
            for reference in (fresh, cached):
                assert reference.certified, (solvers, reference.status)
                for name in absent:
                    assert getattr(reference, name).shape == (0,), (solvers, name)
            duals = (fresh.y, fresh.z, fresh.z_box)
            as_none = [None if name in absent else v for name, v in zip(("y", "z", "z_box"), duals)]
            with_empty, with_none = compute_certificate(qp, fresh.x, *duals), compute_certificate(qp, fresh.x, *as_none)
            assert with_empty == with_none and with_empty.passes(PROFILES["high"])
            P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops = kernel_arrays(qp)
            terms = kkt.compute_kkt_terms(P, q, A, b, G, h, lb, ub, fresh.x, *duals, False, True, True, True,
                                          eq_stops, ineq_stops)  # fmt: skip
            assert kkt.passes(*terms, False, np.array([1e-9] * 5), 1e-9)
