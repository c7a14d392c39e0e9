"""Where a sweep's runs run: in this process, on worker processes (joblib) or on Dask.

The numbers are the same wherever a run runs (they depend on its seed only); a worker that
loaded other code than the sweep that computed the run keys is refused.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
from collections.abc import Iterator, Sequence
from typing import Any

from coordlearn.env.domains import load_domain
from coordlearn.experiment.protocol import RunSummary, Task, execute
from coordlearn.experiment.run_keys import SweepError, code_version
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
    return [(index, execute(task)) for index, task in unit]


def _cost_hint(task: Task) -> float:
    return get_spec(task.approach).cost(load_domain(task.domain).n_cells)


def results(
    tasks: Sequence[Task], units: Sequence[Sequence[int]], jobs: int, dask: str | None
) -> Iterator[tuple[int, RunSummary]]:
    """(task index, result) as the runs finish, in this process, on ``jobs`` processes or on
    Dask, each of the ``units`` (lists of task indices) in one call of a worker; the numbers
    are the same wherever a run runs (they depend on its seed only)."""
    # The longest units first (JSAL on the large maps), so that no worker ends alone.
    work = [[(i, tasks[i]) for i in unit] for unit in units]
    work.sort(key=lambda unit: -sum(_cost_hint(t) for _, t in unit))
    if dask is not None:
        yield from _dask_results(work, jobs, dask)
    elif jobs == 1 or len(work) <= 1:
        for unit in units:
            for i in unit:
                yield i, execute(tasks[i])
    else:
        import joblib  # type: ignore[import-untyped]

        # loky keeps its worker processes between calls, so each compiles (or loads from
        # Numba's cache) the loops once; results come back as they finish
        parallel = joblib.Parallel(
            n_jobs=min(jobs, len(work)), backend="loky", return_as="generator_unordered"
        )
        version = code_version()
        for done in parallel(joblib.delayed(execute_checked)(unit, version) for unit in work):
            yield from done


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


__all__ = ["BATCH_RUNS", "check_dask", "execute_checked", "results"]
