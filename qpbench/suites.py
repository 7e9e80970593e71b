"""Suites: named sets of problems, built by registered builders and cached, or directories of files.

Builders are registered with :func:`register_suite`, by the plug-ins of the ``qpbench.suites``
entry-point group (this project's book suites, ``qpbench.problems``, register ``default`` that
way; see :mod:`qpbench.plugins`). A built suite is cached as ``.npz`` files under
``$QPBENCH_CACHE/suites/``, keyed by a hash of the code of qpbench and of the builder's package
(the newest :data:`KEPT_BUILDS` builds of a suite are kept), and the reference optimum of each
of its problems is computed then and cached with it (keyed by the problem's content, so that
the same problem in two suites shares one reference).
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from .cache import cache_dir
from .exceptions import ProblemFileError, ProblemNotFound, QPBenchError, SuiteError
from .io import load_mat, load_qp, save_qp
from .plugins import load_plugins
from .qp import QP
from .reference import compute_reference
from .test_sets import is_test_set, load_test_set

SuiteBuilder = Callable[[], list[QP]]
#: Cached builds kept per suite, the current one included.
KEPT_BUILDS = 4

_SUITES: dict[str, SuiteBuilder] = {}


def register_suite(name: str, builder: SuiteBuilder) -> None:
    """Make ``builder()`` (a deterministic list of QPs with unique ids) the suite called ``name``."""
    _SUITES[name] = builder


def list_suites() -> list[str]:
    """Names of the registered suites, sorted."""
    load_plugins("suites")
    return sorted(_SUITES)


def code_hash(*modules: str) -> str:
    """Hash of the ``.py`` files of qpbench and of the top-level packages of ``modules``."""
    packages = {"qpbench"} | {module.partition(".")[0] for module in modules}
    digest = hashlib.sha256()
    for package in sorted(packages):
        root = Path(sys.modules[package].__file__ or "").parent
        for directory, _, files in sorted(os.walk(root, followlinks=True)):
            for name in sorted(f for f in files if f.endswith(".py")):
                digest.update((Path(directory) / name).read_bytes())
    return digest.hexdigest()[:16]


#: The problem files a suite directory may hold, and how each is read.
PROBLEM_FILES = {".npz": load_qp, ".mat": load_mat}


def load_suite(name: str = "default", use_cache: bool = True, invalid: list | None = None) -> list[QP]:
    """Problems of suite ``name``: a registered suite, a qpbenchmark test-set file ``FILE.py``
    (:mod:`qpbench.test_sets`), or a directory of problem files (qpsolvers' ``.npz``, and ``.mat``:
    qpbench's own or the Maros-Meszaros set's, :func:`~qpbench.io.load_mat`).

    With ``invalid`` (a list), a file of a directory that is not a valid problem, or of another kind
    (any file but a hidden one), is skipped and ``(file name, reason)`` appended to it: a bad file
    costs that problem, not the suite, and none is skipped unsaid.

    Raises
    ------
    ProblemNotFound
        If ``name`` is neither a registered suite nor a directory holding problem files.
    QPBenchError
        Without ``invalid``, if a file is not a valid problem; if two files share a problem id.
    """
    if name in list_suites():
        return _built_suite(name, use_cache)
    if is_test_set(name):
        return load_test_set(name)
    directory = Path(name)
    entries = sorted(p for p in directory.iterdir() if not p.name.startswith(".")) if directory.is_dir() else []
    files = [path for path in entries if path.is_file() and path.suffix in PROBLEM_FILES]
    kinds = " or ".join(PROBLEM_FILES)
    if not files:
        raise ProblemNotFound(
            f"unknown suite '{name}': expected one of {list_suites()} or a directory of {kinds} files"
        )
    problems, kept = [], []
    for path in entries:
        try:
            if path not in files:
                raise ProblemFileError(f"{path}: not a problem file (expected {kinds})")
            problems.append(PROBLEM_FILES[path.suffix](path))
            kept.append(path)
        except QPBenchError as error:
            if invalid is None:
                raise
            invalid.append((path.name, str(error)))
    _check_unique_ids(problems, [path.name for path in kept], str(directory))
    if not problems:
        raise ProblemNotFound(f"suite '{name}': none of its {len(files)} {kinds} files is a valid problem")
    return problems


def get_problem(problem_id: str, suite: str = "default") -> QP:
    """The problem ``problem_id`` of ``suite`` (``qpbench list problems`` lists them).

    Raises
    ------
    ProblemNotFound
        If the suite has no such problem (the message names a few it has).
    """
    problems = load_suite(suite)
    for qp in problems:
        if qp.problem_id == problem_id:
            return qp
    some = ", ".join(qp.problem_id for qp in problems[:3])
    raise ProblemNotFound(f"no problem {problem_id!r} in suite '{suite}' (it has {some}, ...: see `qpbench list`)")


def _built_suite(name: str, use_cache: bool) -> list[QP]:
    """The registered suite ``name``, from the cache when its code has not changed."""
    builder = _SUITES[name]
    directory = cache_dir() / "suites" / f"{name}-{code_hash(builder.__module__)}"
    index = directory / "index.txt"
    if use_cache and index.is_file():
        return [load_qp(directory / f"{pid}.npz") for pid in index.read_text().split()]
    try:
        problems = list(builder())
    except Exception as error:  # noqa: BLE001 - a plug-in's builder may raise anything
        raise SuiteError(
            f"suite '{name}': its builder {builder.__module__}.{builder.__qualname__} raised "
            f"{type(error).__name__}: {error}"
        ) from error
    wrong = [type(qp).__name__ for qp in problems if not isinstance(qp, QP)]
    if wrong or not problems:
        raise SuiteError(
            f"suite '{name}': its builder must return a non-empty list of QP objects, got "
            f"{len(problems)} items" + (f" including {wrong[0]}" if wrong else "")
        )
    _check_unique_ids(problems, [f"problem {i}" for i in range(len(problems))], f"suite '{name}'")
    if use_cache:
        _cache(problems, directory)
        _evict_old_builds(name, directory)
    return problems


def _evict_old_builds(name: str, current: Path) -> None:
    """Remove all but the newest :data:`KEPT_BUILDS` cached builds of suite ``name`` (every code
    change builds a new one; the ones kept serve other checkouts of other versions)."""
    pattern = re.compile(rf"{re.escape(name)}-[0-9a-f]{{16}}")
    builds = [d for d in current.parent.iterdir() if d.is_dir() and pattern.fullmatch(d.name) and d != current]
    builds.sort(key=lambda d: d.stat().st_mtime, reverse=True)
    for old in builds[KEPT_BUILDS - 1 :]:
        shutil.rmtree(old, ignore_errors=True)


def _cache(problems: list[QP], directory: Path) -> None:
    """Write the problems and their index into a fresh folder, then rename it to ``directory``.

    Readers see a whole suite or none; of two processes that build the same suite at once
    (parallel test workers), the first rename wins and the other's copy is dropped.
    """
    directory.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=directory.parent, prefix=f".{directory.name}."))
    try:
        for qp in problems:
            save_qp(qp, staging / f"{qp.problem_id}.npz")
            compute_reference(qp)  # cached under $QPBENCH_CACHE/references, keyed by the problem's content
        (staging / "index.txt").write_text("\n".join(qp.problem_id for qp in problems))
        if (directory / "index.txt").is_file():
            return  # another process cached it meanwhile
        if directory.exists():
            shutil.rmtree(directory)  # a damaged copy without its index
        os.rename(staging, directory)
    except OSError:
        if not (directory / "index.txt").is_file():
            raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _check_unique_ids(problems: list[QP], sources: list[str], where: str) -> None:
    """Raise if two problems share an id (results, references and diagnostics are keyed by it)."""
    seen: dict[str, str] = {}
    for qp, source in zip(problems, sources):
        if qp.problem_id in seen:
            raise ProblemFileError(
                f"{where}: problem id '{qp.problem_id}' is used by both {seen[qp.problem_id]} and {source}; "
                "ids must be unique within a suite"
            )
        seen[qp.problem_id] = source


def find_problem(problem_id: str, suite: str = "default") -> QP:
    """The problem ``problem_id`` of ``suite``, or the QP in the ``.npz`` file of that path."""
    if problem_id.endswith(".npz") or Path(problem_id).is_file():
        return load_qp(problem_id)
    for qp in load_suite(suite):
        if qp.problem_id == problem_id:
            return qp
    raise ProblemNotFound(f"no problem '{problem_id}' in suite '{suite}' (see `qpbench list`)")
