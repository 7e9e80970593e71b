"""The canonical QP of qpbench, with named constraint blocks and book metadata.

.. math::

    \\min_x \\tfrac12 x^T P x + q^T x \\quad
    \\text{s.t.}\\quad G x \\le h,\\; A x = b,\\; lb \\le x \\le ub

``x`` is the joint-velocity command (rad/s). Duals follow qpsolvers (SPEC Sect. 2):
``P x + q + A^T y + G^T z + z_box = 0``, ``z >= 0``, ``z_box < 0`` on an active lower bound and
``> 0`` on an active upper bound.

One QP is one problem for every consumer: ``P`` is stored as its symmetric part (the objective
``x^T P x`` only sees that part; the asymmetry given is kept in :attr:`QP.P_asymmetry` for the
diagnostics), and every array is read-only, so no solver can change the problem that the
certificate and the next solver see.
"""

from __future__ import annotations

import functools
import hashlib
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Literal

import numpy as np
import qpsolvers

from .exceptions import ProblemError
from .tolerances import CHECKS
from .validation import MAX_MAGNITUDE, as_matrix, as_vector, check_bounds, check_finite

BlockKind = Literal["eq", "ineq"]

_SAME_LAYOUT: ContextVar[bool] = ContextVar("qpbench_same_layout", default=False)
#: What a problem identifier may not hold: it names files and table rows, one line each.
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


@contextmanager
def same_layout() -> Iterator[None]:
    """Build QPs of an already validated layout: inside the block, :meth:`QP.from_blocks` does not
    re-check shapes and block layout (a closed loop validates its first tick's QP, then builds the
    same structure every tick). Values are still checked: a NaN, an infinity or a crossed box
    goes through the full checks and raises their :class:`~qpbench.exceptions.ProblemError`."""
    token = _SAME_LAYOUT.set(True)
    try:
        yield
    finally:
        _SAME_LAYOUT.reset(token)


@dataclass(frozen=True)
class Block:
    """A named range of constraint rows.

    Attributes
    ----------
    name :
        Block name, e.g. ``task`` or ``obstacle``; unique within its kind.
    kind :
        ``eq`` (rows of ``A``) or ``ineq`` (rows of ``G``).
    start, stop :
        Row range ``[start, stop)`` in ``A`` or ``G``.
    equation :
        Book equation the rows come from, e.g. ``"(4.11b)"``.
    """

    name: str
    kind: BlockKind
    start: int
    stop: int
    equation: str = ""

    @property
    def rows(self) -> slice:
        """Row slice of this block."""
        return slice(self.start, self.stop)

    @property
    def size(self) -> int:
        """Number of rows."""
        return self.stop - self.start


@dataclass(frozen=True)
class Metadata:
    """Where a QP comes from.

    Attributes
    ----------
    problem_id :
        Unique identifier within a suite, e.g. ``ch4-single-obstacle-t03.000``.
    chapter :
        Book chapter (1-6), ``None`` for problems from elsewhere.
    scenario :
        Scenario the state was taken from (``random`` for sampled states).
    theta :
        Joint angles of the state (rad), if any.
    t :
        Scenario time of the state (s), if any.
    equations :
        Book equations of the formulation.
    description :
        One-line human-readable description.
    """

    problem_id: str = "qp"
    chapter: int | None = None
    scenario: str = ""
    theta: tuple[float, ...] | Sequence[float] | np.ndarray | None = None  # stored as a tuple
    t: float | None = None
    equations: tuple[str, ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.problem_id, str) or not self.problem_id or _CONTROL.search(self.problem_id):
            raise ProblemError(
                "metadata.problem_id",
                f"is {self.problem_id!r}; expected a non-empty name without control characters (NUL, newline, tab)",
            )
        # Any sequence or array of angles is stored as a tuple of floats (hashable, JSON-friendly).
        if self.theta is not None:
            object.__setattr__(self, "theta", tuple(np.asarray(self.theta, dtype=float).tolist()))
        if self.t is not None:
            object.__setattr__(self, "t", float(self.t))
        object.__setattr__(self, "equations", tuple(self.equations))


@dataclass(frozen=True)
class Constraint:
    """One named block of rows given to :meth:`QP.from_blocks`: ``M x (<= or =) v``."""

    name: str
    M: np.ndarray
    v: np.ndarray
    equation: str = ""


