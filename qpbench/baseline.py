"""Timing baselines: what ``qpbench baseline save`` measured, and the speed check against it.

A baseline holds, per solver, its paired time ratio to the anchor (DAQP) on each problem that
both certified (:mod:`qpbench.speed`), with what those ratios were measured on: the suite and
the content hash of the problems selected, the chapters and problem ids, the profile, the solver
set and the paired rounds, plus the qpbench version and CPU model they were measured with.
:func:`check_baseline_matches` refuses a check of anything else (naming the field); a check on
another CPU or qpbench version is warned about, since ratios move with both.

The speed check (:func:`compare_to_baseline`) divides, problem by problem, the ratio measured now
by the baseline's, and fails a solver only when the bootstrap interval of the geometric mean of
these slowdowns lies wholly above ``max_slowdown``: noise widens the interval, it does not fail.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from .cache import write_atomically
from .defaults import ANCHOR, MAX_SLOWDOWN
from .environment import cpu_model, describe_environment
from .exceptions import ResultsError
from .finding import Finding
from .qp import QP
from .solvers import Solver, list_solvers
from .speed import SPEED_ROUNDS, RatioEstimate, compute_paired_ratios, estimate_ratio
from .tolerances import Profile
from .version import __version__

log = logging.getLogger(__name__)

#: Format of the baseline file (1: geometric means of unpaired medians, no record of the solver set).
FORMAT = 2
#: The fields a check must share with its baseline; the others are the environment, warned about.
MEASURED = ("suite", "chapters", "problems", "profile", "anchor", "solver_set", "rounds", "suite_hash")
#: Fields whose change makes ratios less comparable, said in a warning.
ENVIRONMENT = ("cpu", "qpbench_version")


def selection_hash(problems: Sequence[QP]) -> str:
    """A hash of the selected problems' contents (order-free): the suite as it was measured."""
    digest = hashlib.sha256()
    for content in sorted(qp.content_hash for qp in problems):
        digest.update(content.encode())
    return digest.hexdigest()[:16]


def describe_measurement(
    suite: str,
    problems: Sequence[QP],
    profile: Profile,
    solver_names: Sequence[str],
    chapters: Sequence[int] | None,
    problem_ids: Sequence[str] | None,
    rounds: int,
    anchor: str = ANCHOR,
) -> dict:
    """What a baseline measures (the :data:`MEASURED` fields) and where (:data:`ENVIRONMENT`)."""
    return {
        "suite": suite,
        "suite_hash": selection_hash(problems),
        "chapters": sorted(set(chapters)) if chapters else None,
        "problems": sorted(set(problem_ids)) if problem_ids else None,
        "profile": profile.name,
        "anchor": anchor,
        "solver_set": sorted({*solver_names, anchor}),
        "rounds": rounds,
        "cpu": cpu_model(),
        "qpbench_version": __version__,
    }


def certified_problems(rows: pd.DataFrame, problems: Sequence[QP], anchor: str = ANCHOR) -> dict[str, list[QP]]:
    """Per solver of ``rows`` other than ``anchor``, the problems it and ``anchor`` both certified (suite order)."""
    certified = {name: set(group["problem"][group["certified"].astype(bool)]) for name, group in rows.groupby("solver")}
    both = {name: ids & certified.get(anchor, set()) for name, ids in certified.items() if name != anchor}
    return {name: [qp for qp in problems if qp.problem_id in ids] for name, ids in both.items()}


def measure_ratios(
    rows: pd.DataFrame,
    problems: Sequence[QP],
    solvers: Mapping[str, Solver],
    anchor: Solver,
    profile: Profile,
    rounds: int = SPEED_ROUNDS,
) -> dict[str, RatioEstimate]:
    """Each solver's paired ratio to ``anchor`` on the problems both certified in ``rows``."""
    timed = certified_problems(rows, problems, ANCHOR)
    others = {name: solver for name, solver in solvers.items() if name != ANCHOR}
    return compute_paired_ratios(others, anchor, timed, profile, rounds)


def make_baseline(rows: pd.DataFrame, estimates: Mapping[str, RatioEstimate], measurement: dict) -> dict:
    """Baseline document: the measurement, then per solver its ratios and certified counts."""
    solvers = {}
    for solver, group in rows.groupby("solver"):
        estimate = estimates.get(str(solver))
        fields = estimate.as_dict() if estimate is not None else {"ratio": None, "problems": {}}
        solvers[str(solver)] = {
            "certified": int(group["certified"].sum()),
            "answers": int(len(group)),
            "time_ratio": fields["ratio"],  # the geometric mean of the per-problem ratios
            "interval": [fields.get("low"), fields.get("high")],
            "ratios": fields["problems"],
        }
    return {"qpbench_baseline": FORMAT, **measurement, "solvers": solvers, "environment": describe_environment()}


