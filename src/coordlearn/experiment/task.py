"""One run of the protocol of Section V-A: its task, its seeds and its execution.

Every run gets its own seed, spawned from the master seed with
:class:`numpy.random.SeedSequence`, so a run's numbers depend only on (master seed, run
index) and are identical for any number of worker processes.  From a run's
``SeedSequence`` come the seed of the compiled loop and the 50 episodes of the last 2,000
whose trajectories are kept (Fig. 6).

:func:`execute` is where the code that computes a run's numbers starts
(:data:`coordlearn.experiment.run_keys.NUMBER_ROOT`): this module and what it imports make
the code version.  Where the runs run is :mod:`coordlearn.experiment.executors`; the summary
rows of Tables II and III are :mod:`coordlearn.experiment.protocol`'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from coordlearn.env.config import STEP_METRICS
from coordlearn.experiment.metrics import learning_curve, run_metrics
from coordlearn.experiment.readings import Reading
from coordlearn.params import Parameters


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


__all__ = ["RunSummary", "Task", "execute", "make_tasks", "run_seeds"]
