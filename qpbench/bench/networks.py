"""``qpbench bench rnn``: RNN cold-solve times against DAQP, OSQP, ProxQP; closed-loop real-time factors.

Every number comes from one run on this machine; ratios are to DAQP in the same run.
"""

from __future__ import annotations

import contextlib
import gc
import statistics
import time

import numpy as np
import pandas as pd

from qpbench.certificate import compute_certificate
from qpbench.problems.book import CHAPTERS
from qpbench.problems.loop.simulation import simulate
from qpbench.progress import progress_bar
from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.result import SolveResult
from qpbench.rnn import ACCELERATED, POLISHED
from qpbench.rnn.batch import solve_batch_anderson
from qpbench.rnn.integrators import integrate
from qpbench.rnn.network import norm_step
from qpbench.rnn.tracking import TrackingRNN
from qpbench.rnn.variants import VARIANTS
from qpbench.solvers import ArraySolver, Solver, get_solver
from qpbench.tolerances import PROFILES

REFERENCES = ("daqp", "osqp", "proxqp")


#: The benchmark's tables: title and the file ``qpbench bench rnn --out DIR`` writes each to.
BENCH_FILES = {
    "gate": (
        "The speed gate of `qpbench check --baseline` (max slowdown 1.5) with no change and with the solver "
        "made 3x slower: runs that passed, the slowdowns measured and the lower ends of their intervals",
        "bench-gate.csv",
    ),
    "cold": (
        "Cold solve to the mid profile: each solver's solves alternate with DAQP's on each problem, in blocks of "
        "5 (at least --repeats each, as many as fit in 10 ms); the median over certified problems of each one's "
        "median, DAQP's of the same blocks, their ratio",
        "bench-cold.csv",
    ),
    "batch": (
        "Batch mode on chapter 4: the largest same-shape group cold-solved by the Anderson networks in one "
        "parallel compiled call against the same solves one by one, in the same run (per problem: the group's "
        "time over its size, median of 25 rounds after 0.2 s of untimed ones; slowest_share: the steps of "
        "the batch's slowest problem; cores_bound: the ratio the cores alone would give the same work, "
        "max(1 / cores, slowest_share); a batch also saves what each single solve spends in Python: its "
        "result, its dispatch)",
        "bench-batch.csv",
    ),
    "loops": (
        "Closed loops with DAQP and with the chapter's network in the loop: real-time factors (simulated s per "
        "wall s, at each scenario's control period) and the cost of a tick outside the solver (us); failed: "
        "ticks the solver answered without a solution, which took the loop's fallback command (DAQP's, on "
        "these scenarios: QPs infeasible at that state, as qpbench's LP check finds); solver_rtf: the "
        "real-time factor of the solver's calls alone, the most a loop around them reaches on this machine",
        "bench-loops.csv",
    ),
    "arms": (
        "Chapter 4's loop on URDF arms against Pink's differential IK on the same arm, same circle, period and "
        "duration (Pink: FrameTask + PostureTask, DAQP; its QP has no obstacle rows): us per tick, ratios to "
        "Pink's tick, largest tracking error after 1 s (or half the run) (m)",
        "bench-arms.csv",
    ),
    "steps": (
        "Cost of one compiled network step on the scaling suite against the nonzeros of K and W (the "
        "exponent is the log-log slope of the step time in nnz over the problems with at least 1,000)",
        "bench-steps.csv",
    ),
    "goals": (
        "Speed goals judged on this run's tables (issues 12, 13 and 26; a goal is never a timed test)",
        "bench-goals.csv",
    ),
    "sweep": (
        "A chapter-4 sweep in this process and on 1 and 2 Dask workers (episodes per second)",
        "bench-sweep.csv",
    ),
    "scaling": (
        "Cost growth on the scaling suite: exponents of t ~ n^a rows^b per solver (certified answers), "
        "the largest problem solved within the time limit",
        "bench-scaling.csv",
    ),
    "scaling-times": ("Solve times on the scaling suite, per problem and solver", "bench-scaling-times.csv"),
}


