"""The compiled certificate (:mod:`qpbench.kkt`) against its definition written in plain NumPy."""

from __future__ import annotations

import numpy as np
import pytest

from qpbench.certificate import compute_certificate
from qpbench.reference import compute_reference
from qpbench.suites import load_suite
from qpbench.tolerances import PROFILES
from tests.oracles import certificate_oracle


def candidates(qp, rng):
    """The reference optimum, then perturbed answers with duals of either sign."""
    reference = compute_reference(qp)
    sizes = (qp.n, qp.n_eq, qp.n_ineq, qp.n if qp.lb is not None else 0)
    if reference.certified:
        yield reference.x, reference.y, reference.z, reference.z_box
    for scale in (1e-6, 1e-2, 1.0):
        yield tuple(
            np.zeros(0) if size == 0 else (v if v is not None else np.zeros(size)) + scale * rng.normal(size=size)
            for v, size in zip((reference.x, reference.y, reference.z, reference.z_box), sizes)
        )


def rounding_magnitude(qp, x, y, z, z_box) -> float:
    """A bound on every product summed in the certificate: its sums agree to rounding of this
    whatever their order (chapter 6's ``P`` of norm 1e11 cancels terms of 1e8)."""
    entries = [qp.P, qp.q] + [v for v in (qp.A, qp.b, qp.G, qp.h) if v is not None]
    bounds = [v[np.isfinite(v)] for v in (qp.lb, qp.ub) if v is not None]
    largest = max(float(np.abs(v).max(initial=0.0)) for v in entries + bounds)
    weight = sum(float(np.abs(v).sum()) for v in (x, y, z, z_box) if v is not None)
    return (1.0 + weight) ** 2 * (1.0 + largest)


@pytest.fixture(scope="module")
def problems():
    suite = load_suite("default")
    return [qp for i, qp in enumerate(suite) if i % 3 == 0]


def test_the_compiled_certificate_computes_its_definition(problems):
    rng = np.random.default_rng(0)
    compared = 0
    for qp in problems:
        for x, y, z, z_box in candidates(qp, rng):
            got = compute_certificate(qp, x, y, z, z_box).as_dict()
            tolerance = 1e-14 * rounding_magnitude(qp, x, y, z, z_box)
            for name, expected in certificate_oracle(qp, x, y, z, z_box).items():
                assert got[name] == pytest.approx(expected, rel=1e-11, abs=tolerance), (qp.problem_id, name)
                compared += 1
    assert compared > 1000


def test_a_nan_anywhere_fails_the_certificate(problems):
    qp = next(p for p in problems if p.n_ineq and p.lb is not None)
    reference = compute_reference(qp)
    for field in range(4):
        parts = [np.array(v, dtype=float) for v in (reference.x, reference.y, reference.z, reference.z_box)]
        parts[field][0] = np.nan
        certificate = compute_certificate(qp, *parts)
        assert not certificate.passes(PROFILES["mid"]), field


def test_without_duals_only_the_primal_residual_is_known(problems):
    qp = next(p for p in problems if p.n_ineq and p.n_eq)
    certificate = compute_certificate(qp, compute_reference(qp).x)
    assert certificate.primal_residual <= 1e-6
    assert np.isnan(certificate.dual_residual) and np.isnan(certificate.complementarity)
    assert not certificate.passes(PROFILES["mid"])


@pytest.mark.parametrize("parts", ["none", "eq", "ineq", "box", "all"])
def test_the_compiled_certificate_on_every_combination_of_blocks(parts):
    """Absent equalities, inequalities or box, half-infinite bounds and an empty named block."""
    from qpbench.qp import QP, Constraint

    rng = np.random.default_rng(1)
    n = 4
    P = rng.normal(size=(n, n))
    kwargs: dict = {}
    if parts in ("eq", "all"):
        kwargs["equalities"] = [Constraint("task", rng.normal(size=(2, n)), rng.normal(size=2))]
    if parts in ("ineq", "all"):
        empty = Constraint("empty", np.zeros((0, n)), np.zeros(0))
        kwargs["inequalities"] = [empty, Constraint("rows", rng.normal(size=(3, n)), rng.normal(size=3))]
    if parts in ("box", "all"):
        kwargs.update(lb=np.array([-1.0, -np.inf, -2.0, -np.inf]), ub=np.array([1.0, 3.0, np.inf, np.inf]))
    qp = QP.from_blocks(P @ P.T, rng.normal(size=n), **kwargs)
    sizes = (qp.n, qp.n_eq, qp.n_ineq, qp.n if qp.lb is not None else 0)
    x, y, z, z_box = (rng.normal(size=size) for size in sizes)
    got = compute_certificate(qp, x, y, z, z_box).as_dict()
    tolerance = 1e-14 * rounding_magnitude(qp, x, y, z, z_box)
    for name, expected in certificate_oracle(qp, x, y, z, z_box).items():
        assert got[name] == pytest.approx(expected, rel=1e-11, abs=tolerance), name


def test_the_compiled_judgement_is_the_certificates(problems):
    """``kkt.passes`` on the kernel's terms says what ``Certificate.passes`` says, at every profile
    and under the absolute rule, for every candidate with duals (of convex problems)."""
    from qpbench import kkt
    from qpbench.certificate import kernel_arrays

    rng, judged, passing = np.random.default_rng(3), 0, 0
    profiles = [*PROFILES.values(), PROFILES["mid"].absolute()]
    for qp in (qp for qp in problems if qp.is_convex):
        P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops = kernel_arrays(qp)
        for x, y, z, z_box in candidates(qp, rng):
            terms = kkt.compute_kkt_terms(P, q, A, b, G, h, lb, ub, x, y, z, z_box, qp.lb is not None,
                                          True, True, True, eq_stops, ineq_stops)  # fmt: skip
            certificate = compute_certificate(qp, x, y, z, z_box)
            for profile in profiles:
                limits = np.array([profile.limits()[name] for name in kkt.CHECKED])
                verdict = kkt.passes(*terms, qp.lb is not None, limits, profile.eps_rel)
                assert verdict == certificate.passes(profile), (qp.problem_id, profile.name)
                judged, passing = judged + 1, passing + verdict
    assert judged > 400 and 0 < passing < judged
