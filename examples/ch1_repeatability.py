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
# $$
# \min_{\dot\theta}\ \tfrac12 \big\|\dot\theta - (\dot\theta_j + K\alpha)\big\|^2
# \quad\text{s.t.}\quad \hat J \dot\theta = v = \hat J \dot\theta_j
# \qquad \text{(1.26a)-(1.27), block } \texttt{task}
# $$
#
# so every reference solver, the book's pseudo-inverse (`jmpi`) and the RNNs can be compared on it.

# %%
import numpy as np
from _teaching import duration, save_figure

from qpbench.certificate import compute_certificate
from qpbench.problems.book import get_scenario
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
from qpbench.solvers import get_solver
from qpbench.teaching import grade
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
profile = PROFILES["high"]
results = {}
for name in ("daqp", "jmpi", "rnn-generic"):
    result = results[name] = get_solver(name).solve(qp, profile)
    if not result.found:
        print(f"{name:>22}: {result.status.value} - {result.reason}")
        continue
    certificate = compute_certificate(qp, result.x, result.y, result.z, result.z_box)
    failures = certificate.failures(profile)
    print(f"{name:>22}: {result.status.value}, certified at {profile.name}: {not failures}", *failures)
daqp, jmpi = results["daqp"], results["jmpi"]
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

# %% [markdown]
# ## Exercises (graded by qpbench; solutions in `examples/solutions/`)
# 1. **The network's Euler step.** One explicit-Euler step of length $\tau$ (units of
#    $\varepsilon$) of $\varepsilon \dot\xi = P_\Omega(K\xi + c) - \xi$; qpbench runs it to the
#    equilibrium on this chapter's problems and certifies the answer.
# 2. **Predict the status** of this chapter's QP with its joint-velocity box shrunk to zero.


# %%
def euler_step(xi, K, c, lower, upper, tau):
    """The state after one explicit-Euler step of eps xi' = P(K xi + c) - xi."""
    return None  # your code here


prediction = None  # your answer: a status such as "solved"
print(grade("ch1-euler-step", euler_step))
print(grade("ch1-empty-box", prediction))
