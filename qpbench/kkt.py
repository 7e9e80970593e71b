"""The certificate's sums in one compiled pass (numba, cached on disk).

:func:`~qpbench.certificate.compute_certificate` defines every quantity (see its module
docstring); this kernel evaluates them for a candidate ``(x, y, z, z_box)`` in one loop over
the rows, where NumPy took some seventy calls of a microsecond each on the book's small QPs.
A NaN anywhere in a maximum makes that maximum NaN, so it fails every check.

Outputs, by index of the returned ``scalars`` array, are named by the constants below.
"""

from __future__ import annotations

import numpy as np

from .kernel_cache import njit

#: Indices of the kernel's ``scalars`` output.
(
    BOX_RESIDUAL,
    BOX_SCALE,
    BOX_COMPLEMENTARITY,
    DUAL_RESIDUAL,
    DUAL_SCALE,
    DUAL_INFEASIBILITY,
    COMPLEMENTARITY_SCALE,
    DUALITY_GAP,
    DUALITY_GAP_SCALE,
) = range(9)
SCALARS = 9


@njit(cache=True)
def _larger(a: float, b: float) -> float:
    """``max(a, b)``, NaN if either is."""
    if a != a or b != b:
        return np.nan
    return a if a > b else b


@njit(cache=True)
def _positive(v: float) -> float:
    """``max(v, 0)``, NaN for NaN."""
    return v if v > 0.0 or v != v else 0.0


@njit(cache=True)
def _row_times(M, i, x):
    """``M[i] @ x``, summed in order."""
    v = 0.0
    for j in range(x.shape[0]):
        v += M[i, j] * x[j]
    return v


@njit(cache=True)
def compute_kkt_terms(
    P, q, A, b, G, h, lb, ub, x, y, z, z_box, has_box, has_z, has_z_box, has_duals, eq_stops, ineq_stops
):
    """Per-block primal residuals and scales, inequality complementarities, and the ``scalars``.

    Parameters
    ----------
    P, q, A, b, G, h :
        The QP (``A``, ``G`` with zero rows when absent).
    lb, ub : (n,) or (0,)
        The box, empty when ``has_box`` is false.
    x, y, z, z_box :
        The candidate: ``z`` is used when ``has_z``, ``z_box`` when ``has_z_box`` (the box's
        complementarity), and all of them when ``has_duals`` (the dual quantities).
    eq_stops, ineq_stops :
        End row of each named block, in order.

    Returns
    -------
    eq_residual, eq_scale, ineq_residual, ineq_scale, ineq_complementarity, scalars
    """
    n, m_e, m_i = x.shape[0], A.shape[0], G.shape[0]
    eq_residual, eq_scale = np.zeros(eq_stops.shape[0]), np.zeros(eq_stops.shape[0])
    ineq_residual, ineq_scale = np.zeros(ineq_stops.shape[0]), np.zeros(ineq_stops.shape[0])
    ineq_complementarity = np.zeros(ineq_stops.shape[0]) if has_z else np.full(ineq_stops.shape[0], np.nan)
    scalars = np.zeros(SCALARS)
    Px = np.zeros(n)
    for i in range(n):
        Px[i] = _row_times(P, i, x)
    block = 0
    for i in range(m_e):
        while eq_stops[block] <= i:
            block += 1
        Ax = _row_times(A, i, x)
        eq_residual[block] = _larger(eq_residual[block], abs(Ax - b[i]))
        eq_scale[block] = _larger(eq_scale[block], _larger(abs(Ax), abs(b[i])))
    block = 0
    complementarity_scale = 0.0
    for i in range(m_i):
        while ineq_stops[block] <= i:
            block += 1
        Gx = _row_times(G, i, x)
        slack = h[i] - Gx
        ineq_residual[block] = _larger(ineq_residual[block], _positive(-slack))
        ineq_scale[block] = _larger(ineq_scale[block], _larger(abs(Gx), abs(min(Gx, h[i]) if Gx == Gx else Gx)))
        if has_z:
            ineq_complementarity[block] = _larger(ineq_complementarity[block], abs(z[i]) * _positive(slack))
            complementarity_scale = _larger(complementarity_scale, abs(z[i]) * _larger(abs(Gx), abs(h[i])))
    if has_box:
        box_complementarity = 0.0 if has_z_box else np.nan
        for j in range(n):
            scalars[BOX_RESIDUAL] = _larger(scalars[BOX_RESIDUAL], _positive(_larger(lb[j] - x[j], x[j] - ub[j])))
            clipped = min(max(x[j], lb[j]), ub[j]) if x[j] == x[j] else x[j]
            scalars[BOX_SCALE] = _larger(scalars[BOX_SCALE], _larger(abs(x[j]), abs(clipped)))
            if has_z_box:
                for bound, sign, gap in ((lb[j], -1.0, x[j] - lb[j]), (ub[j], 1.0, ub[j] - x[j])):
                    if np.isfinite(bound):
                        multiplier = _positive(sign * z_box[j])
                        box_complementarity = _larger(box_complementarity, multiplier * _positive(gap))
                        term = abs(z_box[j]) * _larger(abs(x[j]), abs(bound))
                        complementarity_scale = _larger(complementarity_scale, term)
        scalars[BOX_COMPLEMENTARITY] = box_complementarity
    xPx, qx = 0.0, 0.0
    for j in range(n):
        xPx += x[j] * Px[j]
        qx += q[j] * x[j]
    if not has_duals:
        for k in (DUAL_RESIDUAL, DUAL_SCALE, DUAL_INFEASIBILITY, COMPLEMENTARITY_SCALE, DUALITY_GAP, DUALITY_GAP_SCALE):
            scalars[k] = np.nan
        return eq_residual, eq_scale, ineq_residual, ineq_scale, ineq_complementarity, scalars
    dual_residual, dual_scale, dual_infeasibility = 0.0, 0.0, 0.0
    for j in range(n):
        ATy, GTz = 0.0, 0.0
        for i in range(m_e):
            ATy += A[i, j] * y[i]
        for i in range(m_i):
            GTz += G[i, j] * z[i]
        stationarity = Px[j] + q[j]
        dual_scale = _larger(dual_scale, _larger(abs(Px[j]), abs(q[j])))
        if m_e:
            stationarity += ATy
            dual_scale = _larger(dual_scale, abs(ATy))
        if m_i:
            stationarity += GTz
            dual_scale = _larger(dual_scale, abs(GTz))
        if has_box:
            stationarity += z_box[j]
            dual_scale = _larger(dual_scale, abs(z_box[j]))
            if not np.isfinite(lb[j]):
                dual_infeasibility = _larger(dual_infeasibility, _positive(-z_box[j]))
            if not np.isfinite(ub[j]):
                dual_infeasibility = _larger(dual_infeasibility, _positive(z_box[j]))
        dual_residual = _larger(dual_residual, abs(stationarity))
    by, hz, lz, uz = 0.0, 0.0, 0.0, 0.0
    for i in range(m_e):
        by += b[i] * y[i]
    for i in range(m_i):
        hz += h[i] * z[i]
        dual_infeasibility = _larger(dual_infeasibility, _positive(-z[i]))
    if has_box:
        for j in range(n):
            if np.isfinite(lb[j]):
                lz += lb[j] * min(z_box[j], 0.0)
            if np.isfinite(ub[j]):
                uz += ub[j] * max(z_box[j], 0.0)
    scalars[DUAL_RESIDUAL], scalars[DUAL_SCALE] = dual_residual, dual_scale
    scalars[DUAL_INFEASIBILITY], scalars[COMPLEMENTARITY_SCALE] = dual_infeasibility, complementarity_scale
    scalars[DUALITY_GAP] = abs(xPx + qx + by + hz + lz + uz)
    gap_scale = _larger(abs(xPx), abs(qx))
    for term in (by, hz, lz, uz):
        gap_scale = _larger(gap_scale, abs(term))
    scalars[DUALITY_GAP_SCALE] = gap_scale
    return eq_residual, eq_scale, ineq_residual, ineq_scale, ineq_complementarity, scalars


