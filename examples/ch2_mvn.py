# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Chapter 2: minimum velocity norm with an estimated Jacobian (book Sect. 2.2-2.4)
#
# JACO2 tracks a tilted circle with uncertain link lengths a_hat. Per tick, (2.10):
#
#     min 1/2 ||u||^2   s.t.   J(theta, a_hat) u = b_0 = xd_dot + k (x_d - x)   (2.6), (2.10b)
#                              u in the escape-velocity box                      (2.10c)
#
# solved online by the network (2.12): ``eps u' = -u + P(-J^T lambda)``, ``eps lambda' = J u - b_0``.

# %%
import numpy as np
from _teaching import save_figure, solve_and_certify

from qpbench.problems.book import get_scenario
from qpbench.problems.ch2.mvn import Ch2Inputs, build_ch2_qp
from qpbench.problems.loop.simulation import simulate
from qpbench.reference import compute_reference
from qpbench.reports.figures import plot_convergence
from qpbench.rnn import RNNSolver
from qpbench.solvers import get_solver
from qpbench.tolerances import PROFILES

scenario = get_scenario("ch2-circle")
# The book's start is 0.2 m off the circle and the first ticks are infeasible (the speed box is too
# small for k = 8); half a second in, with DAQP in the loop, they are not.
start = simulate(get_scenario("ch2-circle", duration=0.5), get_solver("daqp"), PROFILES["mid"])
theta, a_hat, t = start.theta[-1], scenario.a_hat0, 0.5
x_d, xd_dot = scenario.path(t)
x = scenario.robot.compute_position(theta)  # measured on the true arm
inputs = Ch2Inputs(scenario.robot, theta, a_hat, x, x_d, xd_dot, scenario.k, scenario.limits, scenario.alpha, t)
qp = build_ch2_qp(inputs, problem_id="ch2-example")
print(qp, "book", " ".join(qp.metadata.equations))

# %% [markdown]
# ## Reference solver against the book's network (2.12) and the LVI network

# %%
for name in ("daqp", "osqp", "rnn-ch2-printed", "rnn-lvi-equilibrated"):
    solve_and_certify(qp, name)

# %% [markdown]
# ## How the networks converge: residual and distance to the optimum vs time in units of eps

# %%
x_ref = compute_reference(qp).x
curves = {}
for variant in ("rnn-ch2-printed", "rnn-generic", "rnn-lvi-equilibrated"):
    result = RNNSolver(variant, history_every=10).solve(qp, PROFILES["high"])
    history = result.extras["history"]
    distance = abs(result.extras["history_x"] - x_ref).max(axis=1)
    curves[variant] = np.column_stack([history[:, 0], history[:, 1], distance])
    print(f"{variant}: {result.iterations} Euler steps, {result.extras['time_eps']:.0f} eps")
save_figure("ch2_mvn.png", plot_convergence(curves, "ch2-example"))
