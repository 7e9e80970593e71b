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
# # Chapter 1: pseudo-inverse tracking with repeatability in the null space (book Sect. 1.3-1.4)
#
# The book's command (1.26a) is ``theta_dot = J^+ v + (I - J^+ J) K alpha``: the minimum-norm
# velocity for the task, plus the null-space pull ``alpha = theta_ini - theta`` weighted by K(t)
# (1.27). qpbench writes it as the equality-constrained QP whose optimum it is:
#
#     min 1/2 ||theta_dot - (theta_dot_j + K alpha)||^2   s.t.   J_hat theta_dot = v = J_hat theta_dot_j
#
# so every reference solver, the book's pseudo-inverse (`jmpi`) and the RNNs can be compared on it.

# %%
import numpy as np
from _teaching import duration, save_figure, solve_and_certify

from qpbench.problems.book import get_scenario
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
from qpbench.tolerances import PROFILES

scenario = get_scenario("ch1-circle-repeatability-corrected", duration=duration(3 * np.pi))
state = scenario.initial_state()
state["theta"] = state["theta"] + np.array([0.1, -0.2, 0.1, 0.0])  # away from theta_ini: alpha != 0
state["theta_dot_j"] = np.array([0.3, -0.2, 0.1, 0.05])  # the (1.26b) integrator's velocity: v = J_hat theta_dot_j
t = 0.9 * scenario.period  # late in the period, where the weight K(t) of (1.27) is on
print(f"K({t:.2f} s) = {scenario.K(t):.2f}")
qp = scenario.build_qp(state, t=t, problem_id="ch1-example")
print(qp, "book", " ".join(qp.metadata.equations))

# %% [markdown]
# ## The QP optimum is the book's pseudo-inverse formula
# `jmpi` solves the KKT system of the equality-constrained QP; with no inequality here it is the
# optimum, and it equals ``J^+ v + (I - J^+ J) K alpha`` computed by hand.

# %%
daqp = solve_and_certify(qp, "daqp")
jmpi = solve_and_certify(qp, "jmpi")
rnn = solve_and_certify(qp, "rnn-generic")
J, v = qp.A, qp.b
J_pinv = np.linalg.pinv(J)
K_alpha = -qp.q  # the objective is 1/2 ||x - (theta_dot_j + K alpha)||^2, see build_ch1_qp
formula = J_pinv @ v + (np.eye(qp.n) - J_pinv @ J) @ K_alpha
print(f"|daqp - formula| = {np.max(np.abs(daqp.x - formula)):.1e}")
print(f"|jmpi - formula| = {np.max(np.abs(jmpi.x - formula)):.1e}")

# %% [markdown]
# ## Closed loop: the circle of Sect. 1.4.3, repeatability term as corrected (see the scenario)

# %%
trajectory = simulate(scenario, loop_solver("daqp", scenario), PROFILES["mid"])
print(
    f"final tracking error {trajectory.measures['tracking_error'][-1]:.2e} m, "
    f"joint drift {trajectory.measures['joint_drift'][-1]:.3f} rad"
)
save_figure("ch1_repeatability.png", plot_closed_loop(trajectory, scenario, "daqp"))