#: The order of the checked fields in :func:`passes`'s ``limits`` (those of :meth:`Profile.limits`).
CHECKED = ("primal_residual", "dual_residual", "dual_infeasibility", "complementarity", "duality_gap")


@njit(cache=True)
def _largest(values, also):
    """The largest of ``values`` and ``also`` (all ``>= 0``), NaN if one is."""
    v = also
    for i in range(values.shape[0]):
        v = _larger(v, values[i])
    return v


@njit(cache=True)
def passes(eq_residual, eq_scale, ineq_residual, ineq_scale, ineq_complementarity, scalars, has_box, limits, eps_rel):
    """Whether a candidate with duals passes, from :func:`compute_kkt_terms`'s outputs: the fields
    :func:`~qpbench.certificate.compute_certificate` makes of them, judged as
    :meth:`~qpbench.certificate.Certificate.violations` judges them (convexity apart).

    ``limits`` are the absolute tolerances of the fields named in :data:`CHECKED`, in that order.
    """
    box_residual = scalars[BOX_RESIDUAL] if has_box else 0.0  # the box's terms, where there is one
    box_scale = scalars[BOX_SCALE] if has_box else 0.0
    box_complementarity = scalars[BOX_COMPLEMENTARITY] if has_box else 0.0
    values = np.array(
        [
            _largest(ineq_residual, _largest(eq_residual, box_residual)),
            scalars[DUAL_RESIDUAL],
            scalars[DUAL_INFEASIBILITY],
            _largest(ineq_complementarity, box_complementarity),
            scalars[DUALITY_GAP],
        ]
    )
    scales = np.array(
        [
            _largest(ineq_scale, _largest(eq_scale, box_scale)),
            scalars[DUAL_SCALE],
            scalars[DUAL_SCALE],
            scalars[COMPLEMENTARITY_SCALE],
            scalars[DUALITY_GAP_SCALE],
        ]
    )
    for i in range(values.shape[0]):
        if not values[i] <= limits[i] + eps_rel * scales[i]:
            return False
    return True