#: Each solver's solves of a problem alternate with DAQP's in blocks of :data:`BLOCK` timed solves,
#: each after one untimed solve, until both have ``repeats`` and as many more as fit in
#: :data:`TIMING_WINDOW` seconds (at most :data:`MAX_SAMPLES`). This machine's speed drifts by up
#: to 2x within a minute: five solves of a 50 us problem timed apart from DAQP's put chapter 3's
#: best network at 0.81x and at 1.62x DAQP in two runs of the same code. Alternating single
#: solves instead slows both solvers (each evicts the other's code and data from the caches:
#: DAQP 36 us alone, 75 us in turn with a network).
BLOCK, TIMING_WINDOW, MAX_SAMPLES = 5, 10e-3, 200


@contextlib.contextmanager
def _collector_paused():
    """The garbage collector paused while solves are timed (as :mod:`timeit` does)."""
    collecting = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if collecting:
            gc.enable()


def _timed_block(solver: Solver, qp: QP, times: list[float]) -> SolveResult:
    """One untimed solve of ``qp`` at mid (the caches hold the other solver's code and data), then
    :data:`BLOCK` timed ones, their wall times appended to ``times``; the last result."""
    profile = PROFILES["mid"]
    result = solver.solve(qp, profile)
    for _ in range(BLOCK):
        result = solver.solve(qp, profile)
        times.append(result.wall_time)
    return result


def _paired_times(solver: Solver, anchor: Solver, qp: QP, repeats: int) -> tuple[float, float, bool]:
    """``(solver's median, anchor's median, certified)``: wall times (s) of cold solves of ``qp`` at
    mid in alternating blocks (:data:`BLOCK`), and whether the solver's answer passes the certificate."""
    mine: list[float] = []
    theirs: list[float] = []
    with _collector_paused():
        while True:
            result = _timed_block(solver, qp, mine)
            _timed_block(anchor, qp, theirs)
            enough = len(mine) >= repeats and (sum(mine) + sum(theirs) >= TIMING_WINDOW or len(mine) >= MAX_SAMPLES)
            if enough:
                break
    x, y, z, z_box = result.x, result.y, result.z, result.z_box
    certified = x is not None and result.found and compute_certificate(qp, x, y, z, z_box).passes(PROFILES["mid"])
    return statistics.median(mine), statistics.median(theirs), certified


def bench_cold(problems: list[QP], repeats: int = 5) -> pd.DataFrame:
    """Median cold-solve wall time to the mid profile per chapter suite and solver, with ratios to DAQP.

    Only feasible problems count. Each solver is timed in turn with DAQP on each problem
    (:func:`_paired_times`); its row has the median over the problems it certified of its medians
    (``median_us``), the same of DAQP's medians from the same pairs (``daqp_us``), and their ratio.
    DAQP's own row is DAQP paired with itself.
    """
    feasible = [qp for qp in problems if compute_reference(qp).certified]
    rows = []
    chapters = sorted({qp.metadata.chapter for qp in feasible if qp.metadata.chapter is not None})
    anchor = get_solver("daqp")
    for chapter in progress_bar(chapters, desc="qpbench bench: cold solves", unit="chapter"):
        suite = [qp for qp in feasible if qp.metadata.chapter == chapter]
        for name in (*REFERENCES, *VARIANTS, *ACCELERATED, *POLISHED):
            if name in VARIANTS and VARIANTS[name].try_build(suite[0])[0] is None:
                continue  # a chapter's network on another chapter
            solver = get_solver(name)
            timings = [_paired_times(solver, anchor, qp, repeats) for qp in suite]
            ok = [(mine, theirs) for mine, theirs, certified in timings if certified]
            median_us = 1e6 * statistics.median(mine for mine, _ in ok) if ok else float("nan")
            daqp_us = 1e6 * statistics.median(theirs for _, theirs in ok) if ok else float("nan")
            rows.append(
                {
                    "chapter": chapter,
                    "solver": name,
                    "problems": len(suite),
                    "certified": len(ok),
                    "median_us": median_us,
                    "daqp_us": daqp_us,
                    "ratio_to_daqp": median_us / daqp_us,
                }
            )
    return pd.DataFrame(rows)


#: Networks whose batch mode ``bench_batch`` times, and the rounds of each timing (their median is kept).
BATCH_NETWORKS, BATCH_ROUNDS = ("rnn-generic", "rnn-lvi"), 25
#: Seconds of untimed batches before the timed rounds. A process's first parallel calls can run at
#: about one core's speed: in one process of four here the first 60 batches of chapter 4 took 14.5-14.9
#: us a problem and the next 10.6 (the others 10.5-11.6 from the start); timed in that phase, the
#: batch's ratio read 0.52-0.55 instead of 0.38-0.42.
BATCH_WARMUP = 0.2