class QP:
    """Validated canonical QP with named blocks.

    Parameters
    ----------
    P : (n, n)
        Cost matrix; its symmetric part ``(P + P^T) / 2`` is stored (positive semidefinite
        expected: diagnosed, not enforced, see :attr:`is_convex`).
    q : (n,)
        Cost vector.
    G, h : (m_i, n), (m_i,)
        Inequalities ``G x <= h`` (``None`` for none).
    A, b : (m_e, n), (m_e,)
        Equalities ``A x = b`` (``None`` for none).
    lb, ub : (n,)
        Box bounds, may be infinite (``None`` for none).
    eq_blocks, ineq_blocks :
        Named row ranges covering ``A`` and ``G`` in order; default one block each
        (``eq`` / ``ineq``).
    box_name :
        Name of the box (e.g. ``escape_velocity``).
    box_equation :
        Book equation of the box.
    metadata :
        Problem id, chapter, state and book references.

    Raises
    ------
    ProblemError
        On a shape mismatch, NaN anywhere, inf outside ``lb``/``ub``, ``lb > ub`` or blocks
        that do not cover the rows.

    Notes
    -----
    A QP is immutable: its arrays are read-only copies and its attributes cannot be rebound.
    A solver that needs to write takes a copy (:meth:`to_qpsolvers` gives one).
    """

    P: np.ndarray
    P_asymmetry: float
    q: np.ndarray
    G: np.ndarray | None
    h: np.ndarray | None
    A: np.ndarray | None
    b: np.ndarray | None
    lb: np.ndarray | None
    ub: np.ndarray | None
    eq_blocks: tuple[Block, ...]
    ineq_blocks: tuple[Block, ...]
    box_name: str
    box_equation: str
    metadata: Metadata

    def __init__(
        self,
        P: np.ndarray,
        q: np.ndarray,
        G: np.ndarray | None = None,
        h: np.ndarray | None = None,
        A: np.ndarray | None = None,
        b: np.ndarray | None = None,
        lb: np.ndarray | None = None,
        ub: np.ndarray | None = None,
        *,
        eq_blocks: Sequence[Block] | None = None,
        ineq_blocks: Sequence[Block] | None = None,
        box_name: str = "box",
        box_equation: str = "",
        metadata: Metadata | None = None,
    ) -> None:
        if (
            _SAME_LAYOUT.get()
            and eq_blocks is not None
            and ineq_blocks is not None
            and plain_values(P, q, G, h, A, b, lb, ub)
        ):
            self._set_fields(
                P, q, G, h, A, b, lb, ub, tuple(eq_blocks), tuple(ineq_blocks), box_name, box_equation, metadata
            )
            return
        q = as_vector(q, "q")
        n = q.shape[0]
        if n == 0:
            raise ProblemError("q", "expected at least one variable, got shape (0,)")
        P = as_matrix(P, "P", n, n)
        G, h = _pair(G, h, "G", "h", n)
        A, b = _pair(A, b, "A", "b", n)
        for name, value in (("P", P), ("q", q), ("G", G), ("h", h), ("A", A), ("b", b)):
            if value is not None:
                check_finite(value, name)
        lb, ub = _box(lb, ub, n)
        eq_blocks, ineq_blocks = _blocks(eq_blocks, "eq", A), _blocks(ineq_blocks, "ineq", G)
        self._set_fields(P, q, G, h, A, b, lb, ub, eq_blocks, ineq_blocks, box_name, box_equation, metadata)

    def _set_fields(self, P, q, G, h, A, b, lb, ub, eq_blocks, ineq_blocks, box_name, box_equation, metadata) -> None:
        """Store the checked fields: ``P`` symmetrized, every array a read-only copy."""
        P_asymmetry = float(np.abs(P - P.T).max())
        fields = {
            "P_asymmetry": P_asymmetry,
            "P": P if P_asymmetry == 0.0 else 0.5 * (P + P.T),  # (P + P^T) / 2 is P, bit for bit
            "q": q,
            "G": G,
            "h": h,
            "A": A,
            "b": b,
            "lb": lb,
            "ub": ub,
            "eq_blocks": eq_blocks,
            "ineq_blocks": ineq_blocks,
            "box_name": box_name,
            "box_equation": box_equation,
            "metadata": metadata if metadata is not None else Metadata(),
        }
        for name, value in fields.items():
            if isinstance(value, np.ndarray):
                value = np.array(value, dtype=float)  # a copy the caller cannot reach
                value.flags.writeable = False
                fields[name] = value
        self.__dict__.update(fields)  # past the immutability guard of __setattr__

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"QP is immutable: cannot set '{name}' (build a new QP instead)")

    def __setstate__(self, state: dict) -> None:
        """Unpickling (a worker process) keeps the arrays read-only."""
        for value in state.values():
            if isinstance(value, np.ndarray):
                value.flags.writeable = False
        self.__dict__.update(state)

    @classmethod
    def from_blocks(
        cls,
        P: np.ndarray,
        q: np.ndarray,
        *,
        equalities: Sequence[Constraint] = (),
        inequalities: Sequence[Constraint] = (),
        lb: np.ndarray | None = None,
        ub: np.ndarray | None = None,
        box_name: str = "box",
        box_equation: str = "",
        metadata: Metadata | None = None,
    ) -> QP:
        """Stack named constraint blocks into a QP (empty blocks are kept, with zero rows)."""
        n = np.asarray(q).shape[0]
        stack = _stack_same_layout if _SAME_LAYOUT.get() else _stack
        A, b, eq_blocks = stack(equalities, "eq", n)
        G, h, ineq_blocks = stack(inequalities, "ineq", n)
        return cls(
            P,
            q,
            G,
            h,
            A,
            b,
            lb,
            ub,
            eq_blocks=eq_blocks,
            ineq_blocks=ineq_blocks,
            box_name=box_name,
            box_equation=box_equation,
            metadata=metadata,
        )

    @property
    def n(self) -> int:
        """Number of variables."""
        return self.q.shape[0]

    @property
    def n_eq(self) -> int:
        """Number of equality rows."""
        return 0 if self.A is None else self.A.shape[0]

    @property
    def n_ineq(self) -> int:
        """Number of inequality rows."""
        return 0 if self.G is None else self.G.shape[0]

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(A, b)``, or ``None`` without equality rows (``A`` and ``b`` are given together)."""
        return None if self.A is None or self.b is None else (self.A, self.b)

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(G, h)``, or ``None`` without inequality rows (``G`` and ``h`` are given together)."""
        return None if self.G is None or self.h is None else (self.G, self.h)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(lb, ub)``, or ``None`` without a box (a box has both, possibly infinite)."""
        return None if self.lb is None or self.ub is None else (self.lb, self.ub)

    @property
    def problem_id(self) -> str:
        """Identifier of the problem (from its metadata)."""
        return self.metadata.problem_id

    @property
    def blocks(self) -> tuple[Block, ...]:
        """All named row blocks, equalities first."""
        return self.eq_blocks + self.ineq_blocks

    def block(self, name: str) -> Block:
        """Return the block called ``name``."""
        for block in self.blocks:
            if block.name == name:
                return block
        raise ProblemError("blocks", f"no block named '{name}' (have {[b.name for b in self.blocks]})")

    def objective(self, x: np.ndarray) -> float:
        """Objective value ``1/2 x^T P x + q^T x``."""
        return float(0.5 * x @ self.P @ x + self.q @ x)

    @cached_property
    def P_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``P`` (symmetric), ascending (read-only)."""
        eigenvalues = np.linalg.eigvalsh(self.P)
        eigenvalues.flags.writeable = False
        return eigenvalues

    @cached_property
    def P_norm(self) -> float:
        """``max(||P||_2, 1)``: the scale of the objective's curvature."""
        return max(float(np.max(np.abs(self.P_eigenvalues))), 1.0)

    @cached_property
    def psd_tolerance(self) -> float:
        """Eigenvalues of ``P`` within this of zero count as zero: ``CHECKS["psd_relative"] * max(||P||_2, 1)``.

        Relative to ``||P||``, since eigenvalues carry rounding of that size: ``-2.7e-5`` on a
        matrix of norm ``1e6`` is a zero eigenvalue (chapter 6's ``2 (AJ)^T AJ``), not a negative one.
        """
        return CHECKS["psd_relative"] * self.P_norm

    @cached_property
    def is_convex(self) -> bool:
        """Whether ``P`` is positive semidefinite (up to :attr:`psd_tolerance`).

        An answer to a non-convex QP is at best a KKT point: qpbench never certifies it as
        optimal, and never takes it as a reference.
        """
        return bool(self.P_eigenvalues[0] >= -self.psd_tolerance)

    @cached_property
    def is_strictly_convex(self) -> bool:
        """Whether ``P`` is positive definite (up to :attr:`psd_tolerance`): a unique optimum if feasible."""
        return bool(self.P_eigenvalues[0] > self.psd_tolerance)

    @cached_property
    def content_hash(self) -> str:
        """SHA-256 (hex, 16 digits) of the arrays and blocks: two QPs with one hash are one problem."""
        digest = hashlib.sha256()
        for name in ("P", "q", "G", "h", "A", "b", "lb", "ub"):
            value = getattr(self, name)
            digest.update(name.encode())
            if value is not None:
                digest.update(str(value.shape).encode())
                digest.update(np.ascontiguousarray(value).tobytes())
        digest.update(repr((self.eq_blocks, self.ineq_blocks, self.box_name)).encode())
        return digest.hexdigest()[:16]

    def with_metadata(self, **changes: object) -> QP:
        """The same problem with some fields of its metadata changed (``problem_id="..."``)."""
        return QP(
            self.P,
            self.q,
            self.G,
            self.h,
            self.A,
            self.b,
            self.lb,
            self.ub,
            eq_blocks=self.eq_blocks,
            ineq_blocks=self.ineq_blocks,
            box_name=self.box_name,
            box_equation=self.box_equation,
            metadata=replace(self.metadata, **changes),  # type: ignore[arg-type]
        )

    def with_values(self, P, q, G, h, A, b, lb, ub, metadata: Metadata, plain: bool = False) -> QP:
        """A QP of this one's layout (blocks, box name) with new arrays of the same shapes: a closed
        loop's next tick.

        Built in :func:`same_layout`, so the values are checked, unless ``plain`` says the caller has
        checked them as :func:`plain_values` does (a tick engine's
        :meth:`~qpbench.problems.loop.tick_engine.TickEngine.is_plain`). Where ``P`` is this QP's, bit for
        bit, what is computed from ``P`` alone (:data:`P_FACTS`) is carried over.
        """
        same_P = np.array_equal(P, self.P)
        if plain:
            qp = QP.__new__(QP)
            qp._set_fields(self.P if same_P else P, q, G, h, A, b, lb, ub, self.eq_blocks, self.ineq_blocks,
                           self.box_name, self.box_equation, metadata)  # fmt: skip
        else:
            with same_layout():
                qp = QP(P, q, G, h, A, b, lb, ub, eq_blocks=self.eq_blocks, ineq_blocks=self.ineq_blocks,
                        box_name=self.box_name, box_equation=self.box_equation, metadata=metadata)  # fmt: skip
        if same_P:
            qp.__dict__.update({name: getattr(self, name) for name in P_FACTS})  # cached_property's store
        return qp

    def to_qpsolvers(self) -> qpsolvers.Problem:
        """Return the same QP as a :class:`qpsolvers.Problem` (dense, writable copies of the arrays)."""

        def copy(v: np.ndarray | None) -> np.ndarray | None:
            return None if v is None else v.copy()

        return qpsolvers.Problem(
            self.P.copy(),
            self.q.copy(),
            copy(self.G),
            copy(self.h),
            copy(self.A),
            copy(self.b),
            copy(self.lb),
            copy(self.ub),
        )

    def __repr__(self) -> str:
        blocks = ", ".join(f"{b.name}[{b.kind}:{b.size}]" for b in self.blocks)
        return f"QP({self.problem_id!r}, n={self.n}, blocks=({blocks}), box={self.box_name!r})"


