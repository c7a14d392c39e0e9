"""Throughput of the PettingZoo environments (:mod:`coordlearn.envs`) beside the compiled loop.

Environment steps per second on one core (pinned where the OS allows it), on HG and CMU,
with random actions, through

* the ``ParallelEnv`` API with actions drawn by ``env.action_space(agent).sample()`` (the
  usual PettingZoo loop);
* the same API with the actions drawn beforehand (numpy), i.e. the environment's own cost;
* the AEC API (PettingZoo's ``parallel_to_aec`` conversion) with ``sample()``;

and, for scale, the compiled IL loop of ``benchmarks/benchmark.py`` (learning included: the
compiled loop chooses, steps and updates in one, and has no per-step Python at all).  Each
figure is the total steps over the total time of the fastest of ``--repeat`` timings; an
episode of random actions ends at the first collision, when both robots arrived, or at
T = 1000 steps, as the chosen reading says.

Usage::

    .venv/bin/python benchmarks/envs_benchmark.py [--reading identified] [--steps 200000]
        [--repeat 3] [--episodes 10000] [--csv data/benchmarks/envs.csv]

With ``--csv`` the figures are also written as a tidy table (one row per map and API, with
the machine and versions), which chapter 9 of the book quotes.

Not a test: pytest does not collect it.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numba  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import pettingzoo  # noqa: E402
from benchmark import params_for, pin_to_one_core, rate, time_compiled  # noqa: E402

from coordlearn import envs  # noqa: E402
from coordlearn.experiment.readings import get_reading  # noqa: E402
from coordlearn.learners.il import IL  # noqa: E402

DOMAINS = ("HG", "CMU")


def time_parallel(
    domain: str, reading: str, steps: int, presampled: bool, seed: int = 0
) -> tuple[int, float]:
    """Steps and seconds of random-action episodes through ``ParallelEnv.step`` until at
    least ``steps`` steps were taken."""
    par = envs.parallel_env(domain, reading)
    par.reset(seed=seed)
    for i, agent in enumerate(par.possible_agents):
        par.action_space(agent).seed(seed + i)
    drawn = np.random.default_rng(seed).integers(0, 4, size=(steps + par.step_cap, 2)).tolist()
    agents = par.possible_agents
    done = 0
    t0 = time.perf_counter()
    while done < steps:
        par.reset()
        while par.agents:
            if presampled:
                row = drawn[done]
                actions = {a: row[i] for i, a in enumerate(agents) if a in par.agents}
            else:
                actions = {a: par.action_space(a).sample() for a in par.agents}
            par.step(actions)
            done += 1
    return done, time.perf_counter() - t0


def time_aec(domain: str, reading: str, steps: int, seed: int = 0) -> tuple[int, float]:
    """Like :func:`time_parallel` through the AEC form; a step is one step of both robots
    (one ``ParallelEnv.step``), however many ``env.step`` calls it takes."""
    aec = envs.env(domain, reading)
    aec.reset(seed=seed)
    for i, agent in enumerate(aec.possible_agents):
        aec.action_space(agent).seed(seed + i)
    inner = aec.unwrapped
    done = 0
    t0 = time.perf_counter()
    while done < steps:
        aec.reset()
        start = done
        for agent in aec.agent_iter():
            _, _, term, trunc, _ = aec.last()
            aec.step(None if term or trunc else aec.action_space(agent).sample())
        done = start + inner._t
    return done, time.perf_counter() - t0


def fastest(fn, repeat: int, *args) -> tuple[int, float]:
    best = (0, float("inf"))
    for _ in range(repeat):
        steps, seconds = fn(*args)
        if seconds < best[1]:
            best = (steps, seconds)
    return best


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reading", default="identified", choices=("literal", "identified"))
    ap.add_argument(
        "--steps",
        type=int,
        default=200_000,
        help="environment steps per Python-API timing (default 200000)",
    )
    ap.add_argument("--repeat", type=int, default=3, help="timings per figure, fastest kept")
    ap.add_argument(
        "--episodes",
        type=int,
        default=10_000,
        help="episodes of the compiled IL run (default 10000, the paper's N)",
    )
    ap.add_argument("--csv", type=Path, help="also write the figures to this CSV file")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.repeat < 1 or args.episodes < 2:
        ap.error("need --steps, --repeat >= 1 and --episodes >= 2")

    where = pin_to_one_core()
    reading = get_reading(args.reading)
    print(
        f"coordlearn.envs benchmark, {reading.name} reading: random actions, >= {args.steps:,} "
        f"steps per Python-API figure, fastest of {args.repeat}"
    )
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"pettingzoo {pettingzoo.__version__}, {platform.machine()}, {where}"
    )
    t0 = time.perf_counter()
    time_parallel("HG", reading.name, 10, True)  # warm-up: compile or load the step
    time_aec("HG", reading.name, 10)
    IL().run(reading.domain("HG"), params_for(2), reading.dynamics, seed=0)
    print(f"warm-up (compilation / cache load): {time.perf_counter() - t0:.2f} s")
    print()
    header = (
        f"{'map':<4} {'parallel, sample()':>19} {'parallel, numpy':>16} "
        f"{'AEC, sample()':>14} {'compiled IL':>14} {'IL / parallel':>14}"
    )
    print(header + "\n" + "-" * len(header))
    machine = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "pettingzoo": pettingzoo.__version__,
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }
    rows: list[dict[str, object]] = []
    for name in DOMAINS:
        par_sample = rate(
            *fastest(time_parallel, args.repeat, name, reading.name, args.steps, False)
        )
        par_numpy = rate(*fastest(time_parallel, args.repeat, name, reading.name, args.steps, True))
        aec = rate(*fastest(time_aec, args.repeat, name, reading.name, args.steps))
        il = rate(
            *time_compiled(
                IL(), reading.domain(name), reading.dynamics, args.episodes, 1, args.repeat
            )
        )
        print(
            f"{name:<4} {par_sample:>19,.0f} {par_numpy:>16,.0f} {aec:>14,.0f} {il:>14,.0f} "
            f"{il / par_sample:>13,.0f}x"
        )
        for api, value in (
            ("parallel_sample", par_sample),
            ("parallel_numpy", par_numpy),
            ("aec_sample", aec),
            ("compiled_il", il),
        ):
            rows.append(
                {
                    "map": name,
                    "reading": reading.name,
                    "api": api,
                    "steps_per_second": round(value),
                    **machine,
                }
            )
    print()
    print(
        "steps per second; a step moves both robots.  The Python API pays for dicts, "
        "space sampling and one Numba dispatch per step; use the compiled loops "
        "(coordlearn.learners) for the paper's protocol."
    )
    if args.csv:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with args.csv.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
            writer.writeheader()
            writer.writerows(rows)
        print(f"wrote {args.csv}")


if __name__ == "__main__":
    main()