def check_baseline_matches(baseline: dict, path: str | Path, measurement: dict) -> None:
    """Raise :class:`ResultsError` naming the first :data:`MEASURED` field in which ``baseline`` differs.

    Time ratios over other problems, at another accuracy, against other solvers or over another
    number of rounds are not comparable; another CPU or qpbench version is logged as a warning.
    """
    for key in MEASURED:
        saved, now = baseline.get(key), measurement[key]
        if saved != now:
            raise ResultsError(
                f"baseline {path} was saved for {_describe(key, saved)}, this check runs {_describe(key, now)}: "
                f"save a new baseline with the same --suite/--chapter/--problem/--profile/--solver/--rounds"
            )
    for key in ENVIRONMENT:
        if baseline.get(key) != measurement[key]:
            log.warning("baseline %s was measured with %s %s, this check with %s", path, key, baseline.get(key),
                        measurement[key])  # fmt: skip


def _describe(key: str, value: object) -> str:
    if key in ("chapters", "problems"):
        return f"all {key}" if value is None else f"{key} {value}"
    if key == "solver_set":
        return f"solvers {value}"
    return f"{key} {value}"


def save_baseline(path: str | Path, baseline: dict) -> None:
    """Write ``baseline`` as JSON, atomically (NaN as null)."""
    text = json.dumps(baseline, indent=2, default=str).replace("NaN", "null") + "\n"
    write_atomically(Path(path), lambda temporary: Path(temporary).write_text(text, encoding="utf-8"))


def load_baseline(path: str | Path) -> dict:
    """Read a baseline written by :func:`save_baseline`.

    Raises
    ------
    ResultsError
        If the file is missing, not JSON, not a qpbench baseline of this format, names an anchor
        that is not a registered solver, or holds a ratio that is not a positive number.
    """
    try:
        baseline = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ResultsError(f"baseline {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ResultsError(f"baseline {path}: not a readable text file ({type(error).__name__})") from None
    except (json.JSONDecodeError, RecursionError, ValueError) as error:
        raise ResultsError(f"baseline {path}: not valid JSON ({str(error)[:100]})") from None
    if not isinstance(baseline, dict) or "solvers" not in baseline or "anchor" not in baseline:
        raise ResultsError(f"baseline {path}: expected a qpbench baseline (keys 'solvers', 'anchor')")
    if not isinstance(baseline["anchor"], str) or not isinstance(baseline["solvers"], dict):
        raise ResultsError(f"baseline {path}: 'anchor' must be a solver name and 'solvers' an object")
    if baseline["anchor"] not in list_solvers():  # a baseline names solvers, it never chooses code
        raise ResultsError(f"baseline {path}: anchor {baseline['anchor']!r} is not a registered solver")
    if baseline.get("qpbench_baseline") != FORMAT:
        raise ResultsError(
            f"baseline {path}: format {baseline.get('qpbench_baseline')!r}, expected {FORMAT}: "
            "save it again with this qpbench (`qpbench baseline save`)"
        )
    for solver, entry in baseline["solvers"].items():
        ratios = entry.get("ratios") if isinstance(entry, dict) else None
        if not isinstance(ratios, dict) or not all(_positive(v) for v in ratios.values()):
            raise ResultsError(f"baseline {path}: solvers.{solver}.ratios must map problems to positive numbers")
    return baseline


def _positive(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0


def compare_to_baseline(
    estimates: Mapping[str, RatioEstimate], baseline: dict, max_slowdown: float = MAX_SLOWDOWN
) -> tuple[dict[str, RatioEstimate], list[Finding]]:
    """Per solver the slowdown (ratio now / ratio then, on the problems both timed) and the findings.

    A solver fails when the slowdown's interval lies wholly above ``max_slowdown``.
    """
    slowdowns, findings = {}, []
    for solver, estimate in estimates.items():
        before = baseline["solvers"].get(solver, {}).get("ratios", {})
        now = estimate.per_problem
        common = [p for p in now if p in before]
        if not common:
            continue
        slowdown = estimate_ratio({p: now[p] / before[p] for p in common}, estimate.rounds)
        slowdowns[solver] = slowdown
        if slowdown.low > max_slowdown:
            findings.append(
                Finding(
                    solver,
                    f"{len(common)} problems both certified",
                    f"time ratio to {baseline['anchor']} / baseline's",
                    str(slowdown),
                    f"{max_slowdown:g}",
                )
            )
    return slowdowns, findings
