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
# the joint torque $\tau = J^T F$. Per tick, (6.20):
#
# $$
# \begin{aligned}
# \min_\omega\ & \|A J \omega - r_r\|^2 + (H^T J^T F_d)^T \omega,
#   \quad H = \partial (J^T F_d)/\partial\theta\ \text{(Pinocchio)} && \text{(6.12), (6.20a)}\\
# \text{s.t.}\ & A J \omega = r_r\ \ \text{(motion rows along the surface, force rows along the normal)}
#   && \text{(6.16), (6.20b), block } \texttt{motion\_force}\\
# & \beta(\tau^{min} - \tau) \le H \omega + J^T \dot F_d \le \beta(\tau^{max} - \tau)
#   && \text{(6.18), block } \texttt{torque\_rate}\\
# & \omega \in \Omega,\ \text{the escape-velocity box} && \text{(6.17), box } \texttt{escape\_velocity}
# \end{aligned}
# $$
#
# Its structure is a trap for solvers and networks: the four equality rows have rank 2 and P is
# only positive semidefinite. qpbench's diagnostics say so before anything is solved.

# %%
from _teaching import duration, qp_after, save_figure

from qpbench.certificate import compute_certificate
from qpbench.diagnostics import compute_diagnostics
from qpbench.problems.book import get_scenario
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
from qpbench.solvers import get_solver
from qpbench.teaching import grade
from qpbench.tolerances import PROFILES

scenario = get_scenario("ch6-fixed-point", duration=duration(10.0))
qp = qp_after("ch6-fixed-point", 3.0)  # the QP 3 s into the run (the first ticks are infeasible)
print(qp, "book", " ".join(qp.metadata.equations))
for warning in compute_diagnostics(qp).warnings:
    print("  diagnostic:", warning)

# %% [markdown]
# ## Reference solvers, and the networks
# Plain Euler on the book's network needs a step of ~1e-6 eps (stiff force rows). The networks on
# the equilibrated QP (unit-norm rows; the objective, an augmented term $\|AJ\omega - r_r\|^2$
# constant on the feasible set, replaced by a unit one) are the improved neural solvers.

# %%
profile = PROFILES["mid"]
results = {}
for name in ("daqp", "clarabel", "rnn-ch6-corrected", "rnn-generic-equilibrated", "rnn-lvi-equilibrated"):
    result = results[name] = get_solver(name).solve(qp, profile)
    if not result.found:
        print(f"{name:>22}: {result.status.value} - {result.reason}")
        continue
    certificate = compute_certificate(qp, result.x, result.y, result.z, result.z_box)
    failures = certificate.failures(profile)
    print(f"{name:>22}: {result.status.value}, certified at {profile.name}: {not failures}", *failures)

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

# %% [markdown]
# ## Exercises (graded by qpbench; solutions in `examples/solutions/`)
# 1. **The network's Euler step.** One explicit-Euler step of length $\tau$ (units of
#    $\varepsilon$) of $\varepsilon \dot\xi = P_\Omega(K\xi + c) - \xi$; qpbench runs it to the
#    equilibrium on this chapter's problems (on the equilibrated QP: unit rows, the augmented
#    term replaced) and certifies the answer.
# 2. **Predict the status** of this chapter's QP with its joint-velocity box shrunk to zero.


# %%
def euler_step(xi, K, c, lower, upper, tau):
    """The state after one explicit-Euler step of eps xi' = P(K xi + c) - xi."""
    return None  # your code here


prediction = None  # your answer: a status such as "solved"
print(grade("ch6-euler-step", euler_step))
print(grade("ch6-empty-box", prediction))
