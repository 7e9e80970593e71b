"""Solves on a Dask cluster: ``qpbench run --workers N`` (a local cluster) or ``--scheduler ADDRESS``.

One task per (solver, problem): every profile of the problem asked of that solver, each timed
as :func:`~qpbench.execution.time_solve` times it (a warm-up, then the repeats), in a worker
process that runs one task at a time with one BLAS/OpenMP thread and a quiet event loop
(:data:`DASK_CONFIG`), on a core of its own on a local cluster (:func:`pin_to_core`), so that a
time measured on a cluster is a time measured alone on a core. The results come back to this
process, which certifies them and writes the journal as for any other executor; a resumed run
works the same whichever executor ran the tasks.

A misbehaving solver costs its own results, as in :class:`~qpbench.execution.IsolatedExecutor`:

- a task that runs past its hard limit (its profiles' ``(1 + repeats) * time_limit`` plus
  :data:`~qpbench.execution.GRACE`) becomes ``timeout`` results, and the worker running it is
  restarted (Dask's nanny starts a fresh one);
- a task whose worker dies (a segfault, ``os._exit``) becomes ``crashed`` results: with
  ``allowed-failures = 0`` Dask reports it instead of retrying it on another worker.

Scheduling, worker restarts and the cluster itself are Dask's; nothing here re-implements them.
"""

from __future__ import annotations

import logging
import os
import socket
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from typing import cast

from .environment import cpu_model
from .exceptions import QPBenchError
from .execution import GRACE, Item, Task, describe_error, failed, time_solve
from .qp import QP
from .result import SolveResult, SolveStatus
from .solvers import Solver
from .tolerances import Profile

log = logging.getLogger(__name__)

#: Environment of every worker process: one thread for every numerical library.
SINGLE_THREAD = {
    name: "1"
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS", "BLIS_NUM_THREADS")
}
#: Dask settings of a qpbench run: no retry of a task whose worker died (that is the result),
#: and no task queued on a worker behind a running one (a restart costs only the overdue task).
#: And a quiet worker: a task runs in a thread beside the worker's event loop, and each time the
#: loop wakes it takes the GIL from the task. Dask's defaults wake it every 10 ms (the statistical
#: profiler), 20 ms (the tick) and 100 ms (the memory monitor): a 0.5 s chapter-4 episode then took
#: 1.7x its time in a plain process (36 against 21 ms), a DAQP solve 1.1x. With the profiler off and
#: the rest once a second, six episodes in one task take the plain process's time (21-24 ms).
#: Back-to-back tasks on a lone worker took 1.5-1.8x until the worker was pinned to a core.
DASK_CONFIG = {
    "distributed.scheduler.allowed-failures": 0,
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "1s",
}
#: Seconds between two looks at an overdue task.
POLL = 0.2
#: Tries of a task whose worker dies: a worker killed from outside (or lost with its machine) costs
#: one try; a task whose worker dies on each try ends its process itself (a solver's crash).
TRIES = 2


class ClusterLost(QPBenchError):
    """The Dask scheduler went away mid-run: the tasks not finished are not run (nor recorded)."""


def solve_problem(
    solver: Solver, qp: QP, profiles: list[Profile], repeats: int
) -> tuple[str, list[tuple[dict, list[float]]]]:
    """In a worker: :func:`time_solve` of ``qp`` at each profile; the host and each result's fields
    (its ``extras`` with the worker's ``host`` and ``cpu``)."""
    host = socket.gethostname()
    outcomes = []
    for profile in profiles:
        result, times = time_solve(solver, qp, profile, repeats)
        fields = {k: v for k, v in result.__dict__.items() if k != "problem"}
        fields["extras"] = {**fields["extras"], "host": host, "cpu": cpu_model()}
        outcomes.append((fields, times))
    return host, outcomes


def local_cores() -> list[int]:
    """The cores this process may run on (a container's share, not the machine's count)."""
    affinity = getattr(os, "sched_getaffinity", None)
    return sorted(affinity(0)) if affinity else list(range(os.cpu_count() or 1))


def pin_to_core(name: object, cores: Sequence[int]) -> set[int] | None:
    """Pin this worker process, every thread of it, to one core of ``cores``: the ``name``-th (a
    local cluster names its workers 0, 1, ...); the cores it now runs on, or None where the
    platform cannot pin (not Linux) or the name is no number."""
    if not isinstance(name, int) or not hasattr(os, "sched_setaffinity") or not os.path.isdir("/proc/self/task"):
        return None
    core = {cores[name % len(cores)]}
    for thread in os.listdir("/proc/self/task"):  # threads started later inherit their starter's cores
        try:
            os.sched_setaffinity(int(thread), core)
        except OSError:  # a thread that has just ended
            pass
    return os.sched_getaffinity(0)


def _pin_plugin(cores: Sequence[int]):
    """A worker plugin that runs :func:`pin_to_core` on each worker as it starts, restarted ones too."""
    from distributed import WorkerPlugin

    class PinToCore(WorkerPlugin):
        name = "qpbench-pin-to-core"

        def setup(self, worker) -> None:
            pin_to_core(worker.name, cores)

    return PinToCore()


