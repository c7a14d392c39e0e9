"""Throughput of the n-robot kernel (beyond the paper): robot-steps per second on one core.

For n = 2, 3, 4 robots on HG, TR and CMU (the standard placements) under the first
identified reading (``FIRST_IDENTIFIED``, which ``benchmarks/benchmark.py`` keeps too), the
team learners' compiled loops (``IL-N``, ``IDL-POOLED``, ``IDL-PAIRWISE``; and ``JSAL-N``
where its joint table is small) are timed as ``benchmarks/benchmark.py`` times
the two-robot loops: the process pinned to one CPU, a warm-up that excludes compilation,
``--runs`` seeded runs per cell, each timed ``--repeat`` times and its fastest time kept
(at n = 2 the team approach's, the two-robot loop's and the general loop's timings
alternate: a team of two runs the two-robot loop, ``learners.team.TeamApproach``, and
``general=True`` times the n-robot loop at n = 2 too).
A *robot-step* is one robot's decision and move: per episode, each robot counts the steps
until it arrived (or all of them); ``steps/s`` counts environment steps.  At n = 2 every
team loop is set beside the two-robot loop it extends (IL, JSAL, IDL), whose numbers it
gives exactly; the issue's targets are n = 2 within 10% of the two-robot loop and, at
n = 4, at least 5 M robot-steps/s for IL.

Usage::

    .venv/bin/python benchmarks/nrobots_benchmark.py [--episodes 10000] [--runs 3]
        [--repeat 3] [--csv data/benchmarks/nrobots.csv]

Not a test: pytest does not collect it.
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
import pandas as pd  # noqa: E402

from coordlearn.env.nrobots import robot_steps  # noqa: E402
from coordlearn.experiment.readings import FIRST_IDENTIFIED  # noqa: E402
from coordlearn.experiment.teams import team_reading  # noqa: E402
from coordlearn.learners import get_approach  # noqa: E402
from coordlearn.params import Parameters  # noqa: E402

MAPS = ("HG", "TR", "CMU")
ROBOTS = (2, 3, 4)
#: (team approach, the two-robot approach it extends)
TEAMS = (("IL-N", "IL"), ("JSAL-N", "JSAL"), ("IDL-POOLED", "IDL"), ("IDL-PAIRWISE", "IDL"))
#: JSAL-N is timed where its joint table has at most this many values (N^n 4^n).
JSAL_VALUES = 50_000_000
TARGET_RATIO = 0.9
TARGET_N4 = 5_000_000


def pin_to_one_core() -> str:
    if hasattr(os, "sched_setaffinity"):
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        return f"pinned to CPU {cpu}"
    return "not pinned (no sched_setaffinity)"


def params_for(episodes: int) -> Parameters:
    return Parameters(episodes=episodes, averaged_episodes=min(2000, episodes - 1))


def timed(
    names: tuple[str, ...], domain, episodes: int, runs: int, repeat: int
) -> list[tuple[int, int, float]]:
    """Per approach of ``names``: environment steps, robot-steps and seconds of ``runs`` runs
    (seeds 1..runs), each the fastest of ``repeat`` timings.  The approaches' timings
    alternate, so that a ratio between them sees the same load of a shared machine.  A name
    ``TEAM:general`` runs the team approach's n-robot loop even for two robots."""
    params = params_for(episodes)
    out = [[0, 0, 0.0] for _ in names]
    for seed in range(1, runs + 1):
        best = [float("inf")] * len(names)
        results = [None] * len(names)
        for _ in range(repeat):
            for k, name in enumerate(names):
                approach, _, how = name.partition(":")
                learner = get_approach(approach)
                extra = {"general": True} if how == "general" else {}
                t0 = time.perf_counter()
                results[k] = learner.run(
                    domain, params, FIRST_IDENTIFIED.dynamics, seed=seed, **extra
                )
                best[k] = min(best[k], time.perf_counter() - t0)
        for k, result in enumerate(results):
            out[k][0] += int(result.log.steps.sum())
            out[k][1] += robot_steps(result.log)
            out[k][2] += best[k]
    return [(int(a), int(b), float(c)) for a, b, c in out]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=10_000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--csv", type=Path, help="also write the figures to this CSV file")
    args = ap.parse_args(argv)
    if args.episodes < 2 or args.runs < 1 or args.repeat < 1:
        ap.error("need --episodes >= 2 and --runs, --repeat >= 1")
    where = pin_to_one_core()
    print(
        f"coordlearn n-robot benchmark: {args.runs} run(s) per cell, {args.episodes} episodes "
        f"per run (fastest of {args.repeat}), first-identified reading"
    )
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"{platform.machine()}, {where}"
    )
    t0 = time.perf_counter()
    for n in ROBOTS:  # warm-up: compile (or load from the cache) before timing
        dom = team_reading(FIRST_IDENTIFIED, n).domain("HG")
        for team, two in TEAMS:
            get_approach(team).run(dom, params_for(2), FIRST_IDENTIFIED.dynamics, seed=0)
            if n == 2:
                get_approach(team).run(
                    dom, params_for(2), FIRST_IDENTIFIED.dynamics, seed=0, general=True
                )
                get_approach(two).run(dom, params_for(2), FIRST_IDENTIFIED.dynamics, seed=0)
    print(f"warm-up (compilation / cache load): {time.perf_counter() - t0:.2f} s\n")

    rows = []
    header = (
        f"{'map':<4} {'n':>2} {'approach':<13} {'robot-steps/s':>14} {'steps/s':>12} "
        f"{'2-robot loop':>13} {'ratio':>6} {'general loop':>13} {'ratio':>6}"
    )
    print(header)
    print("-" * len(header))
    for name in MAPS:
        for n in ROBOTS:
            dom = team_reading(FIRST_IDENTIFIED, n).domain(name)
            for team, two in TEAMS:
                if team == "JSAL-N" and (dom.n_cells * 4) ** n > JSAL_VALUES:
                    continue
                names = (team, two, f"{team}:general") if n == 2 else (team,)
                figures = timed(names, dom, args.episodes, args.runs, args.repeat)
                steps, robot, sec = figures[0]
                row = {
                    "map": name,
                    "robots": n,
                    "approach": team,
                    "robot_steps_per_second": robot / sec,
                    "steps_per_second": steps / sec,
                    "two_robot_steps_per_second": np.nan,
                    "ratio": np.nan,
                    "general_steps_per_second": np.nan,
                    "general_ratio": np.nan,
                }
                two_rate = ratio = general_rate = general_ratio = ""
                if n == 2:
                    s2, _, sec2 = figures[1]
                    sg, _, secg = figures[2]
                    assert s2 == steps == sg, "a team of two must take the two-robot loop's steps"
                    row["two_robot_steps_per_second"] = s2 / sec2
                    row["ratio"] = row["steps_per_second"] / row["two_robot_steps_per_second"]
                    row["general_steps_per_second"] = sg / secg
                    row["general_ratio"] = sg / secg / row["two_robot_steps_per_second"]
                    two_rate = f"{row['two_robot_steps_per_second'] / 1e6:.1f} M"
                    ratio = f"{row['ratio']:.2f}"
                    general_rate = f"{row['general_steps_per_second'] / 1e6:.1f} M"
                    general_ratio = f"{row['general_ratio']:.2f}"
                rows.append(row)
                print(
                    f"{name:<4} {n:>2} {team:<13} {row['robot_steps_per_second'] / 1e6:>12.1f} M "
                    f"{row['steps_per_second'] / 1e6:>10.1f} M {two_rate:>13} {ratio:>6} "
                    f"{general_rate:>13} {general_ratio:>6}",
                    flush=True,
                )
    frame = pd.DataFrame(rows)
    print()
    at2 = frame[frame["robots"] == 2].groupby("approach")[["ratio", "general_ratio"]].min()
    for team, (ratio, general) in at2.iterrows():
        verdict = "meets" if ratio >= TARGET_RATIO else "misses"
        print(
            f"n = 2, {team}: slowest ratio to the two-robot loop {ratio:.2f} ({verdict} >= 0.9; "
            f"a team of two runs that loop); its general n-robot loop at n = 2: {general:.2f}"
        )
    il4 = frame[(frame["robots"] == 4) & (frame["approach"] == "IL-N")]
    low = il4["robot_steps_per_second"].min()
    verdict = "meets" if low >= TARGET_N4 else "misses"
    print(f"n = 4, IL-N: slowest {low / 1e6:.1f} M robot-steps/s ({verdict} the 5 M target)")
    if args.csv:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        frame.assign(
            machine=platform.machine(), python=platform.python_version(), numba=numba.__version__
        ).to_csv(args.csv, index=False, float_format="%.6g")
        print(f"wrote {args.csv}", file=sys.stderr)


if __name__ == "__main__":
    main()
