"""Throughput of the compiled IL and JSAL loops, and of the plain-Python oracle IL.

Environment steps per second on one core (the process is pinned to one CPU where the OS
allows it), on HG, TR and CMU under the FIRST_IDENTIFIED and LITERAL readings.  The compiled
loops are warmed up first so that Numba's compilation is not timed.  A run's steps are
``sum(log.steps)``; a cell's figure is the total steps of its runs over their total time,
where each run is timed ``--repeat`` times and its fastest time is kept (a seeded run repeats
exactly, so the spread is the machine's noise, which only ever adds time; ``timeit`` keeps
the minimum for the same reason).
The oracle (``tests/oracle.py``) learns fewer episodes (``--oracle-episodes``); its figure
is also steps per second, so the ratio compiled IL / oracle IL compares like with like.

Usage::

    .venv/bin/python benchmarks/benchmark.py [--episodes 10000] [--runs 3] [--repeat 3]
        [--oracle-episodes 200]

Not a test: pytest does not collect it (not under tests/, not named test_*.py).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numba  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import oracle  # noqa: E402
from coordlearn.experiment.readings import FIRST_IDENTIFIED, LITERAL  # noqa: E402
from coordlearn.learners.il import IL  # noqa: E402
from coordlearn.learners.jsal import JSAL  # noqa: E402
from coordlearn.params import Parameters  # noqa: E402

DOMAINS = ("HG", "TR", "CMU")
READINGS = (FIRST_IDENTIFIED, LITERAL)
#: The issue's target: environment steps per second on one core, for IL and JSAL.
TARGET = 10_000_000


def pin_to_one_core() -> str:
    if hasattr(os, "sched_setaffinity"):
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        return f"pinned to CPU {cpu}"
    return "not pinned (no sched_setaffinity)"


def params_for(episodes: int) -> Parameters:
    return Parameters(episodes=episodes, averaged_episodes=min(2000, episodes - 1))


def time_compiled(
    approach, domain, dynamics, episodes: int, runs: int, repeat: int
) -> tuple[int, float]:
    """Total steps and seconds of ``runs`` runs (seeds 1..runs), each the fastest of
    ``repeat`` timings."""
    params = params_for(episodes)
    steps, seconds = 0, 0.0
    for seed in range(1, runs + 1):
        best = float("inf")
        for _ in range(repeat):
            t0 = time.perf_counter()
            result = approach.run(domain, params, dynamics, seed=seed)
            best = min(best, time.perf_counter() - t0)
        seconds += best
        steps += int(result.log.steps.sum())
    return steps, seconds


def time_oracle(domain, dynamics, episodes: int, runs: int) -> tuple[int, float]:
    params = Parameters()
    steps, seconds = 0, 0.0
    for seed in range(1, runs + 1):
        t0 = time.perf_counter()
        result = oracle.il(domain, params, dynamics, episodes, oracle.uniforms(seed))
        seconds += time.perf_counter() - t0
        steps += sum(result.steps)
    return steps, seconds


def rate(steps: int, seconds: float) -> float:
    return steps / seconds if seconds > 0 else float("nan")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--episodes",
        type=int,
        default=10_000,
        help="episodes per compiled run (default 10000, the paper's N)",
    )
    ap.add_argument("--runs", type=int, default=3, help="runs (seeds) per cell (default 3)")
    ap.add_argument(
        "--repeat",
        type=int,
        default=3,
        help="timings per compiled run, the fastest kept (default 3)",
    )
    ap.add_argument(
        "--oracle-episodes",
        type=int,
        default=200,
        help="episodes per oracle run (default 200; plain Python is slow)",
    )
    args = ap.parse_args(argv)
    if args.episodes < 2 or args.runs < 1 or args.repeat < 1 or args.oracle_episodes < 1:
        ap.error("need --episodes >= 2 and --runs, --repeat, --oracle-episodes >= 1")

    where = pin_to_one_core()
    print(
        f"coordlearn benchmark: {args.runs} run(s) per cell, {args.episodes} episodes per "
        f"compiled run (fastest of {args.repeat}), {args.oracle_episodes} per oracle run"
    )
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"{platform.machine()}, {where}"
    )

    approaches = {"IL": IL(), "JSAL": JSAL()}
    t0 = time.perf_counter()
    for reading in READINGS:  # warm-up: compile (or load from the cache) before timing
        for approach in approaches.values():
            approach.run(reading.domain("HG"), params_for(2), reading.dynamics, seed=0)
    print(f"warm-up (compilation / cache load): {time.perf_counter() - t0:.2f} s")
    print()

    header = (
        f"{'reading':<10} {'map':<4} {'IL steps/s':>12} {'JSAL steps/s':>13} "
        f"{'oracle IL st/s':>15} {'IL/oracle':>10} {'IL steps':>11} {'JSAL steps':>11} "
        f"{'oracle steps':>12}"
    )
    print(header)
    print("-" * len(header))
    slowest = {"IL": float("inf"), "JSAL": float("inf")}
    for reading in READINGS:
        for name in DOMAINS:
            domain = reading.domain(name)
            il_steps, il_s = time_compiled(
                approaches["IL"], domain, reading.dynamics, args.episodes, args.runs, args.repeat
            )
            js_steps, js_s = time_compiled(
                approaches["JSAL"], domain, reading.dynamics, args.episodes, args.runs, args.repeat
            )
            or_steps, or_s = time_oracle(domain, reading.dynamics, args.oracle_episodes, args.runs)
            il_rate, js_rate, or_rate = (
                rate(il_steps, il_s),
                rate(js_steps, js_s),
                rate(or_steps, or_s),
            )
            print(
                f"{reading.name:<10} {name:<4} {il_rate:>12,.0f} {js_rate:>13,.0f} "
                f"{or_rate:>15,.0f} {il_rate / or_rate:>9,.0f}x {il_steps:>11,} "
                f"{js_steps:>11,} {or_steps:>12,}"
            )
            slowest["IL"] = min(slowest["IL"], il_rate)
            slowest["JSAL"] = min(slowest["JSAL"], js_rate)
    print()
    for name, value in slowest.items():
        verdict = "meets" if value >= TARGET else "misses"
        print(
            f"slowest {name} cell: {value / 1e6:.1f} M steps/s ({verdict} the target of "
            f"{TARGET / 1e6:.0f} M steps/s on one core)"
        )


if __name__ == "__main__":
    main()
