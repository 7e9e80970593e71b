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
# # Chapter 3: admittance force control of the 7-DOF iiwa (book Sect. 3.2-3.4)
#
# The end effector presses with F_d = 20 N on the plane z = 0.094 m. The admittance law (3.9)
# turns the force error into a reference velocity along the normal,
# ``x_r' = K_d^-1 F_d - K_d^-1 K_p (x - x_d) + xd_dot``, and (3.10) asks for
#
# $$
# \begin{aligned}
# \min_\omega\ & \|\omega\|^2 && \text{(3.10a)}\\
# \text{s.t.}\ & J(\theta, \hat a)\, \omega = \dot x_r,\ \ \dot x_r = K_d^{-1} F_d - K_d^{-1} K_p (x - x_d) + \dot x_d
#   && \text{(3.9), (3.10b), block } \texttt{admittance}\ \text{(6 rows)}\\
# & \omega \in \Omega,\ \text{the escape-velocity box} && \text{(3.10c-d), box } \texttt{escape\_velocity}
# \end{aligned}
# $$
#
# Sect. 3.4.2 compares the QP with the pseudo-inverse (JMPI) controller, which ignores the limits.

# %%
import numpy as np
from _teaching import duration, qp_after, save_figure

from qpbench.certificate import compute_certificate
from qpbench.problems.book import get_scenario
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
from qpbench.solvers import get_solver
from qpbench.teaching import grade
from qpbench.tolerances import PROFILES

scenario = get_scenario("ch3-comparison", duration=duration(3.0))
qp = qp_after("ch3-comparison", 0.3)  # the QP 0.3 s into the run (the first ticks are infeasible)
print(qp, "book", " ".join(qp.metadata.equations))
print(qp.metadata.description)

# %% [markdown]
# ## At the start: the QP respects the speed limits, JMPI does not
# The nominal network (3.8) as printed has no ``J omega`` term in its multiplier dynamics: the
# run shows that it cannot converge; with (3.11b)'s term it does.

# %%
profile = PROFILES["high"]
results = {}
for name in ("daqp", "jmpi", "rnn-ch3-printed", "rnn-ch3-corrected"):
    result = results[name] = get_solver(name).solve(qp, profile)
    if not result.found:
        print(f"{name:>22}: {result.status.value} - {result.reason}")
        continue
    certificate = compute_certificate(qp, result.x, result.y, result.z, result.z_box)
    failures = certificate.failures(profile)
    print(f"{name:>22}: {result.status.value}, certified at {profile.name}: {not failures}", *failures)
    print(f"{'':>24}peak |omega_i| = {np.max(np.abs(result.x)):.2f} rad/s (limit 2)")

# %% [markdown]
# ## Closed loop: QP controller against the JMPI baseline (Fig. 3.4)

# %%
runs = {}
for name in ("ch3-comparison", "ch3-comparison-jmpi"):
    loop = get_scenario(name, duration=duration(3.0))
    runs[name] = simulate(loop, loop_solver("daqp", loop), PROFILES["mid"])
    speed = np.linalg.norm(runs[name].u, axis=1).max()
    print(f"{name}: peak ||omega|| {speed:.2f} rad/s, final force error {runs[name].measures['force_error'][-1]:.2e} N")
save_figure("ch3_admittance.png", plot_closed_loop(runs["ch3-comparison"], scenario, "daqp"))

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
print(grade("ch3-euler-step", euler_step))
print(grade("ch3-empty-box", prediction))
