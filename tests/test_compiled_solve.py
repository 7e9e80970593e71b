"""Cold solves compiled end to end (:mod:`qpbench.rnn.compiled`) against the Python networks, bit for bit."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qpbench.certificate import kernel_arrays
from qpbench.rnn.array_forms import CH2_FORM, CH4_424_FORM, CH4_FORM, GENERIC_FORM
from qpbench.rnn.compiled import _linear_rate, _network
from qpbench.rnn.compiled_cold import CompiledNetwork
from qpbench.rnn.csr_forms import csr_network
from qpbench.rnn.kernels import to_csr
from qpbench.rnn.saddle import saddle_squares
from qpbench.rnn.static import CHUNK_WORK, FRACTIONS, Budget, RNNSolver
from qpbench.rnn.variants import VARIANTS
from qpbench.suites import load_suite
from qpbench.tolerances import PROFILES
from tests.test_properties import SETTINGS, valid_qps


@pytest.fixture(scope="module")
def problems():
    """Every third default-suite problem of chapters 1 to 5, and chapter 6's first three."""
    suite = load_suite("default")
    return [qp for qp in suite if qp.metadata.chapter != 6][::3] + [qp for qp in suite if qp.metadata.chapter == 6][:3]


def python_path(solver: RNNSolver) -> RNNSolver:
    """The same solver with the compiled path switched off."""
    solver._compiled = lambda qp, profile: None  # type: ignore[method-assign]
    return solver


#: Solvers with an array form, and a status each must give on some problem.
SOLVERS = [
    ("rnn-generic", "anderson", "solved"),
    ("rnn-lvi", "anderson", "solved"),
    ("rnn-lvi", "euler", "solved"),
    ("rnn-generic", "rk4", "solved"),
    ("rnn-ch2-printed", "euler", "solved"),
    ("rnn-ch4-printed", "euler", "solved"),
    ("rnn-ch4-424-printed", "euler", "max_iter"),  # F_3 as printed: no equilibrium is reached
]


@pytest.mark.parametrize(("variant", "method", "status"), SOLVERS)
def test_a_compiled_cold_solve_is_the_python_networks_bit_for_bit(problems, variant, method, status):
    """Same status, reason, iterations and answer bytes on every problem either path applies to,
    at ``mid`` and ``high``."""
    compiled, plain = RNNSolver(variant, method=method), python_path(RNNSolver(variant, method=method))
    statuses, ran_compiled = set(), 0
    for profile in (PROFILES["mid"], PROFILES["high"]):
        for qp in problems:
            if method != "anderson" and qp.metadata.chapter == 6:
                continue  # Euler on chapter 6's stiff networks runs to the budget: slow, and tested elsewhere
            ran_compiled += compiled._compiled(qp, profile) is not None
            mine, theirs = compiled.solve(qp, profile), plain.solve(qp, profile)
            assert (mine.status, mine.reason, mine.iterations) == (theirs.status, theirs.reason, theirs.iterations)
            assert mine.extras == theirs.extras
            for field in ("x", "y", "z", "z_box"):
                a, b = getattr(mine, field), getattr(theirs, field)
                assert (a is None) == (b is None), field
                assert a is None or (a.dtype == b.dtype and a.tobytes() == b.tobytes()), (qp.problem_id, field)
            statuses.add(mine.status.value)
    assert ran_compiled > 10
    assert status in statuses


def test_failing_answers_are_compared_too(problems):
    """A profile whose primal tolerance stops the iteration long before its gap tolerance is met:
    every answer fails the certificate, and the compiled path names the same failing fields."""
    strict = replace(PROFILES["mid"], name="strict-gap", primal=1e-3, gap=1e-15, eps_rel=0.0)
    compiled, plain = RNNSolver("rnn-lvi", method="anderson"), python_path(RNNSolver("rnn-lvi", method="anderson"))
    failing = 0
    for qp in problems:
        mine, theirs = compiled.solve(qp, strict), plain.solve(qp, strict)
        assert (mine.status, mine.reason) == (theirs.status, theirs.reason)
        assert mine.x is None or mine.x.tobytes() == theirs.x.tobytes()
        failing += mine.status.value == "inaccurate"
    assert failing > len(problems) // 2


