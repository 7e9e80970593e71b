"""A check's verdicts for machines: JUnit XML (CI test reports) and JSON.

JUnit: one ``<testsuite>`` named ``qpbench check``, one ``<testcase>`` per checked solver x
problem x profile (``classname`` the solver, ``name`` ``PROBLEM [PROFILE]``), a ``<failure>``
per failed check whose message names the field, its value and its limit, ``<skipped>`` where
nothing can be checked (``unsupported``, a non-convex QP), and with a baseline one ``speed``
test case per solver. JSON: the same as one document (:func:`describe_outcome`).

Exit codes of ``qpbench check`` (:data:`EXIT_CODES`): 0 every check passed, 1 a regression, 2
bad input (nothing was checked).
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from .cache import write_atomically
from .check import CheckOutcome
from .finding import Finding

#: ``qpbench check``'s exit codes.
EXIT_CODES = {0: "every check passed", 1: "a regression: an answer not certified, or slower", 2: "bad input"}


def _skipped(row: dict) -> str:
    """Why nothing of the row is checked, or ``""``."""
    if row["status"] == "unsupported":
        return f"unsupported: {row.get('reason') or 'outside the solver class'}"
    if not row.get("convex", True):
        return "the QP is not convex: no answer can be certified"
    return ""


def describe_outcome(outcome: CheckOutcome, checked: Sequence[str], profile: str, suite: str) -> dict:
    """The check as one JSON-ready document: verdict, exit code, findings, rows, speed."""
    by_case: dict[tuple[str, str], list[Finding]] = {}
    for finding in outcome.findings:
        by_case.setdefault((finding.solver, finding.problem), []).append(finding)
    cases = []
    for row in outcome.rows[outcome.rows["solver"].isin(checked)].to_dict("records"):
        found = by_case.get((row["solver"], row["problem"]), [])
        skipped = _skipped(row)
        cases.append(
            {
                "solver": row["solver"],
                "problem": row["problem"],
                "profile": row["profile"],
                "status": row["status"],
                "certified": bool(row["certified"]),
                "duals": row.get("duals", "returned"),
                "wall_time": _number(row["wall_time"]),
                "verdict": "fail" if found else ("skipped" if skipped else "pass"),
                "skipped": skipped,
                "findings": [f.as_dict() for f in found],
            }
        )
    speed = {
        solver: {
            "ratio": estimate.as_dict(),
            "slowdown": outcome.slowdowns[solver].as_dict() if solver in outcome.slowdowns else None,
            "findings": [f.as_dict() for f in outcome.speed_findings if f.solver == solver],
        }
        for solver, estimate in outcome.ratios.items()
    }
    return {
        "qpbench_check": 1,
        "verdict": "pass" if outcome.passed else "fail",
        "exit_code": 0 if outcome.passed else 1,
        "suite": suite,
        "profile": profile,
        "solvers": list(checked),
        "problems": sorted(set(outcome.rows["problem"])),
        "findings": [f.as_dict() for f in outcome.findings],
        "cases": cases,
        "speed": speed,
    }


def write_json(document: dict, path: str | Path) -> None:
    """Write :func:`describe_outcome`'s document (atomically; NaN as null)."""
    text = json.dumps(document, indent=2, allow_nan=False) + "\n"
    write_atomically(Path(path), lambda temporary: Path(temporary).write_text(text, encoding="utf-8"))


def write_junit(document: dict, path: str | Path) -> None:
    """Write :func:`describe_outcome`'s document as JUnit XML (atomically)."""
    suite = ET.Element("testsuite", name="qpbench check")
    counts = {"tests": 0, "failures": 0, "skipped": 0}
    for case in document["cases"]:
        element = ET.SubElement(
            suite,
            "testcase",
            classname=case["solver"],
            name=f"{case['problem']} [{case['profile']}]",
            time=f"{case['wall_time'] or 0.0:.6g}",
        )
        counts["tests"] += 1
        for finding in case["findings"]:
            _failure(element, Finding(**finding))
        counts["failures"] += bool(case["findings"])
        if case["verdict"] == "skipped":
            ET.SubElement(element, "skipped", message=case["skipped"])
            counts["skipped"] += 1
    for solver, measured in document["speed"].items():
        element = ET.SubElement(suite, "testcase", classname=solver, name=f"speed [{document['profile']}]")
        counts["tests"] += 1
        for finding in measured["findings"]:
            _failure(element, Finding(**finding))
        counts["failures"] += bool(measured["findings"])
        if measured["slowdown"] is None:
            ET.SubElement(element, "skipped", message="no problem timed both now and in the baseline")
            counts["skipped"] += 1
    for key, value in counts.items():
        suite.set(key, str(value))
    suite.set("errors", "0")
    tree = ET.ElementTree(suite)
    ET.indent(tree)
    write_atomically(Path(path), lambda temporary: tree.write(temporary, encoding="utf-8", xml_declaration=True))


def _failure(element: ET.Element, finding: Finding) -> None:
    message = f"{finding.field} = {finding.value} (limit {finding.limit})"
    ET.SubElement(element, "failure", message=message, type=finding.field).text = str(finding)


def _number(value: object) -> float | None:
    return float(value) if isinstance(value, (int, float)) and math.isfinite(value) else None  # type: ignore[arg-type]