def bench_batch(problems: list[QP], rounds: int = BATCH_ROUNDS) -> pd.DataFrame:
    """The Anderson batch mode (:func:`~qpbench.rnn.batch.solve_batch_anderson`) against the same
    solves one by one, on the largest same-shape group of the feasible problems, in one run.

    Per network: the group's size, the problems the batch certifies, and per problem the batch's
    time and the single cold solves' (each the median of ``rounds`` timings of the whole group),
    their ratio, and the share of the batch's work that its slowest problem holds (a batch ends
    with its slowest problem, so that share bounds what the cores can gain). ``cores_bound`` is the
    ratio the cores alone would give: each problem's compiled work is a single solve's (nothing is
    shared between problems), spread over numba's ``cores`` threads and ended by the slowest
    problem. A batch goes below it by what it does not do per problem: a single solve's Python
    around its compiled call (its result object, numba's dispatch), about two thirds of a chapter-4
    solve of some 30 us here.
    """
    import numba

    groups: dict[tuple, list[QP]] = {}
    for qp in problems:
        if compute_reference(qp).certified:
            layout = (qp.n, qp.n_eq, qp.n_ineq, qp.lb is not None, *((b.name, b.stop) for b in qp.blocks))
            groups.setdefault(layout, []).append(qp)
    group = max(groups.values(), key=len)
    profile, rows = PROFILES["mid"], []
    for variant in BATCH_NETWORKS:
        solver = get_solver(f"{variant}-anderson")
        solve_batch_anderson(group, variant, profile)  # compile or load
        solver.solve(group[0], profile)
        warm_until = time.perf_counter() + BATCH_WARMUP  # then let the cores settle
        while time.perf_counter() < warm_until:
            solve_batch_anderson(group, variant, profile)
            for qp in group:
                solver.solve(qp, profile)
        batch, singles = [], []
        for _ in range(rounds):
            start = time.perf_counter()
            solved = solve_batch_anderson(group, variant, profile)
            batch.append(time.perf_counter() - start)
            start = time.perf_counter()
            for qp in group:
                solver.solve(qp, profile)
            singles.append(time.perf_counter() - start)
        rows.append(
            {
                "network": f"{variant}-anderson",
                "batch": len(group),
                "certified": int(solved.certified.sum()),
                "batch_us": 1e6 * statistics.median(batch) / len(group),
                "single_us": 1e6 * statistics.median(singles) / len(group),
                "ratio": statistics.median(batch) / statistics.median(singles),
                "slowest_share": (share := float(solved.steps.max() / max(solved.steps.sum(), 1))),
                "cores": numba.get_num_threads(),
                "cores_bound": max(1.0 / numba.get_num_threads(), share),
            }
        )
    return pd.DataFrame(rows)


#: Networks whose step cost ``bench_steps`` measures, and the steps timed per problem.
STEP_NETWORKS, TIMED_STEPS = ("rnn-generic", "rnn-lvi"), 200


def bench_steps(problems: list[QP]) -> pd.DataFrame:
    """Wall time of one Euler step of the compiled kernel per problem and network (us), its
    nonzeros, ns per nonzero, and per network the exponent of step time in nnz.

    The states are advanced ``TIMED_STEPS`` steps from zero with no stopping test (``tol = 0``),
    after an untimed call that compiles and converts ``K`` and ``W`` to sparse rows.
    """
    rows = []
    for qp in problems:
        for name in STEP_NETWORKS:
            network, _ = VARIANTS[name].try_build(qp)
            if network is None:
                continue
            tau = norm_step(network)
            integrate(network, network.initial_state(), tau, 1, 0.0)  # compile, convert
            xi = network.initial_state()
            start = time.perf_counter()
            integrate(network, xi, tau, TIMED_STEPS, 0.0)
            per_step = (time.perf_counter() - start) / TIMED_STEPS
            nnz = network.step_work - network.size  # the nonzeros of K and W
            rows.append(
                {  # what a terminal shows first: the step cost against the nonzeros
                    "network": name,
                    "problem": qp.problem_id,
                    "nnz": nnz,
                    "us_per_step": 1e6 * per_step,
                    "ns_per_nnz": 1e9 * per_step / nnz,
                    "n": qp.n,
                    "rows": qp.n_ineq,
                    "neurons": network.size,
                    "dense_entries": network.size**2 * (2 if network.W is not None else 1),
                }
            )
    frame = pd.DataFrame(rows)
    frame.insert(5, "exponent_in_nnz", np.nan)
    for _, group in frame.groupby("network"):
        large = group[group["nnz"] >= 1000]
        slope = np.polyfit(np.log(large["nnz"]), np.log(large["us_per_step"]), 1)[0] if len(large) > 1 else np.nan
        frame.loc[group.index, "exponent_in_nnz"] = slope
    return frame


