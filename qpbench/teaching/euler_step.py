"""Exercise ``chN-euler-step``: one explicit-Euler step of the projection network.

The student writes ``euler_step(xi, K, c, lower, upper, tau)``: the state after one step of
length ``tau`` (units of eps) of ``eps xi' = P(K xi + c) - xi``, ``P`` the projection onto the box
``[lower, upper]`` (SPEC Sect. 5, (4.24)). It is checked on the chapter's problems against the
network's own step from a random state, then run from zero to the network's equilibrium and its
answer certified at the mid profile.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.certificate import compute_certificate
from qpbench.rnn.network import AffineNetwork, stable_step
from qpbench.rnn.variants import VARIANTS
from qpbench.tolerances import PROFILES

from .exercise import Exercise, Grade, chapter_problems, state_entry

#: Steps the student's Euler loop may take to reach the equilibrium, and its natural-residual target.
BUDGET, TARGET = 30_000, 1e-9


@dataclass(frozen=True)
class EulerStep(Exercise):
    """The Euler-step exercise of one chapter, on the network ``variant``."""

    name: str
    chapter: int
    variant: str
    prompt: str = (
        "def euler_step(xi, K, c, lower, upper, tau): return the state after one explicit-Euler step "
        "of length tau of eps xi' = P(K xi + c) - xi, P the projection onto [lower, upper]"
    )

    def check(self, answer: object) -> Grade:
        """Compare one step with the network's, then run the answer to the equilibrium and certify it."""
        if not callable(answer):
            return self.fail(f"the answer is a {type(answer).__name__}, expected a function {self.prompt[4:40]}...")
        rng = np.random.default_rng(0)
        problems = chapter_problems(self.chapter)
        for checked, qp in enumerate(problems):
            network = VARIANTS[self.variant].build(qp)
            tau = stable_step(network)
            xi = rng.normal(size=network.size)
            wrong = self._compare_step(answer, network, xi, tau)
            if wrong is not None:
                return self.fail(f"{qp.problem_id}: {wrong}", checked)
            wrong = self._run(answer, network, tau)
            if wrong is not None:
                return self.fail(f"{qp.problem_id}: {wrong}", checked)
        return Grade(
            self.name, True, f"certified at mid on {len(problems)} chapter-{self.chapter} problems", len(problems)
        )

    def _compare_step(self, answer, network: AffineNetwork, xi: np.ndarray, tau: float) -> str | None:
        expected = xi + tau * network.rhs(xi)
        got, failed = self.call(answer, xi.copy(), network.K, network.c, network.lower, network.upper, tau)
        if failed is not None:
            return failed.message
        got = np.asarray(got, dtype=float) if got is not None else None
        if got is None or got.shape != expected.shape:
            return (
                f"one step returned {None if got is None else got.shape}, expected an array of shape {expected.shape}"
            )
        bad = np.flatnonzero(~np.isclose(got, expected, rtol=1e-9, atol=1e-12))
        if not bad.size:
            return None
        i = int(bad[0])
        hint = ""
        inside = network.K @ xi + network.c
        if not network.lower[i] <= inside[i] <= network.upper[i]:
            box = f"[{network.lower[i]:g}, {network.upper[i]:g}]"
            hint = f" (K xi + c is {inside[i]:.4g} there, outside {box}: projected onto it?)"
        return (
            f"one step from a random state differs at {len(bad)} entries, first at {state_entry(network.qp, i)}: "
            f"got {got[i]:.6g}, expected {expected[i]:.6g}{hint}"
        )

    def _run(self, answer, network: AffineNetwork, tau: float) -> str | None:
        xi = network.initial_state()
        for _ in range(BUDGET):
            if network.natural_residual(xi) <= TARGET:
                break
            stepped, failed = self.call(answer, xi, network.K, network.c, network.lower, network.upper, tau)
            if failed is not None:
                return failed.message
            xi = np.asarray(stepped, dtype=np.float64)
        certificate = compute_certificate(network.qp, *network.split(xi))
        failures = certificate.failures(PROFILES["mid"])
        if failures:
            fields = ", ".join(f"{f} = {getattr(certificate, f):.3g}" for f in failures)
            return f"after {BUDGET} steps the answer fails the certificate at mid: {fields}"
        return None
