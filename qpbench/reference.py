"""Reference optimum of a QP: an answer two solver families agree on, polished on its active set.

A single solver that passes the ``high`` certificate can still land 1e-6 to 1e-5 away from
the optimum on a degenerate QP (weakly active rows: interior-point solvers stop inside). The
reference is therefore

1. solved at ``high`` by the reference solvers in turn (:data:`REFERENCE_SOLVERS`);
2. each certified answer is *polished*: the rows and bounds it leaves active are made
   equalities and the KKT system is solved once (least squares, for dependent rows); the
   polished answer replaces the solver's when it passes ``high`` too;
3. the reference is the first answer that another certified answer of a *different family*
   (active-set, interior-point, ADMM/proximal: :data:`~qpbench.solvers.FAMILIES`) lies within
   ``high``'s distance of. Certified answers of different families that disagree mean the
   optimum is not unique or is ill-conditioned; answers that agree are a unique optimum only
   where ``P`` is positive definite on the null space of the active constraints
   (:func:`is_strict_minimum`: solvers with a proximal term agree on one point of a set of
   optima too). Where :attr:`Reference.unique` is ``False`` solvers are judged by certificate
   and objective gap, not by distance.

A non-convex QP has no reference (a KKT point need not be the minimum). References are cached
on disk (:func:`qpbench.cache.cache_dir`) by the problem's content hash and the solvers'
versions, with their duals and provenance.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, replace
from functools import cache
from pathlib import Path

import numpy as np
from scipy.linalg import null_space

from .cache import cache_dir, write_atomically
from .certificate import absent_as_empty, compute_certificate
from .qp import QP
from .solvers import get_solver, reference_backends
from .solvers.qpsolvers_backend import FAMILIES
from .tolerances import CHECKS, PROFILES

#: Solvers tried for the reference, in order (exact active-set first, then one of each family).
REFERENCE_SOLVERS = ("daqp", "proxqp", "clarabel", "piqp", "quadprog", "osqp")
#: Changes whenever the way a reference is obtained changes (part of the cache key).
REFERENCE_VERSION = 4

_MEMORY: dict[str, Reference] = {}


@dataclass(frozen=True)
class Reference:
    """Reference answer of one problem, and how it was obtained.

    Attributes
    ----------
    x, y, z, z_box :
        The reference answer (qpsolvers' dual convention; the multipliers of a block the QP
        does not have are empty arrays, :func:`~qpbench.certificate.absent_as_empty`); ``x`` is
        ``None`` when no solver found a solution (or the QP is not convex).
    solver :
        Whose answer it is (``daqp``); ``+polish`` when the active-set polish improved it.
    certified :
        Whether it passes the ``high`` certificate (else: the answer with the smallest KKT error).
    status :
        One line: how it was obtained, or why there is none.
    agreed_by :
        Certified solvers whose answers lie within ``high``'s distance of ``x``.
    unique :
        Whether two solver families agree on ``x`` and it is a strict minimum (``False``: not
        unique, ill-conditioned, or only one family certified an answer).
    """

    x: np.ndarray | None
    solver: str
    certified: bool
    status: str
    y: np.ndarray | None = None
    z: np.ndarray | None = None
    z_box: np.ndarray | None = None
    agreed_by: tuple[str, ...] = ()
    unique: bool = False
    answers: dict[str, str] = field(default_factory=dict)

    @property
    def provenance(self) -> str:
        """One line for people: who agreed, whether polished, what each solver answered."""
        answers = ", ".join(f"{name}: {what}" for name, what in self.answers.items())
        return f"{self.status} [{answers}]" if answers else self.status


@dataclass(frozen=True)
class _Answer:
    solver: str
    family: str
    x: np.ndarray
    y: np.ndarray | None
    z: np.ndarray | None
    z_box: np.ndarray | None
    error: float
    certified: bool


def compute_reference(qp: QP, solvers: tuple[str, ...] = REFERENCE_SOLVERS, use_cache: bool = True) -> Reference:
    """The reference optimum of ``qp`` (module docstring), from the cache when it is there."""
    key = _cache_key(qp, solvers)
    if use_cache and key in _MEMORY:
        return _MEMORY[key]
    path = cache_dir() / "references" / f"{key}.npz"
    reference = _load(path) if use_cache else None
    if reference is None:
        reference = _solve_reference(qp, solvers)
        if use_cache:
            _save(path, reference)
    _MEMORY[key] = reference
    return reference


def _solve_reference(qp: QP, solvers: tuple[str, ...]) -> Reference:
    if not qp.is_convex:
        return Reference(
            None,
            "",
            False,
            f"no reference: P is indefinite (min eigenvalue {qp.P_eigenvalues[0]:.3g}), the QP is not convex",
        )
    profile = PROFILES["high"]
    answers: list[_Answer] = []
    outcomes: dict[str, str] = {}
    for name in (s for s in solvers if s in reference_backends()):
        result = get_solver(name).solve(qp, profile)
        if not result.found:
            outcomes[name] = result.status.value
            continue
        answer = _certify(qp, name, result.x, result.y, result.z, result.z_box)
        if answer.certified:
            polished = polish(qp, answer)
            if polished is not None:
                answer = polished
        outcomes[name] = ("certified" if answer.certified else "not certified at high") + (
            ", polished" if answer.solver.endswith("+polish") else ""
        )
        answers.append(answer)
        agreed = _agreeing(answer, answers, profile.distance)
        if answer.certified and any(a.family != answer.family for a in agreed):
            best = min([answer, *agreed], key=lambda a: a.error)
            if is_strict_minimum(qp, best):
                return _reference(best, [answer, *agreed], True, "agreed by two solver families", outcomes)
            return _reference(
                best,
                [answer, *agreed],
                False,
                "optimum not unique: two solver families agree, but P is singular along the active constraints",
                outcomes,
            )
    certified = [a for a in answers if a.certified]
    if not answers:
        return Reference(None, "", False, "no solution from any reference solver", answers=outcomes)
    best = min(certified or answers, key=lambda a: a.error)
    agreed = _agreeing(best, certified, profile.distance)
    families = {a.family for a in certified}
    if not certified:
        status = "solved, not certified at high"
    elif len(families) > 1:
        status = "optimum not unique or ill-conditioned: certified answers of different families disagree"
    else:
        status = f"certified by one solver family only ({families.pop()})"
    return _reference(best, agreed, False, status, outcomes)


def polish(qp: QP, answer: _Answer) -> _Answer | None:
    """The answer re-solved on its active set: one KKT solve, kept only if it passes ``high``.

    A row or bound is active where its multiplier exceeds its slack (the partition an
    interior-point answer converges to; an active-set answer has zero slack there).
    """
    rows: list[np.ndarray] = []
    rhs: list[np.ndarray] = []
    kinds: list[tuple[str, int]] = []
    if (equalities := qp.equalities) is not None:
        rows.append(equalities[0])
        rhs.append(equalities[1])
        kinds += [("y", i) for i in range(qp.n_eq)]
    if (inequalities := qp.inequalities) is not None and answer.z is not None:
        G, h = inequalities
        active = np.flatnonzero(answer.z > h - G @ answer.x)
        rows.append(G[active])
        rhs.append(h[active])
        kinds += [("z", int(i)) for i in active]
    if (bounds := qp.bounds) is not None and answer.z_box is not None:
        for bound, sign in zip(bounds, (-1.0, 1.0)):
            slack = sign * (bound - answer.x)
            active = np.flatnonzero(np.isfinite(bound) & (sign * answer.z_box > slack))
            rows.append(np.eye(qp.n)[active])
            rhs.append(bound[active])
            kinds += [("z_box", int(i)) for i in active]
    C = np.vstack(rows) if rows else np.zeros((0, qp.n))
    d = np.concatenate(rhs) if rhs else np.zeros(0)
    m = C.shape[0]
    kkt = np.block([[qp.P, C.T], [C, np.zeros((m, m))]])
    solution = np.linalg.lstsq(kkt, np.concatenate([-qp.q, d]), rcond=None)[0]
    x, multipliers = solution[: qp.n], solution[qp.n :]
    duals = {"y": np.zeros(qp.n_eq), "z": np.zeros(qp.n_ineq), "z_box": np.zeros(qp.n)}
    for (kind, i), value in zip(kinds, multipliers):
        duals[kind][i] += value
    polished = _certify(qp, answer.solver + "+polish", x, duals["y"], duals["z"], duals["z_box"])
    return polished if polished.certified and polished.error <= answer.error else None


def is_strict_minimum(qp: QP, answer: _Answer) -> bool:
    """Whether ``P`` is positive definite on the null space of the strongly active constraints.

    The second-order sufficient condition: at a KKT point it makes the optimum unique (for a
    positive definite ``P`` always; for a PSD one when the active rows pin the flat directions).
    Rows and bounds whose multiplier is below ``CHECKS["psd_relative"]`` of the largest are
    not counted as active (a weakly active row does not pin a direction).
    """
    if qp.is_strictly_convex:
        return True
    duals = [d for d in (answer.z, answer.z_box) if d is not None and d.size]
    largest = max([1.0] + [float(np.max(np.abs(d))) for d in duals])
    strong = CHECKS["psd_relative"] * largest
    rows = [qp.A] if qp.A is not None else []
    if qp.G is not None and answer.z is not None:
        rows.append(qp.G[answer.z > strong])
    if qp.lb is not None and answer.z_box is not None:
        rows.append(np.eye(qp.n)[np.abs(answer.z_box) > strong])
    C = np.vstack(rows) if rows else np.zeros((0, qp.n))
    Z = null_space(C) if C.shape[0] else np.eye(qp.n)
    if Z.shape[1] == 0:
        return True
    return bool(np.linalg.eigvalsh(Z.T @ qp.P @ Z)[0] > qp.psd_tolerance)


def _certify(qp: QP, solver: str, x, y, z, z_box) -> _Answer:
    y, z, z_box = absent_as_empty(qp, y, z, z_box)  # an absent block's multipliers: empty, never None
    cert = compute_certificate(qp, x, y, z, z_box)
    error = max(cert.primal_residual, cert.dual_residual, cert.duality_gap)
    return _Answer(
        solver,
        FAMILIES.get(_base(solver), ""),
        np.asarray(x, dtype=float),
        y,
        z,
        z_box,
        float(error) if np.isfinite(error) else np.inf,
        cert.passes(PROFILES["high"]),
    )


def _agreeing(answer: _Answer, others: list[_Answer], distance: float) -> list[_Answer]:
    return [a for a in others if a.certified and a is not answer and np.max(np.abs(a.x - answer.x)) <= distance]


def _base(solver: str) -> str:
    return solver.split("+")[0]


def _reference(answer: _Answer, agreed: list[_Answer], unique: bool, status: str, outcomes: dict) -> Reference:
    names = tuple(dict.fromkeys(_base(a.solver) for a in [answer, *agreed]))
    if answer.certified:
        status = f"{status} ({', '.join(names)})"
    return Reference(
        answer.x,
        answer.solver,
        answer.certified,
        status,
        answer.y,
        answer.z,
        answer.z_box,
        names if answer.certified else (),
        unique,
        dict(outcomes),
    )


@cache
def _versions(solvers: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    return tuple((name, get_solver(name).version) for name in solvers if name in reference_backends())


def _cache_key(qp: QP, solvers: tuple[str, ...]) -> str:
    text = json.dumps([REFERENCE_VERSION, qp.content_hash, _versions(tuple(solvers))])
    return hashlib.sha256(text.encode()).hexdigest()[:24]


_ARRAYS = ("x", "y", "z", "z_box")


def _save(path: Path, reference: Reference) -> None:
    meta = {k: v for k, v in asdict(reference).items() if k not in _ARRAYS}
    arrays = {k: getattr(reference, k) for k in _ARRAYS if getattr(reference, k) is not None}

    def write(temporary: str) -> None:
        with open(temporary, "wb") as stream:
            np.savez(stream, meta=np.array(json.dumps(meta)), **arrays)

    write_atomically(path, write)


def _load(path: Path) -> Reference | None:
    """The cached reference, or ``None`` if absent or unreadable (it is then recomputed)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {k: (np.array(data[k]) if k in data.files else None) for k in _ARRAYS}
        meta["agreed_by"] = tuple(meta["agreed_by"])
        return replace(Reference(arrays["x"], "", False, ""), **{**meta, **arrays})
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError):
        return None
