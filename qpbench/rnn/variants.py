"""The networks: generic projection RNN, LVI primal-dual RNN, and the chapters' forms as printed.

Every builder maps a QP to an :class:`~qpbench.rnn.network.AffineNetwork`. A chapter form
needs the chapter's structure (``P = I``, ``q = 0``, its named blocks) and raises
:class:`~qpbench.exceptions.ProblemError` on another QP.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from qpbench.exceptions import ProblemError
from qpbench.qp import QP

from .array_forms import CH2_PRINTED, CH4_424_PRINTED, CH4_PRINTED, GENERIC, LVI, ArrayForm
from .equilibration import equilibrate
from .network import AffineNetwork, identity, qp_blocks


def _monotone_map(qp: QP) -> tuple[np.ndarray, np.ndarray]:
    """``F(xi) = M xi + p`` of SPEC Sect. 5: ``[Px + q - A^T l + G^T mu; Ax - b; h - Gx]``."""
    A, b, G, h, _, _ = qp_blocks(qp)
    n, m, k = qp.n, A.shape[0], G.shape[0]
    M = np.zeros((n + m + k, n + m + k))
    M[:n, :n] = qp.P
    M[:n, n : n + m] = -A.T
    M[:n, n + m :] = G.T
    M[n : n + m, :n] = A
    M[n + m :, :n] = -G
    p = np.concatenate([qp.q, -b, h])
    return M, p


def _projection_box(qp: QP) -> tuple[np.ndarray, np.ndarray]:
    _, _, _, _, lb, ub = qp_blocks(qp)
    lower, upper = _multiplier_box(qp.n_eq, qp.n_ineq)
    return np.concatenate([lb, lower]), np.concatenate([ub, upper])


@functools.lru_cache(maxsize=256)
def _multiplier_box(m: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The multipliers' part of the projection box: equality ones free, inequality ones ``>= 0``."""
    return np.concatenate([np.full(m, -np.inf), np.zeros(k)]), np.full(m + k, np.inf)


def _network(qp: QP, K, c, W, y_sign: float, z_sign: float, nonlinear=None) -> AffineNetwork:
    lower, upper = _projection_box(qp)
    return AffineNetwork(K, c, lower, upper, W, qp.n, qp.n_eq, qp.n_ineq, y_sign, z_sign, qp, nonlinear)


def build_generic(qp: QP) -> AffineNetwork:
    """SPEC Sect. 5 / (4.24): ``eps xi' = -xi + P(xi - F(xi))``, state ``[x; l; mu]``, ``y = -l``, ``z = mu``."""
    M, p = _monotone_map(qp)
    return _network(qp, np.eye(M.shape[0]) - M, -p, None, y_sign=-1.0, z_sign=1.0)


def build_lvi(qp: QP) -> AffineNetwork:
    """LVI-based primal-dual network: ``eps xi' = (I + M^T)(P(xi - F(xi)) - xi)``.

    Converges for any monotone ``M`` (merely PSD ``P`` included), where the plain projection
    network needs more (Xia & Wang; Zhang & Wang's LVI-PDNN).
    """
    M, p = _monotone_map(qp)
    identity = np.eye(M.shape[0])
    return _network(qp, identity - M, -p, identity + M.T, y_sign=-1.0, z_sign=1.0)


def _require_blocks(qp: QP, chapter: int, blocks: tuple[str, ...]) -> None:
    names = tuple(b.name for b in qp.blocks)
    if names != blocks:
        raise ProblemError("blocks", f"the chapter-{chapter} network needs blocks {blocks}, got {names}")


def _require_mvn(qp: QP, chapter: int, blocks: tuple[str, ...]) -> None:
    if not ((qp.P == identity(qp.n)).all() and not qp.q.any()):
        raise ProblemError("P", f"the chapter-{chapter} network needs the MVN objective P = I, q = 0")
    _require_blocks(qp, chapter, blocks)


