"""How much of a robot-cell screen's wall time the compiled loops take.

Draws ``--pairs`` robot-cell pairs per map (seeded) from the screens' grid files
(``data/sweep/cells-*.toml``, every unordered pair of free cells of MIT, PTG, CIT and SUNY),
runs their IL and JSAL cells twice:

1. through ``coordlearn sweep``'s engine (:func:`coordlearn.experiment.sweep.run_sweep`) on
   ``--jobs`` worker processes into a temporary folder: the wall time a user waits;
2. in this process, one run after another, timing only ``Approach.run`` (the compiled loop
   with its small set-up): the compute that no engineering can remove.

It prints both, the share of the workers' time spent in the compiled loops
(compute / (jobs x wall)), and the full screen's wall time extrapolated from the sample
(every pair of the four maps under each base, by map and approach).  Not a test.

Usage::

    .venv/bin/python benchmarks/screen_benchmark.py [--pairs 24] [--jobs 2] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from coordlearn.experiment.grid_file import load_grid  # noqa: E402
from coordlearn.experiment.grid_readings import Grid  # noqa: E402
from coordlearn.experiment.sweep import run_sweep  # noqa: E402
from coordlearn.experiment.task import make_tasks  # noqa: E402
from coordlearn.paths import data_dir  # noqa: E402


def sample_grid(grid: Grid, pairs: int, seed: int) -> tuple[Grid, int]:
    """The grid restricted to ``pairs`` of its robot-cell pairs (seeded), and how many it has."""
    (factor,) = grid.factors
    rng = np.random.default_rng(seed)
    picked = sorted(
        rng.choice(len(factor.values), size=min(pairs, len(factor.values)), replace=False)
    )
    values = tuple(factor.values[int(i)] for i in picked)
    small = Grid(
        grid.path,
        grid.domains,
        grid.approaches,
        grid.runs,
        grid.episodes,
        grid.window,
        grid.seed,
        grid.base,
        grid.mode,
        factors=(type(factor)(factor.key, factor.name, values),),
        fixed=grid.fixed,
    )
    return small, len(factor.values)


def compute_seconds(grid: Grid) -> float:
    """The seconds of Approach.run over every run of the grid, in this process."""
    total = 0.0
    for reading in grid.readings():
        for d in grid.domains:
            for a in grid.approaches:
                for task in make_tasks([d], [a], reading, grid.params, grid.seed, 0, grid.episodes):
                    dom = task.reading.domain(task.domain)
                    learner = task.reading.approach(task.approach)
                    sampled = np.array(task.sampled, dtype=np.int64)
                    began = time.perf_counter()
                    learner.run(dom, task.params, task.reading.dynamics, task.seed, sampled)
                    total += time.perf_counter() - began
    return total


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=24, help="pairs drawn per map and base")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    files = sorted((data_dir() / "sweep").glob("cells-*-*.toml"))
    if not files:
        print(
            "no data/sweep/cells-*.toml: write them first "
            "(python -m coordlearn.experiment.robot_cells grids)",
            file=sys.stderr,
        )
        return 2
    print(
        f"{len(files)} screen grids, {args.pairs} pairs each, {args.jobs} job(s), "
        f"{os.cpu_count()} CPUs"
    )
    wall_all = compute_all = full_estimate = 0.0
    for path in files:
        small, everything = sample_grid(load_grid(path), args.pairs, args.seed)
        compute_seconds(sample_grid(small, 1, args.seed)[0])  # load the compiled loops
        with tempfile.TemporaryDirectory() as tmp:
            began = time.perf_counter()
            run_sweep(small, Path(tmp) / "out", jobs=args.jobs, progress=False)
            wall = time.perf_counter() - began
        compute = compute_seconds(small)
        share = compute / (args.jobs * wall)
        estimate = wall * everything / len(small.factors[0].values)
        wall_all += wall
        compute_all += compute
        full_estimate += estimate
        print(
            f"{path.stem:22s} wall {wall:6.1f} s  compute {compute:6.1f} s  "
            f"in loops {share:5.1%}  full screen ~{estimate / 60:5.1f} min"
        )
    print(
        f"all: wall {wall_all:.1f} s, compute {compute_all:.1f} s, "
        f"in loops {compute_all / (args.jobs * wall_all):.1%}; "
        f"the whole screen ~{full_estimate / 60:.0f} min on {args.jobs} job(s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
