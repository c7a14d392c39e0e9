"""The ``coordlearn`` command line tool.

    coordlearn show HG
    coordlearn run --domain HG --approach IDL [--runs 25] [--episodes 10000] [--seed 0]
                   [--jobs N] [--robots N] --out DIR
    coordlearn reproduce [--domains ...] [--approaches ...] [--reading identified]
                         [--jobs N] --out DIR
    coordlearn identify [--jobs N] [--out data/identification]
    coordlearn sweep GRID.toml --out DIR [--jobs N] [--dask local|ADDRESS]

Bad input ends with one line on stderr (``coordlearn: error: ...``) and exit status 2, before
any work starts; Ctrl-C ends with status 130 within about a second and leaves the output
folder as it was.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from tqdm import tqdm

from coordlearn.env.domains import DOMAIN_NAMES, MapError
from coordlearn.experiment.readings import READINGS
from coordlearn.learners import approach_names
from coordlearn.params import Parameters


class UsageError(Exception):
    """A bad command line; reported as one line with exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one clear line, not the usage block
        raise UsageError(message)


def _names(values: Sequence[str] | None, known: Sequence[str], kind: str) -> list[str]:
    """The names given (comma- or space-separated, any case), each once; all when none."""
    if values is None:
        return list(known)
    out: list[str] = []
    for v in values:
        for name in v.split(","):
            key = name.strip().upper()
            if not key:
                continue
            if key not in known:
                raise UsageError(f"unknown {kind} {name.strip()!r}; choose from {', '.join(known)}")
            if key in out:  # counted once: a name given twice must not count its runs twice
                note(f"{kind} {key} given more than once; it runs once")
                continue
            out.append(key)
    if not out:
        raise UsageError(f"no {kind} named; choose from {', '.join(known)}")
    return out


def _approaches(values: Sequence[str] | None, robots: int | None) -> list[str]:
    """The approaches named (all of the paper's and those registered with them when none);
    with ``robots``, the names that learn for n robots (``IL`` for ``IL-N``), each once."""
    if robots is None:
        known = approach_names(extra=True)
        return _names(values, known, "approach") if values else list(approach_names())
    from coordlearn.experiment.teams import PlacementError
    from coordlearn.learners.team import team_names, team_row_name

    if robots < 2:
        raise UsageError(f"--robots must be at least 2, got {robots}")
    if values is None:
        return list(team_names())
    out: list[str] = []
    for name in _names(values, approach_names(extra=True), "approach"):
        try:
            row = team_row_name(name)
        except (KeyError, PlacementError) as exc:
            raise UsageError(f"--robots {robots}: {exc.args[0]}") from None
        if row not in out:
            out.append(row)
    return out


def note(text: str) -> None:
    print(f"coordlearn: note: {text}", file=sys.stderr)


def _reading_name(value: str) -> str:
    key = value.strip().lower()
    if key not in READINGS:
        raise argparse.ArgumentTypeError(
            f"unknown reading {value!r}; choose from {', '.join(READINGS)}"
        )
    return key


def check_counts(args: argparse.Namespace) -> None:
    """The protocol's whole numbers, each named when it is wrong (before any work)."""
    for flag, value, low in (
        ("--runs", args.runs, 2),
        ("--episodes", args.episodes, 2),
        ("--jobs", args.jobs, 1),
        ("--seed", args.seed, 0),
    ):
        if value < low:
            raise UsageError(f"{flag} must be at least {low}, got {value}")
    window = getattr(args, "window", None)
    if window is not None and not 1 <= window < args.episodes:
        raise UsageError(
            f"--window must lie in [1, --episodes), got {window} with --episodes {args.episodes}"
        )
    curve_bin = getattr(args, "curve_bin", None)
    if curve_bin is not None and (curve_bin < 1 or args.episodes % curve_bin):
        raise UsageError(f"--curve-bin must divide --episodes ({args.episodes}), got {curve_bin}")
    alpha = getattr(args, "alpha", None)
    if alpha is not None and not 0.0 < alpha <= 1.0:
        raise UsageError(f"--alpha must lie in (0, 1], got {alpha}")


def _gib(n: float) -> str:
    gib = n / 2**30
    return f"{gib:,.1f} GiB" if gib < 1e6 else f"{gib:.1e} GiB"


def _params(args: argparse.Namespace) -> Parameters:
    return Parameters().replace(
        runs=args.runs, episodes=args.episodes, averaged_episodes=args.window, alpha=args.alpha
    )


