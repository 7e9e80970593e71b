"""The one tolerance table of qpbench.

Solver profiles follow qpbenchmark (low 1e-3, mid 1e-6, high 1e-9 on the primal residual,
dual residual and duality gap) for what solvers are asked. Answers are judged as OSQP, ProxQP,
PIQP and SCS judge their own: a residual passes when it is at most ``eps_abs + eps_rel * scale``
(:mod:`qpbench.certificate`), with ``eps_rel`` equal to the profile's absolute tolerance;
:meth:`Profile.absolute` (``--absolute``) drops the relative part, qpbenchmark's convention.
The checks that tests and simulations make against the book or against oracles are named here
too, so no tolerance is scattered through the code.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .exceptions import ProfileNotFound


@dataclass(frozen=True)
class Profile:
    """Accuracy profile: what a solver is asked for and what its answer must meet.

    Attributes
    ----------
    name :
        Profile name (``low``, ``mid``, ``high``).
    primal :
        Tolerance on the primal residual (max-norm, units of the constraints).
    dual :
        Tolerance on the dual residual and on dual infeasibility.
    gap :
        Tolerance on the duality gap and on complementarity.
    time_limit :
        Time limit of one solve, in seconds; a slower solve is classified ``timeout``.
    distance :
        Largest primal distance (max-norm) to the reference optimum that ``qpbench check``
        accepts from a solver checked against the reference (the RNNs), on problems with a
        unique optimum (reference solvers of two families agree on it).
    eps_rel :
        Relative part of every limit: a residual passes at ``tolerance + eps_rel * scale``
        (``scale``: the largest term the residual is made of). ``0`` is the absolute rule.
    """

    name: str
    primal: float
    dual: float
    gap: float
    time_limit: float
    distance: float
    eps_rel: float = 0.0

    def limits(self) -> dict[str, float]:
        """Tolerance of each certificate field at this profile."""
        return {
            "primal_residual": self.primal,
            "dual_residual": self.dual,
            "dual_infeasibility": self.dual,
            "complementarity": self.gap,
            "duality_gap": self.gap,
        }

    @property
    def eps_abs(self) -> float:
        """Absolute tolerance requested from solvers (the primal tolerance)."""
        return self.primal

    @property
    def is_absolute(self) -> bool:
        """Whether answers are judged by absolute residuals only (``eps_rel = 0``)."""
        return self.eps_rel == 0.0

    def with_time_limit(self, seconds: float | None) -> Profile:
        """The same profile with another time limit of one solve (``None``: unchanged)."""
        return self if seconds is None else replace(self, time_limit=seconds)

    def absolute(self) -> Profile:
        """The same profile judged by absolute residuals only, named ``<name>-absolute``."""
        if self.is_absolute:
            return self
        return replace(self, name=f"{self.name}{ABSOLUTE_SUFFIX}", eps_rel=0.0)


#: qpbenchmark's name for the solver settings of each qpbench profile (qpbench asks solvers the same).
QPBENCHMARK_SETTINGS = {"low": "low_accuracy", "mid": "mid_accuracy", "high": "high_accuracy"}

#: Suffix of a profile judged by absolute residuals only (``mid-absolute``).
ABSOLUTE_SUFFIX = "-absolute"


class _Profiles(dict[str, Profile]):
    """The profiles by name; an unknown name raises :class:`ProfileNotFound` naming the known ones."""

    def __missing__(self, name: str) -> Profile:
        raise ProfileNotFound(f"unknown profile {name!r}, expected one of {sorted(self)} (or NAME{ABSOLUTE_SUFFIX})")


PROFILES: dict[str, Profile] = _Profiles(
    {
        "low": Profile("low", primal=1e-3, dual=1e-3, gap=1e-3, time_limit=10.0, distance=1e-2, eps_rel=1e-3),
        "mid": Profile("mid", primal=1e-6, dual=1e-6, gap=1e-6, time_limit=10.0, distance=1e-4, eps_rel=1e-6),
        "high": Profile("high", primal=1e-9, dual=1e-9, gap=1e-9, time_limit=10.0, distance=1e-6, eps_rel=1e-9),
    }
)


def get_profile(name: str, absolute: bool = False) -> Profile:
    """Return the profile called ``name`` (``mid``, or ``mid-absolute``) or raise :class:`ProfileNotFound`.

    ``absolute=True`` returns its absolute-residual form (:meth:`Profile.absolute`).
    """
    base = name[: -len(ABSOLUTE_SUFFIX)] if name.endswith(ABSOLUTE_SUFFIX) else name
    if base not in PROFILES:
        raise ProfileNotFound(
            f"unknown profile '{name}', expected one of {sorted(PROFILES)} (or NAME{ABSOLUTE_SUFFIX})"
        )
    profile = PROFILES[base]
    return profile.absolute() if absolute or base != name else profile


#: Oracle and book checks (absolute values, SI units).
CHECKS: dict[str, float] = {
    # Eigenvalues of P (and singular values of A) within this fraction of ||P|| (||A||) of
    # zero count as zero: P is PSD, PD, A's rank. Rounding scales with the norm.
    "psd_relative": 1e-10,
    # Pinocchio Jacobian vs central finite differences of the frame position (m/rad).
    "jacobian_fd": 1e-6,
    # Pinocchio kinematics vs hand-written oracles (book appendices), exact up to rounding.
    "kinematics_oracle": 1e-10,
    # CVXPY model written from the book's equations vs the matrix-built QP (primal distance).
    "cvxpy_vs_matrix": 1e-5,
    # Two reference solvers at the high profile agree on x* (primal distance).
    "solver_agreement": 1e-6,
    # qpbench certificate fields vs qpsolvers' Solution methods (absolute; rounding only).
    "certificate_vs_qpsolvers": 1e-12,
    # ... plus this much of the sum of the gap's terms' magnitudes: the duality gap cancels
    # large terms on badly scaled QPs (ch. 6, k_f = 1e6 N/m), so rounding scales with them.
    "certificate_vs_qpsolvers_rel": 1e-12,
    # Book ch. 4 single obstacle: steady tracking error (m), t > 5 s, "< 1e-4 m" (Sect. 4.4.2).
    "ch4_steady_tracking_error": 1e-4,
    # Book ch. 4: key-point distance held at d = 0.1 m; allowed dip below d (m).
    "ch4_distance_dip": 1e-4,
    # Same with the RNN tracking in the loop ("within a few mm", issue 4): allowed dip (m).
    "ch4_rnn_distance_dip": 3e-3,
    # RNN verdict: primal distance (rad/s) to the reference optimum that counts as reaching it
    # (the mid profile's tolerance).
    "rnn_primal_distance": 1e-6,
    # A book number counts as reproduced within this relative deviation (claims table).
    "claim_relative": 0.1,
    # "||theta - theta_ini|| = 0 at t = T, 2T": joint drift counted as zero (rad).
    "claim_joint_drift": 1e-2,
    # A force that "converges to F_d": steady force error (N).
    "claim_force_error": 0.1,
    # Compiled and pure-NumPy integration of the same network: same trajectory (max-norm).
    "compiled_vs_python": 1e-12,
    # Two code paths that write the same arrays (a compiled tick against the NumPy builder):
    # equal up to this many ulps of the array's largest entry (at least 1). Their sums run in
    # another order and their exp/log/tanh come from another library (LLVM's libm, NumPy's).
    "two_paths_ulps": 8.0,
}


def rounding_tolerance(expected: np.ndarray) -> float:
    """The absolute difference allowed between two code paths' ``expected`` array (``two_paths_ulps``)."""
    largest = float(np.max(np.abs(expected), initial=1.0))
    return CHECKS["two_paths_ulps"] * float(np.finfo(float).eps) * largest
