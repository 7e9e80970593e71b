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
# # Chapter 4: obstacle avoidance as inequality rows (book Sect. 4.2-4.4)
#
# The planar 4-link arm tracks a circle while its key points $A_1, \dots, A_7$ keep a distance
# $d = 0.1$ m from an obstacle point $O_1$. Per control tick the book solves (4.11), each
# constraint a block of qpbench's QP:
#
# $$
# \begin{aligned}
# \min_{\dot\theta}\ & \tfrac12 \|\dot\theta\|^2 && \text{(4.11a)}\\
# \text{s.t.}\ & J \dot\theta = \dot x_d + k (x_d - x) && \text{(4.11b), block } \texttt{task}\\
# & \max\big(\alpha(\theta^{min} - \theta), \dot\theta^{min}\big) \le \dot\theta
#   \le \min\big(\alpha(\theta^{max} - \theta), \dot\theta^{max}\big)
#   && \text{(4.11c), box } \texttt{escape\_velocity}\\
# & -u_{ij}^T J_{A_i} \dot\theta \le \operatorname{sgn}(D_{ij})\, g(|D_{ij}|),\quad
#   u_{ij} = \frac{A_i - O_j}{\|A_i O_j\|},\ D_{ij} = \|A_i O_j\| - d
#   && \text{(4.11d), (4.7)-(4.9), block } \texttt{obstacle}
# \end{aligned}
# $$
#
# with $g$ the class-K function ($g(D) = 200 D$ here), and runs the projection network (4.15) to
# find it.

# %%
from dataclasses import replace

import numpy as np
from _teaching import duration, save_figure, show_figure

from qpbench.certificate import compute_certificate
from qpbench.problems.blocks.obstacles import PointObstacle
from qpbench.problems.book import get_scenario
from qpbench.problems.ch4.obstacle import Ch4Inputs, build_ch4_qp
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
from qpbench.reports.velocity_set import plot_velocity_set
from qpbench.rnn import RNNSolver, TrackingRNN
from qpbench.solvers import get_solver
from qpbench.teaching import grade
from qpbench.tolerances import PROFILES

scenario = get_scenario("ch4-single-obstacle", duration=duration(15.0))

# %% [markdown]
# ## Building the QP at the start of the run
# Every input of (4.11) is explicit: the robot (Pinocchio model from the book's DH table),
# joint angles, desired point and velocity on the circle, gains, limits, the obstacle.

# %%
theta = scenario.theta0
x_d, xd_dot = scenario.path(0.0)
inputs = Ch4Inputs(
    scenario.robot,
    theta,
    x_d,
    xd_dot,
    scenario.k,
    scenario.limits,
    scenario.alpha,
    scenario.obstacles,
    scenario.d,
    scenario.g,
    t=0.0,
)
qp = build_ch4_qp(inputs, problem_id="ch4-example")
print(qp)
for block in qp.blocks:
    print(f"  {block.name}: {block.size} rows, book {block.equation}")
print(f"  box {qp.box_name}: book {qp.box_equation}")

# %% [markdown]
# ## Solving it: a reference solver, the network as printed, and the compact form (4.24)
# Each answer is certified on the QP as stated: KKT residuals (primal, dual, complementarity,
# duality gap) within the profile's tolerances. (4.24) prints its obstacle term as
# $F_3 = -J_o\dot\theta - B$; the run shows it does not converge, while (4.15) does.

# %%
profile = PROFILES["high"]
for name in ("daqp", "rnn-ch4-printed", "rnn-ch4-424-printed"):
    result = get_solver(name).solve(qp, profile)
    if not result.found:
        print(f"{name:>22}: {result.status.value} - {result.reason}")
        continue
    certificate = compute_certificate(qp, result.x, result.y, result.z, result.z_box)
    failures = certificate.failures(profile)
    print(f"{name:>22}: {result.status.value}, certified at {profile.name}: {not failures}", *failures)

# %% [markdown]
# ## Closed loop with the network in tracking mode (the book's Fig. 4.3)

# %%
trajectory = simulate(scenario, loop_solver("rnn-ch4-printed", scenario), PROFILES["mid"])
print(
    f"min key-point distance {trajectory.measures['min_distance'].min():.4f} m (d = {scenario.d} m), "
    f"final tracking error {trajectory.measures['tracking_error'][-1]:.2e} m"
)
save_figure("ch4_obstacle.png", plot_closed_loop(trajectory, scenario, "rnn-ch4-printed"))

