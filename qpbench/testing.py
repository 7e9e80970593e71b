"""Helpers for a user's own test suite: assert that a solver is certified on qpbench's suites.

.. code-block:: python

    import pytest
    from qpbench.testing import assert_certified, suite_problems

    def test_my_solver_on_chapter_4():
        assert_certified(MySolver(), chapters=(4,), profile="mid")

    @pytest.mark.parametrize("qp", suite_problems(chapters=(2,)), ids=lambda qp: qp.problem_id)
    def test_my_solver_per_problem(qp):
        assert_certified(MySolver(), problems=[qp])

A failure lists every problem and certificate field that failed (see :class:`qpbench.check.Finding`).
"""

from __future__ import annotations

from collections.abc import Sequence

from .check import Finding, run_checks
from .defaults import DEFAULT_PROFILE
from .qp import QP
from .solvers import Solver, get_solver
from .suites import load_suite
from .tolerances import Profile, get_profile


def suite_problems(suite: str = "default", chapters: Sequence[int] | None = None) -> list[QP]:
    """The problems of ``suite`` (name or directory of .npz or .mat files), optionally only some chapters."""
    return [qp for qp in load_suite(suite) if chapters is None or qp.metadata.chapter in chapters]


def check_solver(
    solver: Solver | str,
    problems: Sequence[QP] | None = None,
    suite: str = "default",
    chapters: Sequence[int] | None = None,
    profile: str | Profile = DEFAULT_PROFILE,
) -> list[Finding]:
    """Everything ``solver`` (an object, a registered name or ``module:callable``) fails on the problems."""
    solver = get_solver(solver) if isinstance(solver, str) else solver
    problems = list(problems) if problems is not None else suite_problems(suite, chapters)
    chosen = get_profile(profile) if isinstance(profile, str) else profile
    return run_checks(problems, {solver.name: solver}, chosen, in_process=True).findings


def assert_certified(
    solver: Solver | str,
    problems: Sequence[QP] | None = None,
    suite: str = "default",
    chapters: Sequence[int] | None = None,
    profile: str | Profile = DEFAULT_PROFILE,
) -> None:
    """Raise ``AssertionError`` listing every failed check of ``solver`` (see :func:`check_solver`).

    ``profile`` is a profile's name (``mid``) or a :class:`~qpbench.tolerances.Profile`.
    """
    __tracebackhide__ = True  # pytest shows the caller's line, not qpbench's frames
    findings = check_solver(solver, problems, suite, chapters, profile)
    if findings:
        shown = "\n".join(str(f) for f in findings[:20])
        more = f"\n... and {len(findings) - 20} more" if len(findings) > 20 else ""
        name = profile if isinstance(profile, str) else profile.name
        raise AssertionError(
            f"{solver_name(solver)}: {len(findings)} failed check(s) at profile {name}:\n{shown}{more}"
        )


def solver_name(solver: Solver | str) -> str:
    """A solver's name, or the name it was asked for by."""
    return solver if isinstance(solver, str) else solver.name
