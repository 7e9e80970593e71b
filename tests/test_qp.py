"""The QP object: validation errors name the field and shape; blocks; conversions."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from qpbench.exceptions import ProblemError, QPBenchError
from qpbench.qp import QP, Block, Constraint, Metadata


def test_problem_error_is_a_qpbench_error():
    assert issubclass(ProblemError, QPBenchError)


@pytest.mark.parametrize(
    "kwargs, field, text",
    [
        ({"P": np.eye(2)}, "P", "expected shape (3, 3)"),
        ({"G": np.ones((1, 2)), "h": np.ones(1)}, "G", "expected shape (1, 3)"),
        ({"A": np.ones((2, 3)), "b": np.ones(1)}, "A", "expected shape (1, 3)"),
        ({"lb": np.zeros(2)}, "lb", "expected shape (3,)"),
        ({"q": np.array([0.0, np.nan, 0.0])}, "q", "NaN"),
        ({"G": np.array([[np.inf, 0, 0]]), "h": np.ones(1)}, "G", "inf"),
        ({"h": None, "G": np.ones((1, 3))}, "h", "None"),
        ({"lb": np.array([0.0, 2.0, 0.0]), "ub": np.ones(3)}, "lb", "lb > ub at indices [1]"),
        ({"lb": np.array([np.inf, 0.0, 0.0])}, "lb", "+inf"),
        ({"ub": np.array([-np.inf, 0.0, 0.0])}, "ub", "-inf"),
    ],
)
def test_validation_names_field(kwargs, field, text):
    args = {"P": np.eye(3), "q": np.zeros(3)}
    args.update(kwargs)
    with pytest.raises(ProblemError) as info:
        QP(**args)
    assert info.value.field == field
    assert text in str(info.value)


def test_infinite_bounds_are_allowed():
    qp = QP(np.eye(2), np.zeros(2), lb=np.array([-np.inf, 0.0]), ub=np.array([1.0, np.inf]))
    assert qp.lb[0] == -np.inf and qp.ub[1] == np.inf


def test_blocks_must_cover_rows():
    G = np.ones((3, 2))
    with pytest.raises(ProblemError, match="cover 2 rows"):
        QP(np.eye(2), np.zeros(2), G, np.ones(3), ineq_blocks=[Block("a", "ineq", 0, 2)])
    with pytest.raises(ProblemError, match="unique"):
        QP(np.eye(2), np.zeros(2), G, np.ones(3), ineq_blocks=[Block("a", "ineq", 0, 1), Block("a", "ineq", 1, 3)])


def test_from_blocks_stacks_named_rows(small_qp):
    assert [b.name for b in small_qp.blocks] == ["task", "obstacle"]
    assert small_qp.block("obstacle").rows == slice(0, 1)
    assert small_qp.n_eq == 1 and small_qp.n_ineq == 1
    with pytest.raises(ProblemError, match="no block named"):
        small_qp.block("contact")


def test_empty_block_keeps_its_name():
    qp = QP.from_blocks(np.eye(2), np.zeros(2), inequalities=[Constraint("obstacle", np.zeros((0, 2)), np.zeros(0))])
    assert qp.G is None and qp.ineq_blocks[0].name == "obstacle" and qp.ineq_blocks[0].size == 0


def test_to_qpsolvers_solves_the_same_problem(small_qp):
    problem = small_qp.to_qpsolvers()
    solution = qpsolvers.solve_problem(problem, solver="quadprog")
    assert solution.found
    assert np.allclose(problem.P, small_qp.P) and np.allclose(problem.A, small_qp.A)


def test_with_metadata_is_the_same_problem_under_another_id(small_qp):
    renamed = small_qp.with_metadata(problem_id="renamed", chapter=4)
    assert renamed.problem_id == "renamed" and renamed.metadata.chapter == 4
    assert small_qp.problem_id == "small"  # the original is untouched (immutable)
    assert [b.name for b in renamed.blocks] == [b.name for b in small_qp.blocks]
    for name in ("P", "q", "G", "h", "A", "b", "lb", "ub"):
        assert np.array_equal(getattr(renamed, name), getattr(small_qp, name))


def test_with_values_keeps_the_layout_checks_values_and_carries_only_ps_facts(small_qp):
    arrays = {name: np.array(getattr(small_qp, name)) for name in ("P", "q", "G", "h", "A", "b", "lb", "ub")}
    arrays["b"] = np.array([0.3])
    metadata = Metadata(problem_id="next", t=0.001)
    nxt = small_qp.with_values(**arrays, metadata=metadata)
    assert nxt.blocks == small_qp.blocks and nxt.box_name == small_qp.box_name and nxt.b[0] == 0.3
    assert nxt.problem_id == "next" and not nxt.b.flags.writeable
    assert nxt.__dict__["P_norm"] == small_qp.P_norm  # carried: the same P
    arrays["P"] = 2.0 * np.eye(3)
    scaled = small_qp.with_values(**arrays, metadata=metadata)
    assert "P_norm" not in scaled.__dict__ and scaled.P_norm == 2.0  # computed from its own P
    arrays["h"] = np.array([np.nan])
    with pytest.raises(ProblemError, match="NaN"):
        small_qp.with_values(**arrays, metadata=metadata)
