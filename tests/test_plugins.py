"""Plug-ins: the example package in examples/plugin, installed, adds a solver and a suite;
broken plug-ins and broken suite builders cost themselves, not the run."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from qpbench import plugins, suites
from qpbench.exceptions import QPBenchError
from qpbench.qp import QP, Metadata
from qpbench.solvers import list_solvers

PLUGIN = Path(__file__).resolve().parent.parent / "examples" / "plugin"


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    """The example plug-in installed (with its entry points) into a folder of its own."""
    target = tmp_path_factory.mktemp("plugin")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(PLUGIN),
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    return target


def _qpbench(plugin_path: Path, *args: str, cache: Path | None = None) -> subprocess.CompletedProcess:
    """``qpbench ARGS`` with the plug-in on the path (and a cache of its own where given)."""
    env = {**os.environ, "PYTHONPATH": str(plugin_path), **({"QPBENCH_CACHE": str(cache)} if cache else {})}
    return subprocess.run(
        [sys.executable, "-m", "qpbench", *args], capture_output=True, text=True, env=env, timeout=300
    )


def test_installed_plugin_adds_a_solver_and_a_suite(plugin_path, tmp_path):
    listed = _qpbench(plugin_path, "list", "solvers", cache=tmp_path)
    assert listed.returncode == 0, listed.stderr
    assert "example-kkt" in listed.stdout and "rnn-generic" in listed.stdout  # beside the built-in plug-in
    assert "example-equality" in _qpbench(plugin_path, "list", "suites", cache=tmp_path).stdout
    checked = _qpbench(
        plugin_path, "check", "--suite", "example-equality", "--solver", "example-kkt", "--no-progress", cache=tmp_path
    )
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "1 solver(s) x 5 problems at profile mid: all passed" in checked.stdout


def test_plugin_solver_runs_beside_the_built_in_ones(plugin_path, tmp_path):
    out = tmp_path / "run"
    ran = _qpbench(
        plugin_path,
        "run",
        "--suite",
        "example-equality",
        "--solver",
        "example-kkt",
        "--solver",
        "daqp",
        "--profile",
        "mid",
        "--repeats",
        "1",
        "--in-process",
        "--out",
        str(out),
        "--no-progress",
        cache=tmp_path,
    )
    assert ran.returncode == 0, ran.stderr
    import pandas as pd

    rows = pd.read_parquet(out / "results.parquet")
    assert set(rows["solver"]) == {"example-kkt", "daqp"}
    assert rows["certified"].all()  # exact KKT solves agree with DAQP's and pass the certificate


def test_plugin_solver_says_unsupported_where_it_does_not_apply(plugin_path, default_suite):
    checked = _qpbench(
        plugin_path, "check", "--chapter", "2", "--solver", "example-kkt", "--in-process", "--no-progress"
    )
    assert checked.returncode == 0, checked.stderr
    assert "28 of 28 answers not checked: unsupported" in checked.stdout  # never a wrong answer


class _BrokenEntryPoint:
    name, value, group = "broken", "no_such_module_xyz", "qpbench.solvers"

    def load(self):
        raise ImportError("No module named 'no_such_module_xyz'")


def test_broken_plugin_is_reported_and_costs_only_itself(monkeypatch, caplog):
    real = metadata.entry_points
    monkeypatch.setattr(plugins, "_loaded", set())
    monkeypatch.setattr(plugins, "_errors", {})
    monkeypatch.setattr(logging.getLogger("qpbench"), "propagate", True)  # the CLI, run earlier, may own it
    caplog.set_level(logging.WARNING, logger="qpbench")  # and may have set it to -q's level
    monkeypatch.setattr(plugins.metadata, "entry_points", lambda group: [_BrokenEntryPoint(), *real(group=group)])
    solvers = list_solvers()
    assert "rnn-generic" in solvers  # the working plug-in still registers
    assert "qpbench.solvers:broken" in plugins.plugin_errors()
    assert "no_such_module_xyz" in caplog.text


def _tiny(problem_id: str = "tiny") -> QP:
    return QP(np.eye(2), np.ones(2), metadata=Metadata(problem_id=problem_id))


@pytest.mark.parametrize(
    "builder, message",
    [
        (lambda: 1 / 0, "raised ZeroDivisionError"),
        (lambda: ["not a QP"], "including str"),
        (lambda: [], "non-empty list"),
        (lambda: [_tiny(), _tiny()], "problem id 'tiny' is used by both"),
    ],
    ids=["raises", "not-qp", "empty", "duplicate-ids"],
)
def test_bad_suite_builder_is_a_clear_error(monkeypatch, builder, message):
    monkeypatch.setitem(suites._SUITES, "bad-suite", builder)
    with pytest.raises(QPBenchError, match=message) as caught:
        suites.load_suite("bad-suite", use_cache=False)
    assert isinstance(caught.value, QPBenchError)


def test_a_new_build_keeps_only_the_newest_cached_builds_of_its_suite(monkeypatch, tmp_path):
    monkeypatch.setenv("QPBENCH_CACHE", str(tmp_path))
    monkeypatch.setitem(suites._SUITES, "tiny-suite", lambda: [_tiny()])
    root = tmp_path / "suites"
    for i in range(6):  # builds of earlier code versions, oldest first
        old = root / f"tiny-suite-{i:016x}"
        old.mkdir(parents=True)
        (old / "index.txt").write_text("tiny")
        os.utime(old, (1e9 + i, 1e9 + i))
    other = root / "tiny-suite-extra-0000000000000000"  # another suite's name: not touched
    other.mkdir()
    assert [qp.problem_id for qp in suites.load_suite("tiny-suite")] == ["tiny"]
    kept = sorted(d.name for d in root.iterdir() if d.name.startswith("tiny-suite-") and d != other)
    assert len(kept) == suites.KEPT_BUILDS and f"tiny-suite-{5:016x}" in kept and f"tiny-suite-{0:016x}" not in kept
    assert other.is_dir()
