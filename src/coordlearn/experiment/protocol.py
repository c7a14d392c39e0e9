"""The experiment protocol of Section V-A: 25 independent runs of 10,000 episodes.

Every run gets its own seed, spawned from the master seed with
:class:`numpy.random.SeedSequence`, so a run's numbers depend only on (master seed, run
index) and are identical for any number of worker processes.  From a run's
``SeedSequence`` come the seed of the compiled loop and the 50 episodes of the last 2,000
whose trajectories are kept (Fig. 6).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from coordlearn.env.config import STEP_METRICS
from coordlearn.env.domains import DOMAIN_NAMES, load_domain
from coordlearn.experiment.metrics import learning_curve, run_metrics, summarise_frame
from coordlearn.experiment.readings import Reading, get_reading
from coordlearn.learners import get_spec
from coordlearn.params import Parameters

SUMMARY_COLUMNS = (
    "domain",
    "approach",
    "states",
    "actions",
    "q_values",
    "reward",
    "reward_ci95",
    "collision_fraction",
    "collision_ci95",
    "steps",
    "steps_ci95",
)


@dataclass(frozen=True)
class Task:
    """One run of one (domain, approach) cell: everything a worker process needs."""

    domain: str
    approach: str
    reading: Reading
    params: Parameters
    run: int
    seed: int
    sampled: tuple[int, ...]
    curve_bin: int


@dataclass
class RunSummary:
    """What is kept of one run (small enough to send between processes)."""

    domain: str
    approach: str
    run: int
    seed: int
    reward: float
    collision_fraction: float
    steps: float
    arrived_fraction: float
    states: float
    actions: float
    q_values: float
    extras: dict[str, float]
    curve_reward: np.ndarray
    curve_collision: np.ndarray
    independent_degree: np.ndarray | None
    sampled: np.ndarray
    trajectories: np.ndarray = field(repr=False)


def run_seeds(
    seed: int, runs: int, episodes: int, window: int, samples: int
) -> list[tuple[int, tuple[int, ...]]]:
    """For each run: the compiled loop's seed and the sampled episodes of the last window."""
    out = []
    for child in np.random.SeedSequence(seed).spawn(runs):
        rng = np.random.default_rng(child)
        kernel_seed = int(rng.integers(0, 2**31 - 1))
        k = min(samples, window)
        sampled = np.sort(rng.choice(np.arange(episodes - window, episodes), size=k, replace=False))
        out.append((kernel_seed, tuple(int(e) for e in sampled)))
    return out


def execute(task: Task) -> RunSummary:
    """Run one task (in this or a worker process)."""
    domain = task.reading.domain(task.domain)
    approach = task.reading.approach(task.approach)
    result = approach.run(
        domain,
        task.params,
        task.reading.dynamics,
        task.seed,
        np.array(task.sampled, dtype=np.int64),
    )
    window = task.params.averaged_episodes
    m = run_metrics(result.log, window, task.reading.dynamics.step_metric)
    # both Step readings are kept, so that the identification can score either from one run
    extras = {
        f"steps_{metric}": run_metrics(result.log, window, metric).steps for metric in STEP_METRICS
    }
    extras.update(result.extras)
    _, curve_r, curve_c = learning_curve(result.log, task.curve_bin)
    return RunSummary(
        task.domain,
        task.approach,
        task.run,
        task.seed,
        m.reward,
        m.collision_fraction,
        m.steps,
        m.arrived_fraction,
        float(result.states),
        float(result.actions),
        float(result.q_values),
        extras,
        curve_r,
        curve_c,
        result.independent_degree,
        result.log.sampled,
        result.log.trajectories,
    )


def make_tasks(
    domains: Sequence[str],
    approaches: Sequence[str],
    reading: Reading,
    params: Parameters,
    seed: int,
    samples: int = 50,
    curve_bin: int = 10,
) -> list[Task]:
    """All runs of every (domain, approach) cell; each cell uses the same master seed.

    A name given twice is refused: its runs would be counted twice, and the cell's interval
    would come out too narrow.
    """
    for kind, names in (("domain", domains), ("approach", approaches)):
        twice = sorted({n for n in names if list(names).count(n) > 1})
        if twice:
            raise ValueError(f"{kind} {', '.join(twice)} given more than once")
    seeds = run_seeds(seed, params.runs, params.episodes, params.averaged_episodes, samples)
    return [
        Task(d, a, reading, params, r, s, sampled, curve_bin)
        for d in domains
        for a in approaches
        for r, (s, sampled) in enumerate(seeds)
    ]


