"""Where runs run: in this process, on worker processes (a fork pool) or on Dask.

One executor for every command: :func:`results` runs units of tasks (lists of task indices,
the runs of one sweep cell a few at a time) and gives (index, result) as they finish;
:func:`run_tasks` (``run``, ``reproduce``, the book, the identification study) is the same
with one task a unit and the results in task order.  The numbers are the same wherever a run
runs (they depend on its seed only); a Dask worker that loaded other code than the process
that computed the run keys is refused.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import os
import signal
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from coordlearn.env.domains import load_domain
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.run_keys import code_version
from coordlearn.experiment.task import RunSummary, Task, execute
from coordlearn.learners import get_spec

#: The most runs of one cell that go to a worker in one call: a screen's cells are short
#: (tens of milliseconds a run), and one call per run would spend a good part of the time
#: sending tasks and results between processes; more would leave workers idle at the end.
BATCH_RUNS = 5


def execute_checked(unit: Sequence[tuple[int, Task]], version: str) -> list[tuple[int, RunSummary]]:
    """Run a unit of tasks (the runs of one cell) in a worker process; refuse if the worker
    loaded other code than the process that computed the run keys (a file edited meanwhile,
    a cluster node with another checkout), whose numbers would be stored under the wrong
    key."""
    mine = code_version()
    if mine != version:
        raise SweepError(
            f"a worker runs code version {mine}, the sweep {version}: the package's sources "
            "changed during the sweep or differ between machines; run the sweep again"
        )
    return _run_unit(unit)


def cost_hint(task: Task) -> float:
    """The registry's cost hint of a task's run (its approach on its map's size): the order
    in which runs are handed out, longest first, so that no worker ends alone."""
    return get_spec(task.approach).cost(load_domain(task.domain).n_cells)


def results(
    tasks: Sequence[Task],
    units: Sequence[Sequence[int]],
    jobs: int,
    dask: str | None = None,
    isolate: bool = False,
) -> Iterator[tuple[int, RunSummary]]:
    """(task index, result) as the runs finish: in this process, on ``jobs`` worker processes
    or on Dask, each of the ``units`` (lists of task indices) in one call of a worker.

    With one job (or one unit) the runs execute in this process, unless ``isolate``: then (as
    always with more jobs) they run in worker processes, and Ctrl-C terminates the workers at
    once, even inside a long compiled loop, instead of waiting for them.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if dask is None and (jobs == 1 or len(units) <= 1) and not isolate:
        for unit in units:
            for i in unit:
                yield i, execute(tasks[i])
        return
    # For workers only: the longest units first (JSAL on the large maps), so that no worker
    # ends alone.
    work = [[(i, tasks[i]) for i in unit] for unit in units]
    work.sort(key=lambda unit: -sum(cost_hint(t) for _, t in unit))
    if dask is not None:
        yield from _dask_results(work, jobs, dask)
    else:
        yield from _pool_results(work, max(1, min(jobs, len(work))))


def run_tasks(
    tasks: Sequence[Task],
    jobs: int = 1,
    progress: Callable[[RunSummary], None] | None = None,
    isolate: bool = False,
) -> list[RunSummary]:
    """Run tasks on ``jobs`` processes (:func:`results`, one task a unit); the results come
    back in task order, and ``progress`` is called with each as it finishes."""
    done: list[RunSummary | None] = [None] * len(tasks)
    for i, summary in results(tasks, [[i] for i in range(len(tasks))], jobs, isolate=isolate):
        done[i] = summary
        if progress:
            progress(summary)
    return [r for r in done if r is not None]


def _ignore_interrupts() -> None:
    # Ctrl-C goes to the whole process group: the parent alone answers it (by terminating the
    # workers), so the workers print no tracebacks of their own.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_unit(unit: Sequence[tuple[int, Task]]) -> list[tuple[int, RunSummary]]:
    return [(index, execute(task)) for index, task in unit]


def _pool_results(
    work: Sequence[Sequence[tuple[int, Task]]], workers: int
) -> Iterator[tuple[int, RunSummary]]:
    # Import every approach's module before forking, so that all workers run the code this
    # process loaded (and computed the run keys with), even if the files change meanwhile.
    for unit in work:
        for _, task in unit:
            task.reading.approach(task.approach)
    pool = mp.get_context("fork").Pool(workers, initializer=_ignore_interrupts)
    try:
        for done in pool.imap_unordered(_run_unit, work):
            yield from done
        pool.close()
    except BaseException:
        # Ctrl-C, a failed run, or a caller that stops reading: the pending work is
        # cancelled at once
        pool.terminate()
        raise
    finally:
        pool.join()


def _dask_results(
    work: Sequence[Sequence[tuple[int, Task]]], jobs: int, address: str
) -> Iterator[tuple[int, RunSummary]]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError(
            "--dask needs Dask: pip install 'coordlearn[cluster]' (dask and distributed)"
        ) from None
    cluster = None
    if address == "local":
        cluster = LocalCluster(
            n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        version = code_version()
        futures = [
            client.submit(execute_checked, unit, version, pure=False, priority=-rank)
            for rank, unit in enumerate(work)
        ]
        for fut in as_completed(futures):
            yield from fut.result()
    except BaseException:
        # Ctrl-C (or a failure): stop at once and quietly.  The nannies would wait 4 s for
        # each worker busy in a compiled loop, logging warnings as they go; our own local
        # workers are killed instead (by their process ids) and the closing is not logged.
        with _quiet_distributed():
            if cluster is not None:
                _kill_workers(cluster)
            with contextlib.suppress(Exception):
                client.close(timeout=1)
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close(timeout=1)
        raise
    else:
        client.close()
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def _quiet_distributed() -> Iterator[None]:
    """Silence Dask's loggers while a cluster is torn down after Ctrl-C."""
    names = ["distributed", "tornado", "asyncio"]
    names += [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def _kill_workers(cluster: Any) -> None:
    """Kill the worker processes of our own local cluster, by their process ids."""
    for nanny in list(getattr(cluster, "workers", {}).values()):
        pid = getattr(getattr(getattr(nanny, "process", None), "process", None), "pid", None)
        if isinstance(pid, int) and pid > 0:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


def check_dask(dask: str | None) -> None:
    if dask is None or dask == "local":
        return
    if not isinstance(dask, str) or ":" not in dask:
        raise SweepError(
            f"--dask takes local or a scheduler's address such as tcp://host:8786, got {dask!r}"
        )


__all__ = ["BATCH_RUNS", "check_dask", "cost_hint", "execute_checked", "results", "run_tasks"]