#: The properties of a QP computed from ``P`` alone (:meth:`QP.with_values` carries them over).
P_FACTS = ("P_eigenvalues", "P_norm", "psd_tolerance", "is_convex", "is_strictly_convex")


def _pair(M, v, name_M: str, name_v: str, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    if M is None and v is None:
        return None, None
    if M is None or v is None:
        missing = name_M if M is None else name_v
        raise ProblemError(missing, f"is None while {name_v if M is None else name_M} is given")
    v = as_vector(np.atleast_1d(v), name_v)
    M = as_matrix(M, name_M, v.shape[0], n)
    if v.shape[0] == 0:
        return None, None
    return M, v


def _box(lb, ub, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    if lb is None and ub is None:
        return None, None
    lb = np.full(n, -np.inf) if lb is None else as_vector(lb, "lb", n)
    ub = np.full(n, np.inf) if ub is None else as_vector(ub, "ub", n)
    check_bounds(lb, ub)
    return lb, ub


def _blocks(blocks: Sequence[Block] | None, kind: BlockKind, M: np.ndarray | None) -> tuple[Block, ...]:
    rows = 0 if M is None else M.shape[0]
    field_name = f"{kind}_blocks"
    if blocks is None:
        return (Block(kind, kind, 0, rows),) if rows else ()
    blocks = tuple(blocks)
    names = [block.name for block in blocks]
    if len(set(names)) != len(names):
        raise ProblemError(field_name, f"block names must be unique, got {names}")
    start = 0
    for block in blocks:
        if block.kind != kind or block.start != start or block.stop < block.start:
            raise ProblemError(
                field_name,
                f"block '{block.name}' must be a '{kind}' block starting at row {start}, "
                f"got kind '{block.kind}' rows [{block.start}, {block.stop})",
            )
        start = block.stop
    if start != rows:
        raise ProblemError(field_name, f"blocks cover {start} rows, the matrix has {rows}")
    return blocks


def plain_values(P, q, G, h, A, b, lb, ub) -> bool:
    """Whether the arrays of a same-layout build need none of the value checks: finite entries
    within :data:`~qpbench.validation.MAX_MAGNITUDE`, a box without NaN and not crossed."""
    values = [np.ravel(value) for value in (P, q, G, h, A, b) if value is not None]
    if not np.abs(np.concatenate(values)).max(initial=0.0) <= MAX_MAGNITUDE:
        return False
    if lb is None or ub is None:
        return lb is None and ub is None
    # ub - lb >= 0 fails on a crossed box, a NaN, lb = +inf and ub = -inf (inf - inf is NaN).
    return bool((ub - lb >= 0.0).all())


def _stack_same_layout(constraints: Sequence[Constraint], kind: BlockKind, n: int):
    """:func:`_stack` for a layout already validated (:func:`same_layout`): no shape checks."""
    blocks = _layout(kind, tuple((c.name, np.size(c.v), c.equation) for c in constraints))
    if not blocks or blocks[-1].stop == 0:
        return None, None, blocks
    if len(constraints) == 1:  # QP copies what it keeps: no stacking needed
        return np.reshape(constraints[0].M, (-1, n)), np.atleast_1d(constraints[0].v), blocks
    M = np.vstack([np.reshape(c.M, (-1, n)) for c in constraints])
    v = np.concatenate([np.atleast_1d(c.v) for c in constraints]).astype(float, copy=False)
    return M, v, blocks


@functools.lru_cache(maxsize=1024)
def _layout(kind: BlockKind, sizes: tuple[tuple[str, int, str], ...]) -> tuple[Block, ...]:
    """The blocks of ``(name, rows, equation)`` in order (a closed loop asks for one layout every tick)."""
    blocks, start = [], 0
    for name, rows, equation in sizes:
        blocks.append(Block(name, kind, start, start + rows, equation))
        start += rows
    return tuple(blocks)


def _stack(constraints: Sequence[Constraint], kind: BlockKind, n: int):
    blocks, rows, start = [], [], 0
    for c in constraints:
        v = as_vector(np.atleast_1d(c.v), f"{c.name}.v")
        M = as_matrix(c.M, f"{c.name}.M", v.shape[0], n)
        blocks.append(Block(c.name, kind, start, start + v.shape[0], c.equation))
        rows.append((M, v))
        start += v.shape[0]
    if start == 0:
        return None, None, tuple(blocks)
    M = np.vstack([m for m, _ in rows])
    v = np.concatenate([v for _, v in rows])
    return M, v, tuple(blocks)
