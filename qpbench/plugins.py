"""Plug-ins: installed packages that add solvers and suites through entry points.

A package declares, in its ``pyproject.toml``, a module per group that registers what it
provides when it is imported (the model of pytest's ``pytest11`` plug-ins)::

    [project.entry-points."qpbench.solvers"]
    my_solvers = "my_package.solvers"      # calls qpbench.solvers.register_solver(...)

    [project.entry-points."qpbench.suites"]
    my_suites = "my_package.suites"        # calls qpbench.suites.register_suite(...)

qpbench's own networks (``qpbench.rnn``) and book suites (``qpbench.problems``) register the
same way. A plug-in that fails to import costs its own solvers or suites, not the run: the
failure is logged and listed by :func:`plugin_errors` (``qpbench list`` shows it).
"""

from __future__ import annotations

import logging
from importlib import metadata

#: Entry-point group of each kind of plug-in.
GROUPS = {"solvers": "qpbench.solvers", "suites": "qpbench.suites"}

_loaded: set[str] = set()
_errors: dict[str, str] = {}
log = logging.getLogger(__name__)


def load_plugins(kind: str) -> None:
    """Import, once, every module registered in the entry-point group of ``kind``."""
    group = GROUPS[kind]
    if group in _loaded:
        return
    _loaded.add(group)
    for entry_point in metadata.entry_points(group=group):
        try:
            entry_point.load()
        except Exception as error:  # noqa: BLE001 - a plug-in may raise anything while it imports
            reason = f"{type(error).__name__}: {error}"
            _errors[f"{group}:{entry_point.name}"] = reason
            log.warning("plug-in %s (%s = %s) failed to load: %s", group, entry_point.name, entry_point.value, reason)


def plugin_errors() -> dict[str, str]:
    """Plug-ins that failed to load, ``group:name`` -> reason."""
    return dict(_errors)