def _add_protocol(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=25, help="Monte Carlo runs (default 25)")
    p.add_argument("--episodes", type=int, default=10_000, help="episodes per run (default 10000)")
    p.add_argument(
        "--window",
        type=int,
        default=2_000,
        help="last episodes averaged for the tables (default 2000)",
    )
    p.add_argument(
        "--alpha", type=float, default=0.05, help="learning rate in (0, 1] (default 0.05)"
    )
    p.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    p.add_argument(
        "--reading",
        default="identified",
        type=_reading_name,
        help=f"which reading of the open semantics: {', '.join(READINGS)} (default identified)",
    )
    p.add_argument(
        "--curve-bin",
        type=int,
        default=10,
        help="episodes per point of the learning curves (default 10)",
    )
    p.add_argument(
        "--robots",
        type=int,
        default=None,
        help="n >= 2 robots on the standard placements, with the approaches for n robots "
        "(beyond the paper; IL, JSAL, IDL-PAIRWISE, IDL-POOLED); default: the paper's two",
    )
    p.add_argument("--out", required=True, help="output folder")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="coordlearn", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    show = sub.add_parser("show", help="print a domain's map, size, robot cells and provenance")
    show.add_argument("domain", nargs="+", help="one or more domains (HG, TTG, ...; or HG,TR)")
    show.add_argument("--reading", default="identified", type=_reading_name)
    show.add_argument("--robots", type=int, default=None, help="n robots (standard placement)")

    run = sub.add_parser("run", help="run one domain and approach at the paper's protocol")
    run.add_argument("--domain", required=True)
    run.add_argument("--approach", required=True)
    _add_protocol(run)

    rep = sub.add_parser("reproduce", help="run every domain x approach cell (Tables II and III)")
    rep.add_argument("--domains", nargs="+", help=f"default: all of {' '.join(DOMAIN_NAMES)}")
    rep.add_argument(
        "--approaches",
        nargs="+",
        help=f"default: all of {' '.join(approach_names())} (beyond the paper, by name: "
        f"{' '.join(n for n in approach_names(extra=True) if n not in approach_names())})",
    )
    rep.add_argument(
        "--trajectory-domains",
        nargs="*",
        default=["HG"],
        help="domains whose sampled trajectories are written (default HG, Fig. 6)",
    )
    _add_protocol(rep)

    ident = sub.add_parser("identify", help="the identification study on the IL and JSAL rows")
    ident.add_argument("--jobs", type=int, default=1)
    ident.add_argument("--runs", type=int, default=25)
    ident.add_argument("--episodes", type=int, default=10_000)
    ident.add_argument("--seed", type=int, default=0)
    ident.add_argument(
        "--stage",
        choices=("all", "grid", "cells", "pool"),
        default="all",
        help="pool: the second identification, the best reading of the rebuilt plausible "
        "set (data/sweep/plausible-cells), written to OUT/identified.csv",
    )
    ident.add_argument("--out", default="data/identification")

    from coordlearn.experiment import sweep

    sweep.add_parser(sub)
    return parser