def build_ch2_printed(qp: QP) -> AffineNetwork:
    """(2.12a-b) as printed: ``eps u' = -u + P_Omega(-J^T lambda)``, ``eps lambda' = J u - b_0``.

    In the form ``P(K xi + c) - xi``: ``lambda' = -lambda + (lambda + J u - b_0)``. The state's
    ``lambda`` is qpsolvers' ``y`` itself.
    """
    _require_mvn(qp, 2, ("task",))
    n, m = qp.n, qp.n_eq
    A, b, *_ = qp_blocks(qp)
    K = np.zeros((n + m, n + m))
    K[:n, n:] = -A.T
    K[n:, :n] = A
    K[n:, n:] = np.eye(m)
    c = np.concatenate([np.zeros(n), -b])
    return _network(qp, K, c, None, y_sign=1.0, z_sign=1.0)


def _ch3_matrix(qp: QP, couple: bool) -> AffineNetwork:
    """(3.8)/(3.11a-b): ``eps w' = -w + P(-J^T l)``, ``eps l' = [J w] - x_r'`` (``y = l``)."""
    _require_mvn(qp, 3, ("admittance",))
    n, m = qp.n, qp.n_eq
    A, b, *_ = qp_blocks(qp)
    K = np.zeros((n + m, n + m))
    K[:n, n:] = -A.T
    if couple:
        K[n:, :n] = A
    K[n:, n:] = np.eye(m)
    c = np.concatenate([np.zeros(n), -b])
    return _network(qp, K, c, None, y_sign=1.0, z_sign=1.0)


def build_ch3_printed(qp: QP) -> AffineNetwork:
    """(3.8a-b) as printed: ``eps lambda' = -K_d^{-1} F_d + K_d^{-1} K_p (x - x_d) - xd_dot`` has no ``J w`` term."""
    return _ch3_matrix(qp, couple=False)


def build_ch3_corrected(qp: QP) -> AffineNetwork:
    """(3.8) with the ``J w`` term of (3.11b): ``eps lambda' = J w - x_r'``."""
    return _ch3_matrix(qp, couple=True)


def _ch4_matrix(
    qp: QP, B_sign: float, chapter: int = 4, blocks: tuple[str, ...] = ("task", "obstacle")
) -> AffineNetwork:
    _require_mvn(qp, chapter, blocks)
    A, b, G, h, _, _ = qp_blocks(qp)
    n, m, k = qp.n, A.shape[0], G.shape[0]
    K = np.zeros((n + m + k, n + m + k))
    K[:n, n : n + m] = A.T  # J^T lambda_1
    K[:n, n + m :] = -G.T  # -J_o^T lambda_2
    K[n : n + m, :n] = -A
    K[n + m :, :n] = G
    K[n:, n:] = identity(m + k)  # lambda_1 + xd_dot + k (x_d - x) - J theta_dot; lambda_2 + J_o theta_dot -/+ B
    c = np.concatenate([np.zeros(n), b, B_sign * h])
    return _network(qp, K, c, None, y_sign=-1.0, z_sign=1.0)


def build_ch4_printed(qp: QP) -> AffineNetwork:
    """(4.15a-c) as printed: ``eps theta_dot' = -theta_dot + P_Omega(J^T l1 - J_o^T l2)``,
    ``eps l1' = xd_dot + k (x_d - x) - J theta_dot``, ``eps l2' = -l2 + (l2 + J_o theta_dot - B)^+``."""
    return _ch4_matrix(qp, B_sign=-1.0)


def build_ch4_424_printed(qp: QP) -> AffineNetwork:
    """(4.24) with ``F_3 = -J_o theta_dot - B`` as printed below (4.24) (vs ``B - J_o theta_dot``)."""
    return _ch4_matrix(qp, B_sign=1.0)


CH5_BLOCKS = ("compliance", "obstacle")


def _inverse_norm_gradient(n: int) -> Callable[[np.ndarray], np.ndarray]:
    """``g(xi) = [-theta_dot / ||theta_dot||^2; 0]`` of (5.15a); NaN at ``theta_dot = 0``."""

    def g(xi: np.ndarray) -> np.ndarray:
        out = np.zeros_like(xi)
        theta_dot = xi[:n]
        norm_sq = float(theta_dot @ theta_dot)
        out[:n] = -theta_dot / norm_sq if norm_sq > 0 else np.nan
        return out

    return g