def _ignore_interrupts() -> None:
    # Ctrl-C goes to the whole process group: the parent alone answers it (by terminating the
    # workers), so the workers print no tracebacks of their own.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_tasks(
    tasks: Sequence[Task],
    jobs: int = 1,
    progress: Callable[[RunSummary], None] | None = None,
    isolate: bool = False,
) -> list[RunSummary]:
    """Run tasks on ``jobs`` processes; results come back in task order.

    With one job the runs execute in this process, unless ``isolate``: then (as always with
    more jobs) they run in worker processes, at most one per task, and Ctrl-C terminates the
    workers at once, even inside a long compiled loop, instead of waiting for them.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    results: list[RunSummary | None] = [None] * len(tasks)
    workers = min(jobs, len(tasks))
    if workers <= 1 and not isolate:
        for i, t in enumerate(tasks):
            done = results[i] = execute(t)
            if progress:
                progress(done)
        return [r for r in results if r is not None]
    # Import every approach's module before forking, so that all workers run the code this
    # process loaded, even if the files change while the work goes on.
    for t in tasks:
        t.reading.approach(t.approach)
    # Longest cells first: JSAL on the large maps dominates the wall time.
    order = sorted(range(len(tasks)), key=lambda i: -_cost_hint(tasks[i]))
    pool = mp.get_context("fork").Pool(max(workers, 1), initializer=_ignore_interrupts)
    try:
        for i, done in pool.imap_unordered(_execute_indexed, [(i, tasks[i]) for i in order]):
            results[i] = done
            if progress:
                progress(done)
        pool.close()
    except BaseException:
        pool.terminate()  # Ctrl-C, or a failed run: the pending work is cancelled at once
        raise
    finally:
        pool.join()
    return [r for r in results if r is not None]


def _execute_indexed(item: tuple[int, Task]) -> tuple[int, RunSummary]:
    return item[0], execute(item[1])


def available_memory() -> float:
    """Bytes of memory this machine can give now (Linux's MemAvailable, else total RAM)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def memory_needed(
    cells: Sequence[tuple[str, str]],
    params: Parameters,
    step_cap: int,
    samples: int = 50,
    curve_bin: int = 10,
) -> tuple[float, float]:
    """Bytes one run needs at most while it runs (its tables and log, the largest over the
    (domain, approach) ``cells``), and the bytes that one run of every cell keeps for the
    result files; computed from the sizes alone, before anything is allocated."""
    peak, kept = 0.0, 0.0
    trajectories = float(min(samples, params.averaged_episodes)) * (step_cap + 1) * 2 * 8
    for domain, approach in cells:
        n = load_domain(domain).n_cells
        log = params.episodes * 49.0 + trajectories  # returns, collided, steps, arrivals, index
        peak = max(peak, get_spec(approach).memory(n) + log)
        kept += 2 * 8.0 * params.episodes / curve_bin + trajectories + 16.0 * n
    return peak, kept


def _cost_hint(task: Task) -> float:
    return get_spec(task.approach).cost(load_domain(task.domain).n_cells)


def summarise(runs: Iterable[RunSummary]) -> list[dict[str, object]]:
    """One row per (domain, approach) with the columns of Tables II and III: the runs' values
    summarised by :func:`~coordlearn.experiment.metrics.summarise_frame`."""
    cells: dict[tuple[str, str], list[RunSummary]] = {}
    for r in runs:
        cells.setdefault((r.domain, r.approach), []).append(r)
    # each cell's runs by run index, so that a mean does not depend on the order in which
    # the worker processes finished
    frame = pd.DataFrame(
        [
            {
                "domain": r.domain,
                "approach": r.approach,
                "states": r.states,
                "q_values": r.q_values,
                "reward": r.reward,
                "collision_fraction": r.collision_fraction,
                "steps": r.steps,
            }
            for rs in cells.values()
            for r in sorted(rs, key=lambda r: r.run)
        ],
        columns=[
            "domain",
            "approach",
            "states",
            "q_values",
            "reward",
            "collision_fraction",
            "steps",
        ],
    )
    return summarise_frame(frame).to_dict("records")


@dataclass
class ExperimentResult:
    """The runs of one or more cells and their summary rows."""

    runs: list[RunSummary]
    summary: list[dict[str, object]]
    reading: Reading
    params: Parameters
    curve_bin: int


def run_experiment(
    domain: str | Sequence[str],
    approach: str | Sequence[str],
    runs: int = 25,
    episodes: int = 10_000,
    seed: int = 0,
    *,
    reading: str | Reading = "identified",
    params: Parameters | None = None,
    jobs: int = 1,
    samples: int = 50,
    curve_bin: int = 10,
    progress: Callable[[RunSummary], None] | None = None,
) -> ExperimentResult:
    """Run the paper's protocol for one or more domains and approaches.

    Args:
        domain, approach: names (or lists of names) from Tables II and III.
        runs, episodes: the protocol's size (Table I: 25 and 10,000); they override
            ``params``.
        seed: the master seed; run r's seed is the r-th child of ``SeedSequence(seed)``.
        reading: ``literal`` or ``identified`` (:mod:`coordlearn.experiment.readings`).
        jobs: worker processes; the numbers do not depend on it.
        samples: episodes of the last N_avg whose trajectories are kept per run.
        curve_bin: episodes per point of the stored learning curves.
    """
    domains = [domain] if isinstance(domain, str) else list(domain)
    approaches = [approach] if isinstance(approach, str) else list(approach)
    domains = [load_domain(d).name for d in domains]
    approaches = [get_spec(a).name for a in approaches]
    rd = get_reading(reading) if isinstance(reading, str) else reading
    params = (params or Parameters()).replace(runs=runs, episodes=episodes)
    if curve_bin < 1 or params.episodes % curve_bin:
        raise ValueError(
            f"curve_bin must divide the number of episodes ({params.episodes}), got {curve_bin}"
        )
    tasks = make_tasks(domains, approaches, rd, params, seed, samples, curve_bin)
    results = run_tasks(tasks, jobs, progress)
    return ExperimentResult(results, summarise(results), rd, params, curve_bin)


__all__ = [
    "DOMAIN_NAMES",
    "ExperimentResult",
    "RunSummary",
    "SUMMARY_COLUMNS",
    "Task",
    "make_tasks",
    "run_experiment",
    "run_seeds",
    "run_tasks",
    "summarise",
]