def _run_cells(
    args: argparse.Namespace,
    domains: list[str],
    approaches: list[str],
    trajectory_domains: set[str] | None,
) -> int:
    from coordlearn.experiment.executors import run_tasks
    from coordlearn.experiment.output import ResultFolder
    from coordlearn.experiment.protocol import (
        ExperimentResult,
        available_memory,
        memory_needed,
        summarise,
    )
    from coordlearn.experiment.readings import get_reading
    from coordlearn.experiment.reporting import write_results
    from coordlearn.experiment.task import make_tasks

    check_counts(args)
    params = _params(args)
    reading = get_reading(args.reading)
    folder = ResultFolder(args.out)
    cells = len(domains) * len(approaches)
    # the memory, from the sizes alone, before anything is allocated
    tasks_count = cells * params.runs
    workers = min(args.jobs, tasks_count)
    robots = getattr(args, "robots", None)
    if robots is None:
        per_run, kept_per_run = memory_needed(
            [(d, a) for d in domains for a in approaches],
            params,
            reading.dynamics.step_cap,
            curve_bin=args.curve_bin,
        )
    else:  # n robots: the placements, the team approaches and their tables checked first
        from coordlearn.experiment.teams import team_memory_needed, team_reading

        reading = team_reading(reading, robots)
        per_run, kept_per_run = team_memory_needed(
            [(d, a) for d in domains for a in approaches],
            reading,
            params,
            workers,
            curve_bin=args.curve_bin,
        )
    running, kept = per_run * workers, kept_per_run * params.runs
    if running + kept > available_memory():
        raise UsageError(
            f"{cells} cell(s) x {params.runs} runs x {params.episodes} episodes need about "
            f"{_gib(running + kept)} ({_gib(running)} for the runs in progress, {_gib(kept)} "
            f"kept for the result files), more than the {_gib(available_memory())} available"
        )
    cores = os.cpu_count() or 1
    if args.jobs > cores or args.jobs > tasks_count:
        note(
            f"--jobs {args.jobs}: running {workers} worker process(es) for {tasks_count} "
            f"run(s) on {cores} core(s)"
        )
    with folder:
        tasks = make_tasks(
            domains, approaches, reading, params, args.seed, curve_bin=args.curve_bin
        )
        print(
            f"coordlearn: {len(domains)} domain(s) x {len(approaches)} approach(es) x "
            f"{params.runs} runs x {params.episodes} episodes, {reading.name} reading, "
            + (f"{robots} robots, " if robots is not None else "")
            + f"{workers} job(s); writing to {folder.target}",
            file=sys.stderr,
        )
        with tqdm(total=len(tasks), unit="run", file=sys.stderr, dynamic_ncols=True) as bar:

            def tick(r):
                bar.set_postfix_str(f"{r.domain} {r.approach}", refresh=False)
                bar.update()

            # in worker processes even with one job, so that Ctrl-C is answered at once
            runs = run_tasks(tasks, workers, tick, isolate=True)
        result = ExperimentResult(runs, summarise(runs), reading, params, args.curve_bin)
        paths = write_results(result, folder, trajectory_domains)
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    writes: str | None = None  # the folder a command writes, for the message on Ctrl-C
    try:
        args = parser.parse_args(argv)
        if args.command == "show":
            from coordlearn.experiment.readings import get_reading

            names = _names(args.domain, DOMAIN_NAMES, "domain")
            reading = get_reading(args.reading)
            if args.robots is not None:
                from coordlearn.experiment.teams import describe_team, team_reading

                print(
                    "\n\n".join(describe_team(team_reading(reading, args.robots), n) for n in names)
                )
                return 0
            print("\n\n".join(reading.domain(name).describe() for name in names))
            return 0
        writes = str(Path(args.out)) if str(args.out).strip() else None
        if args.command == "run":
            domain = _names([args.domain], DOMAIN_NAMES, "domain")
            approach = _approaches([args.approach], args.robots)
            if len(domain) != 1 or len(approach) != 1:
                raise UsageError("run takes one domain and one approach; use reproduce for more")
            return _run_cells(args, domain, approach, None)
        if args.command == "reproduce":
            domains = _names(args.domains, DOMAIN_NAMES, "domain")
            approaches = _approaches(args.approaches, args.robots)
            traj = (
                set(_names(args.trajectory_domains, DOMAIN_NAMES, "domain"))
                if args.trajectory_domains
                else set()
            )
            return _run_cells(args, domains, approaches, traj)
        if args.command == "sweep":
            from coordlearn.experiment import sweep
            from coordlearn.experiment.manifest import FOLDER_FILES
            from coordlearn.experiment.output import claim

            # one path, checked, locked (one sweep writes a folder at a time) and writable
            with claim(args.out, FOLDER_FILES) as target:
                args.out = str(target)
                return sweep.main(args)
        if args.command == "identify":
            from coordlearn.experiment.identify import STUDY_FILES
            from coordlearn.experiment.identify import main as identify_main
            from coordlearn.experiment.output import claim

            check_counts(args)
            window = Parameters().averaged_episodes  # the study averages the paper's window
            if args.stage != "pool" and args.episodes <= window:
                raise UsageError(
                    f"--episodes must be above {window} (the averaged last episodes of the "
                    f"paper's protocol, which the study keeps), got {args.episodes}"
                )
            with claim(args.out, STUDY_FILES) as target:  # one study writes a folder at a time
                args.out = str(target)
                return identify_main(args)
    except UsageError as exc:
        print(f"coordlearn: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, KeyError, MapError, OSError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"coordlearn: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        where = f"; {writes} is as it was" if writes else ""
        print(f"coordlearn: interrupted{where}", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
