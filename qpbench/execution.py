"""Where solves run: in this process, or isolated in a worker process with a hard time limit.

A solver that qpbench times is someone else's code: it may raise, return garbage, hang, spin,
abort, segfault or exit. :class:`IsolatedExecutor` runs each timed solve (warm-up and repeats,
:func:`time_solve`) in a worker process of a `loky <https://loky.readthedocs.io>`_ executor, so

- a hang or a busy loop past the hard limit (``(1 + repeats) * time_limit + GRACE`` seconds,
  counted once the worker has started: its start gets ``STARTUP_LIMIT``) becomes a
  ``timeout`` result, the worker is killed and replaced;
- a crash (signal, ``os._exit``, ``sys.exit``) becomes a ``crashed`` result with the signal or
  exit code, and the next solve gets a fresh worker;
- times are measured inside the worker, exactly as in this process.

:class:`InProcessExecutor` runs the same code here (``--in-process``; the closed loops always
do): identical results, no protection against hangs and hard crashes. Both check what a solver
returns before it is certified (:func:`checked_result`).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from queue import Empty

import numpy as np

from .capture import captured_output
from .progress import use_thread_lock
from .qp import QP
from .result import SolveResult, SolveStatus
from .solvers import Solver
from .tolerances import Profile

#: Seconds a worker gets beyond the time limits of its solves before it is killed.
GRACE = 2.0
#: Seconds a new worker gets to start (spawn, imports, the solver unpickled) before its first
#: item's clock starts: on a busy machine a start took longer than a short item's hard limit.
STARTUP_LIMIT = 120.0
#: What a worker sends when its batch starts (before the first solve).
_READY = "ready"
#: Key of :attr:`SolveResult.extras` that holds what the solver printed (banners, logs).
OUTPUT_KEY = "solver_output"
#: Key of :attr:`SolveResult.extras` that holds the wall time (s) a solver not qpbench's reported.
REPORTED_KEY = "reported_wall_time"


def _times_itself(solver: Solver) -> bool:
    """Whether ``solver`` is one of qpbench's own classes, whose reported wall time is measured code."""
    return type(solver).__module__.split(".")[0] == "qpbench"


def checked_result(value: object, qp: QP, solver: Solver, profile: Profile) -> SolveResult:
    """``value`` if it is a well-formed :class:`SolveResult` for ``qp``, else a ``solver_error`` result.

    Checked: the type, the status, and that ``x, y, z, z_box`` are ``None`` or finite-or-NaN
    float vectors of the problem's sizes (an answer with NaN is a result: the certificate fails
    it). The error names the solver, the problem and the field. What a solver reports beside its
    answer (iterations, times) is kept where it is a count or seconds, else dropped.
    """

    def error(what: str) -> SolveResult:
        return failed(
            solver, qp, profile, SolveStatus.SOLVER_ERROR, f"solver '{solver.name}' on {qp.problem_id}: {what}"
        )

    if not isinstance(value, SolveResult):
        return error(f"returned {type(value).__name__}, expected a SolveResult")
    if not isinstance(value.status, SolveStatus):
        return error(f"field 'status' is {value.status!r}, expected a SolveStatus")
    sizes = {"x": qp.n, "y": qp.n_eq, "z": qp.n_ineq, "z_box": qp.n if qp.lb is not None else 0}
    fields: dict[str, np.ndarray] = {}
    for name, size in sizes.items():
        v = getattr(value, name)
        if v is None:
            continue
        try:
            array = np.array(v, dtype=float)
        except (TypeError, ValueError):
            return error(f"field '{name}' is {type(v).__name__}, expected a float array of shape ({size},)")
        if array.shape != (size,):
            return error(f"field '{name}' has shape {array.shape}, expected ({size},)")
        fields[name] = array
    if value.status is SolveStatus.SOLVED and "x" not in fields:
        return error("status 'solved' without an answer x")
    wall_time = _seconds(value.wall_time)
    return replace(
        value,
        problem=qp,
        x=fields.get("x"),
        y=fields.get("y"),
        z=fields.get("z"),
        z_box=fields.get("z_box"),
        iterations=value.iterations if _count(value.iterations) else None,
        build_time=_seconds(value.build_time),
        solve_time=_seconds(value.solve_time),
        wall_time=np.nan if wall_time is None else wall_time,
        extras=dict(value.extras) if isinstance(value.extras, dict) else {},
    )


