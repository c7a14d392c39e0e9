"""The experiment protocol of Section V-A: 25 independent runs of 10,000 episodes a cell,
summarised as the rows of Tables II and III.

One run (its task, seeds and execution) is :mod:`coordlearn.experiment.task`; where the runs
run (this process, worker processes, Dask) is :mod:`coordlearn.experiment.executors`.  This
module makes the tasks of the cells asked for, runs them (:func:`run_experiment`), summarises
them (:func:`summarise`) and estimates the memory a run needs before it starts
(:func:`memory_needed`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import pandas as pd

from coordlearn.env.domains import load_domain
from coordlearn.experiment.executors import run_tasks
from coordlearn.experiment.metrics import summarise_frame
from coordlearn.experiment.readings import Reading, get_reading
from coordlearn.experiment.task import RunSummary, make_tasks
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
    "ExperimentResult",
    "SUMMARY_COLUMNS",
    "available_memory",
    "memory_needed",
    "run_experiment",
    "summarise",
]
