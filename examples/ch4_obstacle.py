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
# The planar 4-link arm tracks a circle while its key points A1..A7 keep a distance d = 0.1 m
# from an obstacle point O1. Per control tick the book solves (4.11):
#
#     min 1/2 ||theta_dot||^2
#     s.t. J theta_dot = xd_dot + k (x_d - x)                          (4.11b)
#          max(alpha (theta_min - theta), dtheta_min) <= theta_dot
#                       <= min(alpha (theta_max - theta), dtheta_max)  (4.11c)
#          J_o theta_dot <= B, one row per key point and obstacle      (4.11d), from (4.8)-(4.9)
#
# and runs the projection network (4.15) to find it.

# %%
from _teaching import duration, save_figure, solve_and_certify

from qpbench.problems.book import get_scenario
from qpbench.problems.ch4.obstacle import Ch4Inputs, build_ch4_qp
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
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
# (4.24) prints its obstacle term as ``F_3 = -J_o theta_dot - B``; the run shows it does not converge,
# while (4.15) does.

# %%
for name in ("daqp", "rnn-ch4-printed", "rnn-ch4-424-printed"):
    solve_and_certify(qp, name)

# %% [markdown]
# ## Closed loop with the network in tracking mode (the book's Fig. 4.3)

# %%
trajectory = simulate(scenario, loop_solver("rnn-ch4-printed", scenario), PROFILES["mid"])
print(
    f"min key-point distance {trajectory.measures['min_distance'].min():.4f} m (d = {scenario.d} m), "
    f"final tracking error {trajectory.measures['tracking_error'][-1]:.2e} m"
)
save_figure("ch4_obstacle.png", plot_closed_loop(trajectory, scenario, "rnn-ch4-printed"))
