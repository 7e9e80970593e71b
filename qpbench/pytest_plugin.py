"""qpbench's pytest plugin (entry point ``pytest11``): certify your solver in your own tests.

Installed with qpbench, it needs no ``conftest.py``. It offers

- the marker ``@pytest.mark.qpbench_problems(suite="default", chapters=(4,), ids=(...))`` with
  the fixture ``qpbench_problem``: the test runs once per selected problem, with the problem id
  as its pytest id;
- the fixtures ``qpbench_suite`` (the default suite, built once per session) and
  ``qpbench_profile`` (the ``mid`` profile);
- :func:`qpbench.testing.assert_certified`, whose failure lists each problem and field that
  failed, without qpbench's own frames in the traceback::

    import pytest
    from qpbench.testing import assert_certified

    @pytest.mark.qpbench_problems(chapters=(4,))
    def test_my_solver(qpbench_problem):
        assert_certified(MySolver(), [qpbench_problem])
"""

from __future__ import annotations

import pytest

MARKER = "qpbench_problems"


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", f"{MARKER}(suite='default', chapters=None, ids=None): run once per problem (fixture qpbench_problem)"
    )


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrise ``qpbench_problem`` over the problems the marker selects (all of the default suite
    without one)."""
    if "qpbench_problem" not in metafunc.fixturenames:
        return
    from .testing import suite_problems

    marker = metafunc.definition.get_closest_marker(MARKER)
    options = dict(marker.kwargs) if marker else {}
    unknown = set(options) - {"suite", "chapters", "ids"}
    if unknown:
        raise pytest.UsageError(
            f"@pytest.mark.{MARKER}: unknown argument(s) {sorted(unknown)}; takes suite, chapters, ids"
        )
    from .exceptions import QPBenchError

    try:
        problems = suite_problems(options.get("suite", "default"), options.get("chapters"))
    except QPBenchError as error:
        raise pytest.UsageError(f"@pytest.mark.{MARKER}: {error}") from None
    if options.get("ids") is not None:
        wanted = set(options["ids"])
        missing = wanted - {qp.problem_id for qp in problems}
        if missing:
            raise pytest.UsageError(f"@pytest.mark.{MARKER}: no problem {sorted(missing)} in the selection")
        problems = [qp for qp in problems if qp.problem_id in wanted]
    if not problems:  # an empty parameter set would skip the test: a failure hidden
        raise pytest.UsageError(f"@pytest.mark.{MARKER}({_arguments(options)}) selects no problem")
    metafunc.parametrize("qpbench_problem", problems, ids=[qp.problem_id for qp in problems])


def _arguments(options: dict) -> str:
    return ", ".join(f"{key}={value!r}" for key, value in options.items())


@pytest.fixture(scope="session")
def qpbench_suite():
    """The default suite's problems (built once, then cached)."""
    from .suites import load_suite

    return load_suite("default")


@pytest.fixture
def qpbench_profile():
    """The ``mid`` profile (what ``qpbench check`` judges at by default)."""
    from .tolerances import PROFILES

    return PROFILES["mid"]