def build_ch5_printed(qp: QP) -> AffineNetwork:
    """(5.15a-c) as printed: ``eps theta_dot' = -theta_dot + P(theta_dot - theta_dot/||theta_dot||^2
    + J^T l1 - J_o^T l2)``, (5.15b) ``eps l1' = b_0 - J theta_dot``, (5.15c) as (4.15c).

    ``theta_dot/||theta_dot||^2`` is the gradient of ``1/2 ln ||theta_dot||^2``, not of the objective
    ``||theta_dot||^2`` (whose gradient ``2 theta_dot`` cancels the leading ``theta_dot``, giving
    (4.15a)); it is undefined at ``theta_dot = 0``, the book's own start (Algorithm 4).
    """
    network = _ch4_matrix(qp, B_sign=-1.0, chapter=5, blocks=CH5_BLOCKS)
    K = network.K.copy()
    K[: qp.n, : qp.n] = np.eye(qp.n)
    return _network(qp, K, network.c, None, y_sign=-1.0, z_sign=1.0, nonlinear=_inverse_norm_gradient(qp.n))


def build_ch5_corrected(qp: QP) -> AffineNetwork:
    """(5.15) with the objective's gradient: ``P(J^T l1 - J_o^T l2)`` in (5.15a), i.e. (4.15)."""
    return _ch4_matrix(qp, B_sign=-1.0, chapter=5, blocks=CH5_BLOCKS)


def _ch6_matrix(qp: QP, printed: bool) -> AffineNetwork:
    """(6.23) on the canonical QP of (6.20): ``P = 2 (AJ)^T AJ``, ``q = H^T J^T F_d - 2 (AJ)^T r_r``.

    (6.23a) uses the gradient ``H^T J^T F_d + J^T A^T (A J omega - r_r)`` (half the quadratic
    term's), i.e. ``P/2 omega + q + (AJ)^T r_r``; on the feasible set both vanish, so the
    equilibria agree. ``printed`` keeps (6.23c)'s ``eps l2' = l2 - (l2 + g)^+``, the opposite
    sign of (4.15c); otherwise the sign of (4.15c) is used.
    """
    _require_blocks(qp, 6, ("motion_force", "torque_rate"))
    A, b, G, h, _, _ = qp_blocks(qp)
    n, m, k = qp.n, A.shape[0], G.shape[0]
    N = n + m + k
    K = np.zeros((N, N))
    K[:n, :n] = np.eye(n) - 0.5 * qp.P
    K[:n, n : n + m] = A.T  # + J^T A^T lambda_1
    K[:n, n + m :] = -G.T  # - grad g lambda_2
    K[n : n + m, :n] = -A
    K[n : n + m, n : n + m] = np.eye(m)
    K[n + m :, :n] = G
    K[n + m :, n + m :] = np.eye(k)
    c = np.concatenate([-qp.q - A.T @ b, b, -h])
    W = np.diag(np.concatenate([np.ones(n + m), -np.ones(k)])) if printed else None
    return _network(qp, K, c, W, y_sign=-1.0, z_sign=1.0)


def build_ch6_printed(qp: QP) -> AffineNetwork:
    """(6.23a-c) as printed, with the flipped sign of the lambda_2 dynamics (6.23c)."""
    return _ch6_matrix(qp, printed=True)


def build_ch6_corrected(qp: QP) -> AffineNetwork:
    """(6.23) with (6.23c) as ``eps l2' = -l2 + (l2 + g)^+`` (the sign of (4.15c))."""
    return _ch6_matrix(qp, printed=False)


