"""Property-based tests (hypothesis): random and hostile QPs and files never give an untyped exception."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from qpbench.certificate import compute_certificate
from qpbench.cli import main
from qpbench.diagnostics import compute_diagnostics
from qpbench.exceptions import QPBenchError
from qpbench.io import load_mat, load_qp, save_mat, save_qp
from qpbench.qp import QP
from qpbench.tolerances import PROFILES

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
#: Any float a hostile file can hold, the special values included.
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, width=64)
#: Floats of a sane problem.
SANE_FLOAT = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False, width=64)


def _array(shape, elements=ANY_FLOAT):
    return arrays(np.float64, shape, elements=elements)


@st.composite
def hostile_qp_arguments(draw):
    """Arrays of random, often inconsistent shapes and values."""
    n = draw(st.integers(0, 4))
    shape = lambda: draw(st.tuples(st.integers(0, 4), st.integers(0, 4)))  # noqa: E731
    vector = lambda: draw(_array(draw(st.integers(0, 4))))  # noqa: E731
    return {
        "P": draw(_array(shape())),
        "q": draw(_array(n)),
        "G": draw(st.none() | _array(shape())),
        "h": draw(st.none()) if draw(st.booleans()) else vector(),
        "A": draw(st.none() | _array(shape())),
        "b": draw(st.none()) if draw(st.booleans()) else vector(),
        "lb": draw(st.none() | _array(n)),
        "ub": draw(st.none() | _array(n)),
    }


@st.composite
def valid_qps(draw):
    """Well-formed QPs: PSD ``P``, some rows, a box that may be infinite."""
    n = draw(st.integers(1, 4))
    M = draw(_array((n, n), SANE_FLOAT))
    m_i, m_e = draw(st.integers(0, 3)), draw(st.integers(0, 2))
    lb = draw(_array(n, st.floats(-10, 0, width=64) | st.just(-np.inf)))
    return QP(
        M @ M.T,
        draw(_array(n, SANE_FLOAT)),
        draw(_array((m_i, n), SANE_FLOAT)),
        draw(_array(m_i, SANE_FLOAT)),
        draw(_array((m_e, n), SANE_FLOAT)),
        draw(_array(m_e, SANE_FLOAT)),
        lb,
        np.where(np.isfinite(lb), lb + 20.0, np.inf),
    )


@SETTINGS
@given(hostile_qp_arguments())
def test_validation_accepts_or_raises_a_typed_error(arguments):
    try:
        qp = QP(**arguments)
    except QPBenchError:
        return
    assert np.isfinite(qp.P).all() and qp.P.flags.writeable is False


@SETTINGS
@given(valid_qps(), st.data())
def test_certificate_and_diagnostics_never_raise_untyped(qp, data):
    compute_diagnostics(qp)
    sizes = {"x": qp.n, "y": qp.n_eq, "z": qp.n_ineq, "z_box": qp.n}
    candidate = {}
    for name, size in sizes.items():
        wrong = data.draw(st.booleans())
        candidate[name] = data.draw(_array(size + (1 if wrong else 0)))
    try:
        cert = compute_certificate(qp, **candidate)
    except QPBenchError:
        return
    violations = cert.violations(PROFILES["mid"])
    assert cert.passes(PROFILES["mid"]) == (not violations)


@SETTINGS
@given(valid_qps())
def test_npz_and_mat_round_trips_are_exact(tmp_path_factory, qp):
    directory = tmp_path_factory.mktemp("round")
    for save, load, suffix in ((save_qp, load_qp, ".npz"), (save_mat, load_mat, ".mat")):
        back = load(save(qp, directory / f"p{suffix}"))
        infinite_box = qp.lb is not None and np.isneginf(qp.lb).all() and np.isposinf(qp.ub).all()
        for key in ("P", "q", "G", "h", "A", "b", "lb", "ub"):
            ours, theirs = getattr(qp, key), getattr(back, key)
            if key in ("lb", "ub") and infinite_box:
                ours = None  # documented: an infinite box is stored, and reads back, as no box
            assert (ours is None) == (theirs is None), key
            if ours is not None:
                assert np.array_equal(ours, theirs), key
        assert back.blocks == qp.blocks and back.metadata == qp.metadata
        assert infinite_box or back.content_hash == qp.content_hash


@SETTINGS
@given(st.binary(max_size=600))
def test_random_bytes_as_a_problem_file_are_a_typed_error(tmp_path_factory, content):
    path = tmp_path_factory.mktemp("bytes") / "random.npz"
    path.write_bytes(content)
    try:
        load_qp(path)
    except QPBenchError:
        pass


@settings(max_examples=8, deadline=None)
@given(valid_qps())
def test_show_answers_every_valid_problem(tmp_path_factory, qp):
    path = save_qp(qp, tmp_path_factory.mktemp("show") / "p.npz")
    assert main(["show", str(path)]) == 0
