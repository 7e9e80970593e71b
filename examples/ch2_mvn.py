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
# $$
# \begin{aligned}
# \min_u\ & \tfrac12 \|u\|^2 && \text{(2.10a)}\\
# \text{s.t.}\ & J(\theta, \hat a)\, u = b_0 = \dot x_d + k (x_d - x) && \text{(2.6), (2.10b), block } \texttt{task}\\
# & u \in \Omega,\ \text{the escape-velocity box} && \text{(2.10c), box } \texttt{escape\_velocity}
# \end{aligned}
# $$
#
# solved online by the network (2.12): $\varepsilon \dot u = -u + P_\Omega(-J^T\lambda)$,
# $\varepsilon \dot\lambda = J u - b_0$.

# %%
import numpy as np
from _teaching import save_figure

from qpbench.certificate import compute_certificate
from qpbench.problems.book import get_scenario
from qpbench.problems.ch2.mvn import Ch2Inputs, build_ch2_qp
from qpbench.problems.loop.simulation import simulate
from qpbench.reference import compute_reference
from qpbench.reports.figures import plot_convergence
from qpbench.rnn import RNNSolver
from qpbench.solvers import get_solver
from qpbench.teaching import grade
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
profile = PROFILES["high"]
results = {}
for name in ("daqp", "osqp", "rnn-ch2-printed", "rnn-lvi-equilibrated"):
    result = results[name] = get_solver(name).solve(qp, profile)
    if not result.found:
        print(f"{name:>22}: {result.status.value} - {result.reason}")
        continue
    certificate = compute_certificate(qp, result.x, result.y, result.z, result.z_box)
    failures = certificate.failures(profile)
    print(f"{name:>22}: {result.status.value}, certified at {profile.name}: {not failures}", *failures)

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
print(grade("ch2-euler-step", euler_step))
print(grade("ch2-empty-box", prediction))