@dataclass(frozen=True)
class Variant:
    """A registered network: its solver name, equations, builder and what the text says of it.

    ``equilibrated`` variants build the network on :func:`~qpbench.rnn.equilibration.equilibrate`'s
    copy of the QP and map its state back to the original problem's duals. A variant with an
    ``array_form`` (:mod:`~qpbench.rnn.array_forms`) also builds from a QP's arrays, for a closed
    loop's fast path and a cold solve compiled end to end (:mod:`~qpbench.rnn.compiled`).
    """

    name: str
    equations: str
    build_network: Callable[[QP], AffineNetwork]
    note: str
    equilibrated: bool = False
    array_form: ArrayForm | None = None

    def build(self, qp: QP) -> AffineNetwork:
        """The network for ``qp`` (raises :class:`~qpbench.exceptions.ProblemError` if it does not apply)."""
        if not self.equilibrated:
            return self.build_network(qp)
        scaled, scales = equilibrate(qp)
        network = self.build_network(scaled)
        y_scale, z_scale = scales.dual_scales()
        return replace(
            network,
            qp=qp,
            y_sign=network.y_sign * y_scale,
            z_sign=network.z_sign * z_scale,
            y_shift=scales.dual_shift(scaled),
        )  # z_box follows from stationarity on qp

    def try_build(self, qp: QP) -> tuple[AffineNetwork | None, str]:
        """The network for ``qp``, or ``None`` and why this network does not apply to it."""
        try:
            return self.build(qp), ""
        except ProblemError as error:
            return None, str(error)


VARIANTS: dict[str, Variant] = {
    v.name: v
    for v in (
        Variant(
            "rnn-generic",
            "SPEC 5, (4.24)",
            build_generic,
            "projection network for the canonical QP",
            array_form=GENERIC,
        ),
        Variant(
            "rnn-lvi",
            "LVI-PDNN",
            build_lvi,
            "(I + M^T)-scaled primal-dual network, for merely PSD P",
            array_form=LVI,
        ),
        Variant(
            "rnn-generic-equilibrated",
            "SPEC 5 on the equilibrated QP",
            build_generic,
            "projection network, unit-norm rows and ||P|| <= 2",
            equilibrated=True,
            array_form=GENERIC,
        ),
        Variant(
            "rnn-lvi-equilibrated",
            "LVI-PDNN on the equilibrated QP",
            build_lvi,
            "LVI primal-dual network, unit-norm rows and ||P|| <= 2",
            equilibrated=True,
            array_form=LVI,
        ),
        Variant(
            "rnn-ch2-printed", "(2.12a-b)", build_ch2_printed, "chapter 2 network as printed", array_form=CH2_PRINTED
        ),
        Variant("rnn-ch3-printed", "(3.8a-b)", build_ch3_printed, "chapter 3 nominal network as printed"),
        Variant(
            "rnn-ch3-corrected",
            "(3.8a), (3.11b)",
            build_ch3_corrected,
            "chapter 3 network with the J omega term of (3.11b)",
        ),
        Variant(
            "rnn-ch4-printed",
            "(4.15a-c)",
            build_ch4_printed,
            "chapter 4 network as printed",
            array_form=CH4_PRINTED,
        ),
        Variant(
            "rnn-ch4-424-printed",
            "(4.24), F_3 as printed",
            build_ch4_424_printed,
            "the compact form (4.24) with F_3 = -J_o theta_dot - B as printed",
            array_form=CH4_424_PRINTED,
        ),
        Variant(
            "rnn-ch5-printed",
            "(5.15a-c)",
            build_ch5_printed,
            "chapter 5 network as printed, theta_dot/||theta_dot||^2 in (5.15a)",
        ),
        Variant(
            "rnn-ch5-corrected",
            "(5.15) with (4.15a)",
            build_ch5_corrected,
            "chapter 5 network with the objective's gradient in (5.15a)",
        ),
        Variant("rnn-ch6-printed", "(6.23a-c)", build_ch6_printed, "chapter 6 network as printed"),
        Variant(
            "rnn-ch6-corrected",
            "(6.23a-b), (6.23c) with the sign of (4.15c)",
            build_ch6_corrected,
            "chapter 6 network with the lambda_2 sign corrected",
        ),
    )
}