# %% [markdown]
# ## The feasible velocity set, interactively
# The task rows leave two degrees of freedom: $\dot\theta = x_p + N w$, $x_p$ the least-norm task
# velocity and $N$ a basis of the null space of $J$. In the plane of $w$ every other row is a
# half-plane; the minimum-norm optimum is the feasible point nearest to $w = 0$. Move the obstacle
# and the safety distance: the QP is rebuilt, DAQP's optimum and the network's path
# (`rnn-ch4-printed` from $\dot\theta = 0$) redrawn. The sliders need `pip install qpbench[teaching]`
# (ipywidgets); without it the figure is drawn once.


# %%
def redraw(obstacle_x=-0.1, obstacle_y=0.2, d=0.1):
    """Rebuild (4.11) with the obstacle at (obstacle_x, obstacle_y) m and safety distance d m, and draw it."""
    moved = replace(inputs, obstacles=(PointObstacle(np.array([obstacle_x, obstacle_y])),), d=d)
    problem = build_ch4_qp(moved, problem_id="ch4-interactive")
    optimum = get_solver("daqp").solve(problem, PROFILES["mid"])
    network = RNNSolver("rnn-ch4-printed", history_every=5).solve(problem, PROFILES["mid"])
    print(f"DAQP: {optimum.status.value}; network: {network.status.value} after {network.iterations} steps")
    path = network.extras.get("history_x")
    show_figure(plot_velocity_set(problem, optimum.x if optimum.found else None, path))


try:
    from ipywidgets import FloatSlider, interact
except ImportError:  # the optional extra is not installed: one drawing
    redraw()
else:
    interact(
        redraw,
        obstacle_x=FloatSlider(value=-0.1, min=-0.4, max=0.4, step=0.01, description="obstacle x (m)"),
        obstacle_y=FloatSlider(value=0.2, min=0.0, max=0.6, step=0.01, description="obstacle y (m)"),
        d=FloatSlider(value=0.1, min=0.02, max=0.2, step=0.01, description="d (m)"),
    )

# %% [markdown]
# ## Why the network comes 0.7 mm inside d
# Over the full 15 s run the network's key point comes to 0.0993 m, 0.7 mm inside $d$, at
# $t \approx 0.24$ s, where the arm first meets the obstacle; DAQP holds 0.1000 m. The network
# lags the QP's optimum by its time constant $\varepsilon$: measured on this run, the dip is 0.70 mm
# at $\varepsilon = 10^{-3}$ s, 0.29 mm at $10^{-4}$ s and 0.06 mm at $10^{-5}$ s, while RK4 instead of
# Euler (0.71 mm) and a 4x shorter control period (0.71 mm) change nothing. It is the network's
# lag, not the integration or the ticks. The same comparison, on this notebook's run:

# %%
for eps in (1e-3, 1e-5):
    run = simulate(scenario, TrackingRNN("rnn-ch4-printed", eps=eps), PROFILES["mid"])
    print(f"eps = {eps:g} s: min key-point distance {run.measures['min_distance'].min():.5f} m (d = {scenario.d} m)")

# %% [markdown]
# ## Exercises (graded by qpbench; solutions in `examples/solutions/`)
# 1. **One obstacle row.** Write the row and bound of (4.9) for key point $A$ (Jacobian $J_A$) and
#    obstacle point $O$; `g.signed(D)` is $\operatorname{sgn}(D)\, g(|D|)$.
# 2. **The network's Euler step.** One explicit-Euler step of length $\tau$ (units of
#    $\varepsilon$) of $\varepsilon \dot\xi = P_\Omega(K\xi + c) - \xi$; qpbench runs it to the
#    equilibrium and certifies the answer.
# 3. **Predict the status** of this chapter's QP with its box shrunk to $\dot\theta = 0$.


# %%
def obstacle_row(A, J_A, O, d, g):
    """(row, bound) of J_o theta_dot <= B for key point A and obstacle point O, book (4.7)-(4.9)."""
    return None  # your code here


def euler_step(xi, K, c, lower, upper, tau):
    """The state after one explicit-Euler step of eps xi' = P(K xi + c) - xi."""
    return None  # your code here


prediction = None  # your answer: a status such as "solved"
for name, answer in (("ch4-obstacle-row", obstacle_row), ("ch4-euler-step", euler_step), ("ch4-empty-box", prediction)):
    print(grade(name, answer))
