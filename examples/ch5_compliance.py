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
# # Chapter 5: force control that avoids a wall (book Sect. 5.2-5.4)
#
# The planar arm presses along a diagonal line (compliance law (5.4)) while its key points stay
# d = 0.01 m away from the wall x = -0.05 m. Per tick, (5.11):
#
#     min ||theta_dot||^2   s.t.   J theta_dot = K_d^-1 F - K_d^-1 K_p dx + xd_dot   (5.11b)
#                                  theta_dot in the escape-velocity box             (5.11c)
#                                  J_o theta_dot <= B (key points vs the wall)      (5.11d)
#
# The book's network (5.15a) writes the objective's gradient as ``theta_dot / ||theta_dot||^2``:
# undefined at theta_dot = 0, which is where Algorithm 4 starts it.

# %%
from _teaching import duration, qp_after, save_figure, solve_and_certify

from qpbench.problems.book import get_scenario
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
from qpbench.tolerances import PROFILES

scenario = get_scenario("ch5-wall", duration=duration(10.0))
qp = qp_after("ch5-wall", 2.0)  # the QP 2 s into the run (the first ticks are infeasible)
print(qp, "book", " ".join(qp.metadata.equations))

# %%
for name in ("daqp", "rnn-ch5-printed", "rnn-ch5-corrected"):
    solve_and_certify(qp, name)

# %% [markdown]
# ## Closed loop against the wall, and the JMPI baseline of Fig. 5.3f that ignores it

# %%
for name in ("ch5-wall", "ch5-wall-jmpi"):
    loop = get_scenario(name, duration=duration(10.0))
    trajectory = simulate(loop, loop_solver("daqp", loop), PROFILES["mid"])
    print(f"{name}: min distance to the wall {trajectory.measures['min_distance'].min():+.4f} m (d = {loop.d} m)")
    if name == "ch5-wall":
        save_figure("ch5_compliance.png", plot_closed_loop(trajectory, loop, "daqp"))