def test_which_solves_are_compiled(problems):
    mid = PROFILES["mid"]
    ch2 = next(qp for qp in problems if qp.metadata.chapter == 2)
    ch4 = next(qp for qp in problems if qp.metadata.chapter == 4)
    anderson = RNNSolver("rnn-generic", method="anderson")
    assert anderson._compiled(ch4, mid) is not None
    assert anderson._compiled(ch2, mid) is anderson._compiled(ch4, mid)  # one network a profile, for every QP
    assert anderson._compiled(ch4, PROFILES["high"]) is not anderson._compiled(ch4, mid)
    assert RNNSolver("rnn-ch2-printed")._compiled(ch2, mid) is not None
    assert RNNSolver("rnn-ch4-printed")._compiled(ch2, mid) is None  # another chapter's blocks
    assert RNNSolver("rnn-ch4-printed")._compiled(ch4, mid) is not None
    ch3 = next(qp for qp in problems if qp.metadata.chapter == 3)
    assert RNNSolver("rnn-generic-equilibrated")._compiled(ch4, mid) is not None  # on the equilibrated copy
    assert RNNSolver("rnn-ch3-printed")._compiled(ch3, mid) is None  # no array form
    assert RNNSolver("rnn-generic", backend="python")._compiled(ch4, mid) is None
    assert RNNSolver("rnn-generic", method="lsoda")._compiled(ch4, mid) is None
    assert RNNSolver("rnn-generic", history_every=10)._compiled(ch4, mid) is None
    result = RNNSolver("rnn-ch4-printed").solve(ch2, mid)  # the Python builder says why
    assert result.status.value == "unsupported" and "blocks" in result.reason


def test_a_method_that_is_not_compiled_is_refused():
    with pytest.raises(ValueError, match="method: 'lsoda' is not compiled"):
        CompiledNetwork(VARIANTS["rnn-generic"].array_form, "lsoda", PROFILES["mid"])


def test_a_network_on_another_objective_is_not_compiled(problems):
    """The chapter networks' premise is ``P = I``, ``q = 0``: the array form declines otherwise."""
    ch4 = next(qp for qp in problems if qp.metadata.chapter == 4)
    other = ch4.with_values(2.0 * ch4.P, ch4.q, ch4.G, ch4.h, ch4.A, ch4.b, ch4.lb, ch4.ub, ch4.metadata)
    network = CompiledNetwork(VARIANTS["rnn-ch4-printed"].array_form, "euler", PROFILES["mid"])
    assert network.applies_to(other)  # its blocks are chapter 4's: the values decide
    assert network.solve(other, None, 10, 1e5, FRACTIONS, CHUNK_WORK, time.perf_counter()) is None
    assert RNNSolver("rnn-ch4-printed").solve(other, PROFILES["mid"]).status.value == "unsupported"


def test_chapter_twos_array_form_is_its_builders_network_bit_for_bit(problems):
    variant = VARIANTS["rnn-ch2-printed"]
    for qp in (qp for qp in problems if qp.metadata.chapter == 2):
        network = variant.build(qp)
        P, q, A, b, G, h, lb, ub, _, _ = kernel_arrays(qp)
        K, W = np.empty_like(network.K), np.empty((0, 0))
        c, lower, upper = np.empty(network.size), np.empty(network.size), np.empty(network.size)
        assert variant.array_form.fill(P, q, A, b, G, h, lb, ub, K, c, lower, upper, W)
        for mine, builders in ((K, network.K), (c, network.c), (lower, network.lower), (upper, network.upper)):
            assert np.array_equal(mine, builders) and np.array_equal(np.signbit(mine), np.signbit(builders))


def test_compiling_the_kernels_is_not_timed(problems, monkeypatch):
    """A first solve in a fresh environment compiles for about two minutes: that happens before the clock
    starts, so it is no timeout. Here a compilation that takes 0.5 s, and a time limit of 0.3 s."""
    import time

    from qpbench.rnn import static

    def slow_compile():
        time.sleep(0.5)

    monkeypatch.setattr(static, "compile_kernels", slow_compile)
    qp = next(qp for qp in problems if qp.metadata.chapter == 4)
    result = RNNSolver("rnn-generic", method="anderson").solve(qp, replace(PROFILES["mid"], time_limit=0.3))
    assert result.status.value == "solved" and result.wall_time < 0.3


@SETTINGS
@given(valid_qps(), st.sampled_from([("rnn-generic", "anderson"), ("rnn-lvi", "euler"), ("rnn-generic", "rk4")]))
def test_on_random_qps_the_compiled_solve_is_the_python_one(qp, solver):
    """Random convex QPs (empty blocks, infinite bounds, n = 1 included), on a small budget."""
    variant, method = solver
    budget = Budget(max_steps=500)
    compiled = RNNSolver(variant, method=method, budget=budget)
    plain = python_path(RNNSolver(variant, method=method, budget=budget))
    mine, theirs = compiled.solve(qp, PROFILES["mid"]), plain.solve(qp, PROFILES["mid"])
    assert (mine.status, mine.reason, mine.iterations) == (theirs.status, theirs.reason, theirs.iterations)
    for field in ("x", "y", "z", "z_box"):
        a, b = getattr(mine, field), getattr(theirs, field)
        assert (a is None) == (b is None) and (a is None or a.tobytes() == b.tobytes()), field


