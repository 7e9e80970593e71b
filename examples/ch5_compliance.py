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
# $$
# \begin{aligned}
# \min_{\dot\theta}\ & \|\dot\theta\|^2 && \text{(5.11a)}\\
# \text{s.t.}\ & J \dot\theta = K_d^{-1} F - K_d^{-1} K_p\, \Delta x + \dot x_d
#   && \text{(5.11b), block } \texttt{compliance}\\
# & \dot\theta \in \Omega,\ \text{the escape-velocity box} && \text{(5.11c), box } \texttt{escape\_velocity}\\
# & J_o \dot\theta \le B\ \ \text{(key points against the wall)} && \text{(5.11d), block } \texttt{obstacle}
# \end{aligned}
# $$
#
# The book's network (5.15a) writes the objective's gradient as ``theta_dot / ||theta_dot||^2``:
# undefined at theta_dot = 0, which is where Algorithm 4 starts it.

# %%
from _teaching import duration, qp_after, save_figure

from qpbench.certificate import compute_certificate
from qpbench.problems.book import get_scenario
from qpbench.problems.loop.simulation import loop_solver, simulate
from qpbench.reports.figures import plot_closed_loop
from qpbench.solvers import get_solver
from qpbench.teaching import grade
from qpbench.tolerances import PROFILES

scenario = get_scenario("ch5-wall", duration=duration(10.0))
qp = qp_after("ch5-wall", 2.0)  # the QP 2 s into the run (the first ticks are infeasible)
print(qp, "book", " ".join(qp.metadata.equations))

# %%
profile = PROFILES["high"]
results = {}
for name in ("daqp", "rnn-ch5-printed", "rnn-ch5-corrected"):
    result = results[name] = get_solver(name).solve(qp, profile)
    if not result.found:
        print(f"{name:>22}: {result.status.value} - {result.reason}")
        continue
    certificate = compute_certificate(qp, result.x, result.y, result.z, result.z_box)
    failures = certificate.failures(profile)
    print(f"{name:>22}: {result.status.value}, certified at {profile.name}: {not failures}", *failures)

# %% [markdown]
# ## Closed loop against the wall, and the JMPI baseline of Fig. 5.3f that ignores it

# %%
for name in ("ch5-wall", "ch5-wall-jmpi"):
    loop = get_scenario(name, duration=duration(10.0))
    trajectory = simulate(loop, loop_solver("daqp", loop), PROFILES["mid"])
    print(f"{name}: min distance to the wall {trajectory.measures['min_distance'].min():+.4f} m (d = {loop.d} m)")
    if name == "ch5-wall":
        save_figure("ch5_compliance.png", plot_closed_loop(trajectory, loop, "daqp"))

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
print(grade("ch5-euler-step", euler_step))
print(grade("ch5-empty-box", prediction))