#: Ticks of the untimed run before each timed closed loop.
WARMUP_TICKS = 20


def bench_closed_loop(duration: float | None = None) -> pd.DataFrame:
    """Real-time factor (``rtf``: simulated s per wall s) of every scenario with DAQP and with its
    chapter's network (``net``) in the loop, the cost of a tick outside the solver (us), the
    failed ticks, the time a loop diverged (s; NaN when it ran to its end: its real-time
    factor is then over the ticks it ran), and the real-time factor of the solver's calls alone
    (``solver_rtf``: simulated s per wall s spent in them), the most any loop around that solver
    could reach on this machine.

    Each timed loop follows an untimed one of :data:`WARMUP_TICKS` ticks with the same solver, so
    that loading compiled kernels is not counted as ticks: without it the first chapter-4 loop with
    the network in it ran at 7.5x real time and the same loop again at 13.5x.
    ``duration`` (s) shortens every run; baseline scenarios with a fixed controller (JMPI) are skipped.
    """
    rows = []
    scenarios = [(c, item) for c in CHAPTERS for item in c.scenarios.items()]
    for chapter, (name, make) in progress_bar(scenarios, desc="qpbench bench: closed loops", unit="loop"):
        scenario = make() if duration is None else make(duration=min(duration, make().duration))
        if scenario.controller:
            continue
        row: dict[str, object] = {"scenario": name}
        outcomes = {}
        for label, solver in (("daqp", get_solver("daqp")), ("net", TrackingRNN(chapter.loop_network, scenario.eps))):
            simulate(make(duration=min(scenario.duration, WARMUP_TICKS * scenario.dt)), solver, PROFILES["mid"])
            watch = _Stopwatch(solver)
            start = time.perf_counter()
            trajectory = simulate(scenario, watch, PROFILES["mid"])
            elapsed = time.perf_counter() - start
            outcomes[label] = (
                len(trajectory.t) * scenario.dt / elapsed,
                1e6 * (elapsed - watch.seconds) / len(trajectory.t),
                trajectory.failures,
                trajectory.divergence.t if trajectory.divergence else np.nan,
                len(trajectory.t) * scenario.dt / watch.seconds if watch.seconds > 0 else np.nan,
            )
        quantities = ("rtf", "outside_us", "failed", "diverged_at", "solver_rtf")  # the real-time factors first
        for i, quantity in enumerate(quantities):
            row.update({f"{quantity}_{label}": outcome[i] for label, outcome in outcomes.items()})
        row.update(network=chapter.loop_network, simulated_s=scenario.duration)
        rows.append(row)
    return pd.DataFrame(rows)


class _Stopwatch(Solver):
    """``solver``, with the wall time spent in its :meth:`solve` calls and in its array path summed
    (``seconds``)."""

    def __init__(self, solver: Solver) -> None:
        self.solver, self.seconds = solver, 0.0
        self.name, self.version = solver.name, solver.version

    def start_episode(self, dt: float) -> None:
        self.solver.start_episode(dt)

    def solve(self, qp: QP, profile):
        start = time.perf_counter()
        try:
            return self.solver.solve(qp, profile)
        finally:
            self.seconds += time.perf_counter() - start

    def array_solver(self, profile) -> ArraySolver | None:
        solve_arrays = self.solver.array_solver(profile)
        if solve_arrays is None:
            return None

        def timed(problem):
            start = time.perf_counter()
            try:
                return solve_arrays(problem)
            finally:
                self.seconds += time.perf_counter() - start

        return timed