def _count(value: object) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool) and bool(value >= 0)


def _seconds(value: object) -> float | None:
    """A time a solver reported, if it is one (a finite number >= 0), else None."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating) or not 0 <= value < math.inf:
        return None
    return float(value)


def solve_safely(solver: Solver, qp: QP, profile: Profile) -> SolveResult:
    """``solver.solve(qp, profile)``, checked; an exception it raises becomes a ``solver_error`` result.

    A solver that tries to write into the problem's arrays (read-only) raises here too;
    ``sys.exit`` is caught as well (in a worker, so are hard crashes: :class:`IsolatedExecutor`).
    """
    try:
        value = solver.solve(qp, profile)
    except SystemExit as error:  # the solver tried to end the process
        return failed(solver, qp, profile, SolveStatus.CRASHED, f"the solver called sys.exit({error.code!r})")
    except Exception as error:  # noqa: BLE001 - a solver's bug costs one result, never the run
        return failed(solver, qp, profile, SolveStatus.SOLVER_ERROR, f"{type(error).__name__}: {error}")
    return checked_result(value, qp, solver, profile)


def failed(solver: Solver, qp: QP, profile: Profile, status: SolveStatus, reason: str) -> SolveResult:
    """The result of ``solver`` on ``qp`` that is a failure, with its reason (no answer)."""
    return SolveResult(qp, solver.name, solver.version, profile.name, status, reason=reason)


def time_solve(solver: Solver, qp: QP, profile: Profile, repeats: int) -> tuple[SolveResult, list[float]]:
    """One warm-up solve, then ``repeats`` timed solves; return the last result and the wall times.

    A solve that finds no solution is timed once: repeating a failure measures nothing useful.
    qpbench's own solvers time the backend's call themselves (without the problem's conversion);
    any other solver is timed here around its :meth:`solve` call, and the wall time it reports, if
    any, is kept as ``result.extras[REPORTED_KEY]``, never believed. What the solver printed
    meanwhile is kept in ``result.extras[OUTPUT_KEY]``, not on the terminal.
    """
    with captured_output() as output:
        result = solve_safely(solver, qp, profile)  # the warm-up
        if result.status in (SolveStatus.SOLVER_ERROR, SolveStatus.CRASHED):
            repeats = 1  # a solver that raised is not timed again
        times: list[float] = []
        for _ in range(max(repeats, 1)):
            start = time.perf_counter()
            result = solve_safely(solver, qp, profile)
            elapsed = time.perf_counter() - start
            if not (_times_itself(solver) and result.wall_time >= 0):
                if result.wall_time >= 0:  # a figure of its own (checked_result kept only seconds): beside
                    result.extras = {**result.extras, REPORTED_KEY: result.wall_time}
                result.wall_time = elapsed
            times.append(result.wall_time)
            if not result.found:
                break
    if output[0].strip():
        result.extras = {**result.extras, OUTPUT_KEY: output[0]}
    return result, times


Item = tuple[QP, Profile]
#: One task of :meth:`IsolatedExecutor.map`: a key (unique in the call), the arguments, the hard limit (s).
Task = tuple[str, tuple, float]


class InProcessExecutor:
    """Solves in this process (:func:`time_solve`)."""

    def time_solves(self, solver: Solver, items: list[Item], repeats: int) -> Iterator[tuple[SolveResult, list[float]]]:
        """:func:`time_solve` of each ``(problem, profile)`` of ``items``, in order."""
        for qp, profile in items:
            yield time_solve(solver, qp, profile, repeats)

    def close(self) -> None:
        """Nothing to release."""


def _worker_batch(solver: Solver, items: list[Item], repeats: int, queue) -> None:
    """In the worker: prepare the solver (:meth:`~qpbench.solvers.base.Solver.prepare`), say it is
    ready, then time each item and send its result's fields (not the problem) as soon as it is done."""
    solver.prepare()
    queue.put(_READY)
    for index, (qp, profile) in enumerate(items):
        result, times = time_solve(solver, qp, profile, repeats)
        queue.put((index, {k: v for k, v in result.__dict__.items() if k != "problem"}, times))


def _worker_call(function: Callable, args: tuple, queue) -> object:
    """In the worker: say it is ready, then ``function(*args)`` (:meth:`IsolatedExecutor.map`);
    quiet (loky turns the fault handler on in its workers after their initializer)."""
    _quiet_worker()
    queue.put(_READY)
    return function(*args)


def describe_error(error: BaseException) -> str:
    """What a function run in a worker raised, ``sys.exit`` included."""
    if isinstance(error, SystemExit):
        return f"the solver called sys.exit({error.code!r})"
    return f"{type(error).__name__}: {error}"


def _quiet_worker(parent: int | None = None) -> None:
    """Worker start-up: a crash is reported as a result, not as a traceback on the terminal; no
    process-shared lock left behind by a worker killed (:func:`~qpbench.progress.use_thread_lock`);
    and the worker dies with its ``parent`` (:func:`die_with_parent`)."""
    import faulthandler

    faulthandler.disable()
    use_thread_lock()
    if parent is not None:
        die_with_parent(parent)


def die_with_parent(parent: int) -> None:
    """Have this process killed when process ``parent`` ends, however it ends (``kill -9`` too):
    Linux's parent-death signal. A worker left behind would hold a core and ~300 MB for minutes.
    Elsewhere, nothing is done."""
    import ctypes
    import os
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux
        return
    if os.getppid() != parent:  # the parent ended before the signal was asked for
        os._exit(1)


class IsolatedExecutor:
    """Solves in a loky worker process with a hard wall-clock limit per item (module docstring).

    The items of one solver go to the worker as one batch, and each result comes back through a
    queue as soon as it is done; the parent waits at most the item's hard limit for it. A worker
    that overruns is killed, one that dies is replaced, and the rest of the batch goes to the new
    worker.
    """

    def __init__(self) -> None:
        self._executor = None
        self._manager = None

    def _start(self):
        import os
        from multiprocessing.managers import SyncManager

        from loky import ProcessPoolExecutor
        from loky.backend.context import get_context

        if self._manager is None:  # the queues' process; it too dies with this one
            self._manager = SyncManager(ctx=get_context("loky"))
            self._manager.start(die_with_parent, (os.getpid(),))
        if self._executor is None:
            self._executor = ProcessPoolExecutor(max_workers=1, initializer=_quiet_worker, initargs=(os.getpid(),))
        return self._executor, self._manager.Queue()

    def _kill(self) -> None:
        if self._executor is not None:
            self._executor.shutdown(wait=False, kill_workers=True)
            self._executor = None

    def time_solves(self, solver: Solver, items: list[Item], repeats: int) -> Iterator[tuple[SolveResult, list[float]]]:
        """:func:`time_solve` of each item in the worker; an item whose worker dies or overruns becomes a result."""
        done = 0
        while done < len(items):
            executor, queue = self._start()
            future = executor.submit(_worker_batch, solver, items[done:], repeats, queue)
            started = _next_result(queue, future, STARTUP_LIMIT)  # the items' clocks start once it runs
            while done < len(items):
                qp, profile = items[done]
                limit = (1 + max(repeats, 1)) * profile.time_limit + GRACE
                start = time.perf_counter()
                outcome = _next_result(queue, future, limit) if started == _READY else started
                elapsed = time.perf_counter() - start
                if isinstance(outcome, tuple):
                    _, fields, times = outcome
                    yield SolveResult(problem=qp, **fields), times
                    done += 1
                    continue
                # No answer: overdue, the worker died, or it raised outside the solve (unpickling the solver)
                status, reason = self._no_answer(outcome, limit if started == _READY else None)
                result = failed(solver, qp, profile, status, reason)
                result.wall_time = elapsed
                yield result, [elapsed]
                done += 1
                break  # the rest of the batch goes to a fresh worker

    def map(self, function: Callable, tasks: Sequence[Task]) -> Iterator[tuple[str, object, SolveStatus, str]]:
        """Run ``function(*args)`` in the worker for each ``(key, args, limit)`` of ``tasks``, one after
        the other; yield ``(key, value, status, reason)`` as
        :meth:`~qpbench.distributed.DaskExecutor.map` does: ``solved`` with the value, ``timeout``
        past ``limit`` seconds (the worker killed), ``crashed`` when the worker died or the
        function raised (``value`` None). The closed loops' isolation (``sweep --workers 0``,
        ``simulate``)."""
        for key, args, limit in tasks:
            executor, queue = self._start()
            future = executor.submit(_worker_call, function, args, queue)
            started = _next_result(queue, future, STARTUP_LIMIT)
            if started != _READY:
                yield key, None, *self._no_answer(started, None)
                continue
            try:
                value = future.result(timeout=limit)
            except TimeoutError:
                yield key, None, *self._no_answer(None, limit)
            except (Exception, SystemExit) as error:  # noqa: BLE001 - what the function raised is its result
                yield key, None, *self._no_answer(error, limit)
            else:
                yield key, value, SolveStatus.SOLVED, ""

    def _no_answer(self, outcome: BaseException | None, limit: float | None) -> tuple[SolveStatus, str]:
        """Status and reason of an item or task that gave no answer: ``outcome`` None (overdue: past
        ``limit``, or not started within :data:`STARTUP_LIMIT` where ``limit`` is None), the pool
        broken (the worker died), or what raised. An overdue or dead worker is killed and replaced."""
        from loky.process_executor import BrokenProcessPool

        if outcome is None:
            self._kill()
            if limit is None:
                return SolveStatus.TIMEOUT, f"the worker did not start within {STARTUP_LIMIT:g} s: worker killed"
            return SolveStatus.TIMEOUT, f"no answer within the hard limit of {limit:.3g} s: worker killed"
        if isinstance(outcome, BrokenProcessPool):
            self._kill()
            return SolveStatus.CRASHED, f"worker died: {_exit_codes(outcome)}"
        return SolveStatus.CRASHED, describe_error(outcome)

    def close(self) -> None:
        """Stop the worker and the queue's manager."""
        if self._executor is not None:
            self._executor.shutdown(wait=True)
            self._executor = None
        if self._manager is not None:
            self._manager.shutdown()
            self._manager = None


def _next_result(queue, future, limit: float):
    """The next ``(index, fields, times)`` from the worker, the exception that ended it, or ``None`` (overdue)."""
    deadline = time.perf_counter() + limit
    while True:
        try:
            return queue.get(timeout=min(0.5, max(deadline - time.perf_counter(), 0.0)))
        except Empty:
            pass
        if future.done():
            error = future.exception()
            if error is not None:
                return error
            try:  # the batch ended: its last result may have arrived just now
                return queue.get(timeout=0.5)
            except Empty:
                return RuntimeError("the worker ended its batch without a result")
        if time.perf_counter() >= deadline:
            return None


def _exit_codes(error: Exception) -> str:
    """The signal or exit code loky reports for a dead worker (``SIGSEGV(-11)``, ``EXIT(3)``)."""
    found = re.search(r"exit codes of the workers are \{([^}]*)\}", str(error))
    return found.group(1) if found else str(error).splitlines()[0]


def make_executor(in_process: bool = False) -> InProcessExecutor | IsolatedExecutor:
    """The executor of a run: isolated by default, in this process with ``in_process``."""
    return InProcessExecutor() if in_process else IsolatedExecutor()