def test_a_compiled_solve_in_chunks_is_the_same_solve(problems, monkeypatch):
    """The compiled solve returns to Python after each chunk of ``CHUNK_WORK`` multiply-adds, to look at
    the clock, and goes on where it stopped: Euler steps do not see the chunks (same steps, same answer
    bytes), and a time limit passed stops the solve between two chunks."""
    from qpbench.rnn import static

    qp = next(qp for qp in problems if qp.metadata.chapter == 4)
    solver = RNNSolver("rnn-lvi", method="euler")
    whole = solver.solve(qp, PROFILES["mid"])
    monkeypatch.setattr(static, "CHUNK_WORK", 1.0)  # chunks of the least, 100 steps
    chunked = solver.solve(qp, PROFILES["mid"])
    assert whole.iterations > 300  # several chunks
    assert (chunked.status, chunked.iterations, chunked.extras) == (whole.status, whole.iterations, whole.extras)
    assert chunked.x.tobytes() == whole.x.tobytes() and chunked.y.tobytes() == whole.y.tobytes()
    stopped = solver.solve(qp, replace(PROFILES["mid"], time_limit=1e-9))
    assert stopped.status.value == "timeout" and stopped.iterations == 100, stopped.reason
    assert "stopped at the time limit" in stopped.reason


def _dense_network_read_back(form: int, arrays: tuple) -> tuple:
    """What a tracking tick computed before :func:`~qpbench.rnn.csr_forms.csr_network`: the dense ``K``
    read back into sparse rows, ``c``, the box and the saddle test on ``K - I``."""
    applies, K, W, c, lower, upper = _network(form, False, *arrays)
    return applies, to_csr(K), c, lower, upper, saddle_squares(_linear_rate(K, W, False), arrays[1].shape[0])


def _assert_same_network(form: int, arrays: tuple) -> bool:
    """``csr_network`` against the dense path, byte for byte where the tick reads it; returns whether it applies."""
    mine, dense = csr_network(form, *arrays), _dense_network_read_back(form, arrays)
    assert mine[0] == dense[0]
    if mine[0]:
        for a, b in zip(mine[1], dense[1]):  # the sparse rows: positions and entries
            assert a.tobytes() == b.tobytes()
        assert mine[5].tobytes() == dense[5].tobytes()  # the saddle test and B B^T's eigenvalues
        if mine[5].shape[0]:  # c and the box, where the tick iterates
            assert all(a.tobytes() == b.tobytes() for a, b in zip(mine[2:5], dense[2:5]))
    return bool(mine[0])


FORMS_WITHOUT_W = (GENERIC_FORM, CH2_FORM, CH4_FORM, CH4_424_FORM)


def test_the_sparse_network_is_the_dense_one_read_back(problems):
    """On the suite's QPs, and on rows with zeros of both signs, chapter 2's network with inequality
    rows (zero rows: no saddle) and an objective the chapters' networks do not take."""
    applied = 0
    for qp in problems:
        arrays = kernel_arrays(qp)[:8]
        applied += sum(_assert_same_network(form, arrays) for form in FORMS_WITHOUT_W)
    assert applied > len(problems)
    A, G = np.array([[0.5, -0.0, 0.0]]), np.array([[-0.0, 2.0, 0.0], [1.0, 0.0, -3.0]])
    mvn = (np.eye(3), np.zeros(3), A, np.ones(1), G, np.ones(2), np.empty(0), np.empty(0))
    for form in FORMS_WITHOUT_W:
        assert _assert_same_network(form, mvn)
    assert csr_network(CH2_FORM, *mvn)[5].shape == (0,)  # G's multipliers are zero rows of K
    assert csr_network(CH4_FORM, *mvn)[5].shape == (3,)
    other = (2.0 * np.eye(3), *mvn[1:])
    assert not _assert_same_network(CH4_FORM, other) and _assert_same_network(GENERIC_FORM, other)


@SETTINGS
@given(valid_qps(), st.sampled_from(FORMS_WITHOUT_W), st.booleans())
def test_on_random_qps_the_sparse_network_is_the_dense_one(qp, form, mvn):
    """Random QPs (empty blocks, n = 1) with their own objective or ``P = I, q = 0``."""
    arrays = kernel_arrays(qp)[:8]
    if mvn:
        arrays = (np.eye(qp.n), np.zeros(qp.n), *arrays[2:])
    _assert_same_network(form, arrays)
