"""What the chapter examples share: where figures go, the fast switch, a harvested QP (plotting and set-up
only: each notebook solves and certifies in its own cells).

The examples are jupytext percent scripts: ``python examples/ch4_obstacle.py`` runs one, and
Jupyter (with jupytext) opens it as a notebook, where the figures show inline. Figures are drawn
without pyplot, so no matplotlib backend is forced on anyone.
"""

from __future__ import annotations

import os
from pathlib import Path

from qpbench.qp import QP
from qpbench.solvers import get_solver
from qpbench.tolerances import PROFILES

#: Figures are written here (``QPBENCH_EXAMPLES_OUT``, default ``results/examples``).
OUT = Path(os.environ.get("QPBENCH_EXAMPLES_OUT", "results/examples"))
#: ``QPBENCH_EXAMPLES_FAST=1`` (the test suite) shortens the closed loops to ``FAST_DURATION``.
FAST = os.environ.get("QPBENCH_EXAMPLES_FAST") == "1"
FAST_DURATION = 0.5


def duration(full: float) -> float:
    """The closed-loop duration to simulate (s)."""
    return min(full, FAST_DURATION) if FAST else full


def qp_after(scenario_name: str, seconds: float) -> QP:
    """The scenario's QP ``seconds`` into a run with DAQP in the loop (past the start transient,
    whose first ticks are often infeasible), as the suite harvests it."""
    from qpbench.problems.book import get_scenario
    from qpbench.problems.loop.simulation import simulate

    scenario = get_scenario(scenario_name, duration=seconds)
    ticks = round(seconds / scenario.dt)
    trajectory = simulate(scenario, get_solver("daqp"), PROFILES["mid"], harvest_every=ticks - 1)
    return trajectory.harvested[-1]


def save_figure(name: str, png: bytes) -> None:
    """Write a PNG figure to :data:`OUT`, say where, and show it inline when run as a notebook
    (nothing returned: a notebook's last cell would show the path's repr beside the figure)."""
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / name
    path.write_bytes(png)
    print(f"figure: {path}")
    show_figure(png)


def show_figure(png: bytes) -> None:
    """Show a PNG figure inline when run as a notebook (as a script: nowhere, it is not saved)."""
    if _in_notebook():
        from IPython.display import Image, display

        display(Image(data=png))


def _in_notebook() -> bool:
    """Whether this runs in a Jupyter kernel (where figures are shown inline)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")
