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
# # Chapter 6: motion-force control with a torque-rate objective (book Sect. 6.2-6.5)
#
# The planar arm holds a point on the surface y = 0 and presses with 10 N; the redundancy lowers
# the joint torque ``tau = J^T F``. Per tick, (6.20):
#
#     min ||A J omega - r_r||^2 + (H^T J^T F_d)^T omega   with H = d(J^T F_d)/d theta (Pinocchio)
#     s.t. A J omega = r_r          (6.16): motion rows along the surface, force rows along the normal
#          torque-rate rows         (6.18)
#          omega in the escape box  (6.20c-d)
#
# Its structure is a trap for solvers and networks: the four equality rows have rank 2 and P is
# only positive semidefinite. qpbench's diagnostics say so before anything is solved.

# %%
from _teaching import duration, qp_after, save_figure, solve_and_certify

from qpbench.diagnostics import compute_diagnostics
from qpbench.problems.book import get_scenario
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
from qpbench.tolerances import PROFILES

scenario = get_scenario("ch6-fixed-point", duration=duration(10.0))
qp = qp_after("ch6-fixed-point", 3.0)  # the QP 3 s into the run (the first ticks are infeasible)
print(qp, "book", " ".join(qp.metadata.equations))
for warning in compute_diagnostics(qp).warnings:
    print("  diagnostic:", warning)

# %% [markdown]
# ## Reference solvers, and the networks
# Plain Euler on the book's network needs a step of ~1e-6 eps (stiff force rows); the LVI network
# on the equilibrated QP (unit-norm rows, ||P|| <= 2) is the improved neural solver.

# %%
for name in ("daqp", "clarabel", "rnn-ch6-corrected", "rnn-lvi-equilibrated"):
    solve_and_certify(qp, name, profile="mid")

# %% [markdown]
# ## Closed loop with and without the torque objective (Fig. 6.4d)

# %%
for name in ("ch6-fixed-point", "ch6-fixed-point-without-optimization"):
    loop = get_scenario(name, duration=duration(10.0))
    trajectory = simulate(loop, loop_solver("daqp", loop), PROFILES["mid"])
    torque = trajectory.measures["torque_norm_sq"][-1] ** 0.5
    print(f"{name}: final ||tau|| = {torque:.2f} N m")
    if name == "ch6-fixed-point":
        save_figure("ch6_motion_force.png", plot_closed_loop(trajectory, loop, "daqp"))