class DaskExecutor:
    """Solves on a Dask cluster (module docstring): a local one of ``workers`` processes, or the
    scheduler at ``scheduler``."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None) -> None:
        import dask
        from distributed import Client, LocalCluster

        dask.config.set(DASK_CONFIG)
        if not log.isEnabledFor(logging.DEBUG):  # Dask's own news (scheduler start, workers) only at -vv
            for name in ("distributed", "bokeh", "tornado"):
                logging.getLogger(name).setLevel(logging.ERROR)
        self._cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout=5)
            except (OSError, TimeoutError, ValueError) as error:
                raise QPBenchError(
                    f"--scheduler {scheduler}: cannot reach it ({type(error).__name__}: {error})"
                ) from None
        else:
            self._cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # a free port: two clusters on one machine do not collide
                env=SINGLE_THREAD,
                silence_logs=50,  # logging.CRITICAL: a worker killed on purpose is not news
            )
            self.client = Client(self._cluster)
            self.client.register_plugin(_pin_plugin(local_cores()))  # one worker per core
        log.info("Dask cluster: %s (dashboard %s)", self.client.scheduler.address, self.client.dashboard_link)

    @property
    def workers(self) -> int:
        """Worker processes of the cluster now."""
        return len(self.client.scheduler_info()["workers"])

    def map(self, function: Callable, tasks: Sequence[Task]) -> Iterator[tuple[str, object, SolveStatus, str]]:
        """Run ``function(*args)`` for each ``(key, args, limit)`` of ``tasks``; yield, in order,
        ``(key, value, status, reason)``.

        ``status`` is ``solved`` with the value returned, ``timeout`` when the task ran past
        ``limit`` seconds on its worker (the worker is restarted), ``crashed`` when the function
        raised or its worker died on each of :data:`TRIES` tries (a worker killed from outside
        is no result of the task: the task runs again); ``value`` is then None. All tasks are
        submitted at once; Dask schedules them.

        Raises
        ------
        ClusterLost
            When the scheduler is lost: the tasks not yielded yet are not run (a rerun resumes them).
        """
        run = uuid.uuid4().hex[:8]

        def submit(key: str, args: tuple, attempt: int):
            name = f"qpbench-{run}-{key}" + (f"-try{attempt}" if attempt > 1 else "")
            return self.client.submit(function, *args, key=name, pure=False)

        futures = [(key, args, submit(key, args, 1), limit) for key, args, limit in tasks]
        for done, (key, args, future, limit) in enumerate(futures):
            for attempt in range(1, TRIES + 1):
                try:
                    finished = self._finished(future, limit)
                    value = future.result() if finished else None
                except Exception as error:  # noqa: BLE001 - the scheduler's loss, a worker's death, the task's error
                    if _lost(error, future):
                        raise ClusterLost(
                            f"the Dask scheduler was lost ({type(error).__name__}): {len(futures) - done} tasks not "
                            "run; run the same command again to resume them"
                        ) from None
                    if type(error).__name__ == "KilledWorker" and attempt < TRIES:
                        log.warning("%s: its worker died; running it again (try %d of %d)", key, attempt + 1, TRIES)
                        future = submit(key, args, attempt + 1)
                        continue
                    yield key, None, SolveStatus.CRASHED, _describe(error, attempt)
                    break
                if finished:
                    yield key, value, SolveStatus.SOLVED, ""
                else:
                    reason = f"no answer within the hard limit of {limit:.3g} s: worker restarted"
                    yield key, None, SolveStatus.TIMEOUT, reason
                break

    def time_solves(self, solver: Solver, items: list[Item], repeats: int) -> Iterator[tuple[SolveResult, list[float]]]:
        """:func:`time_solve` of each ``(problem, profile)`` of ``items`` on the cluster, yielded in order."""
        groups: dict[str, tuple[QP, list[Profile]]] = {}
        for qp, profile in items:
            groups.setdefault(qp.problem_id, (qp, []))[1].append(profile)
        limits = [
            sum((1 + max(repeats, 1)) * p.time_limit for p in profiles) + GRACE for _, profiles in groups.values()
        ]
        tasks = [
            (f"{solver.name}-{pid}", (solver, qp, profiles, repeats), limit)
            for (pid, (qp, profiles)), limit in zip(groups.items(), limits)
        ]
        for (qp, profiles), limit, (_, value, status, reason) in zip(
            groups.values(), limits, self.map(solve_problem, tasks)
        ):
            if value is not None:
                _, outcomes = cast(tuple[str, list[tuple[dict, list[float]]]], value)  # solve_problem's return
                for fields, times in outcomes:
                    yield SolveResult(problem=qp, **fields), times
                continue
            for profile in profiles:
                result = failed(solver, qp, profile, status, reason)
                result.wall_time = limit if status is SolveStatus.TIMEOUT else float("nan")
                yield result, [result.wall_time]

    def _finished(self, future, limit: float) -> bool:
        """Whether ``future`` finished within ``limit`` seconds of a worker starting it; if not,
        the task is cancelled and its worker restarted."""
        from distributed import wait

        started = None
        while True:
            try:
                wait([future], timeout=POLL)  # returns as soon as it is done
                return True
            except TimeoutError:
                pass
            worker = next((w for w, keys in self.client.processing().items() if future.key in keys), None)
            if worker is not None and started is None:
                started = time.perf_counter()
            if worker is not None and started is not None and time.perf_counter() - started > limit:
                future.cancel()
                self.client.restart_workers([worker], raise_for_error=False)
                return False

    def close(self) -> None:
        """Close the client, and the local cluster if this executor started one."""
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def _describe(error: BaseException, tries: int = 1) -> str:
    """What ended a task: ``KilledWorker`` (its worker died, on each of ``tries``) or the exception it raised."""
    if type(error).__name__ == "KilledWorker":
        return f"worker died on each of {tries} tries (Dask KilledWorker): the solver ends its process"
    return describe_error(error)


def _lost(error: BaseException, future) -> bool:
    """Whether ``error`` (from waiting on ``future``) means the scheduler is gone, not the task's failure."""
    if "CancelledError" in type(error).__name__:  # Future(s)CancelledError: scheduler-connection-lost
        return True  # only this client cancels a task (past its limit, and never waits on it then)
    # An OSError the task raised is the task's (its future is in error); any other is the link's.
    return isinstance(error, OSError | TimeoutError) and future.status != "error"
