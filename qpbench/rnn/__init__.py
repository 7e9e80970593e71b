"""The book's projection recurrent neural networks as qpbench solvers.

Importing this package registers, for every network of :data:`~qpbench.rnn.variants.VARIANTS`,
a compiled explicit-Euler cold-start solver under the variant's name (``rnn-generic``,
``rnn-ch4-printed``, ...), plus reference integrations of the generic network, left out of the
default ``qpbench run`` (name them with ``--solver``): ``rnn-generic-rk4``, ``rnn-generic-lsoda``
(SciPy) and ``rnn-generic-euler-python`` (pure NumPy); and ``rnn-generic-anderson``,
``rnn-lvi-anderson``: the same networks and equilibria, reached by the Anderson-accelerated
iteration of their Euler map (:func:`~qpbench.rnn.kernels.run_anderson`); and
``rnn-generic-equilibrated-polish``, ``rnn-generic-equilibrated-anderson-polish``: the equilibrated
generic network, Euler or Anderson, its state polished (:mod:`~qpbench.rnn.polish`: the KKT
point of the active set the state shows, certified on the QP as stated).
"""

from functools import partial

from qpbench.solvers.registry import register_solver

from .static import Budget, RNNSolver
from .tracking import TrackingRNN
from .variants import VARIANTS

for _name in VARIANTS:
    register_solver(_name, partial(RNNSolver, _name))
register_solver("rnn-generic-rk4", lambda: RNNSolver("rnn-generic", method="rk4"), default=False)
register_solver("rnn-generic-lsoda", lambda: RNNSolver("rnn-generic", method="lsoda"), default=False)
register_solver("rnn-generic-euler-python", lambda: RNNSolver("rnn-generic", backend="python"), default=False)
#: The accelerated solvers: the generic networks, Anderson-accelerated (a named variant each).
ACCELERATED = ("rnn-generic-anderson", "rnn-lvi-anderson")
for _name in ACCELERATED:
    register_solver(_name, partial(RNNSolver, _name.removesuffix("-anderson"), method="anderson"))

#: The polishing solvers: the equilibrated generic network whose state is polished (by iteration method).
POLISHED = {"rnn-generic-equilibrated-polish": "euler", "rnn-generic-equilibrated-anderson-polish": "anderson"}
for _name, _method in POLISHED.items():
    register_solver(_name, partial(RNNSolver, "rnn-generic-equilibrated", method=_method, polish=True))

__all__ = ["ACCELERATED", "POLISHED", "Budget", "RNNSolver", "TrackingRNN", "VARIANTS"]
