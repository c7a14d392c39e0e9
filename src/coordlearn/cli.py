"""The ``coordlearn`` command line tool.

    coordlearn show HG
    coordlearn run --domain HG --approach IDL [--runs 25] [--episodes 10000] [--seed 0]
                   [--jobs N] --out DIR
    coordlearn reproduce [--domains ...] [--approaches ...] [--reading identified]
                         [--jobs N] --out DIR
    coordlearn identify [--jobs N] [--out data/identification]

Bad input ends with one line on stderr (``coordlearn: error: ...``) and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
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
    if not values:
        return list(known)
    out = []
    for v in values:
        for name in v.split(","):
            key = name.strip().upper()
            if key not in known:
                raise UsageError(f"unknown {kind} {name.strip()!r}; choose from {', '.join(known)}")
            out.append(key)
    return out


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
        choices=sorted(READINGS),
        help="which reading of the open semantics (default identified)",
    )
    p.add_argument(
        "--curve-bin",
        type=int,
        default=10,
        help="episodes per point of the learning curves (default 10)",
    )
    p.add_argument("--out", required=True, help="output folder")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="coordlearn", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    show = sub.add_parser("show", help="print a domain's map, size, robot cells and provenance")
    show.add_argument("domain")
    show.add_argument("--reading", default="identified", choices=sorted(READINGS))

    run = sub.add_parser("run", help="run one domain and approach at the paper's protocol")
    run.add_argument("--domain", required=True)
    run.add_argument("--approach", required=True)
    _add_protocol(run)

    rep = sub.add_parser("reproduce", help="run every domain x approach cell (Tables II and III)")
    rep.add_argument("--domains", nargs="*", help=f"default: all of {' '.join(DOMAIN_NAMES)}")
    rep.add_argument(
        "--approaches", nargs="*", help=f"default: all of {' '.join(approach_names())}"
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
    ident.add_argument("--stage", choices=("all", "grid", "cells"), default="all")
    ident.add_argument("--out", default="data/identification")
    return parser


def _run_cells(
    args: argparse.Namespace,
    domains: list[str],
    approaches: list[str],
    trajectory_domains: set[str] | None,
) -> int:
    from coordlearn.experiment.protocol import ExperimentResult, make_tasks, run_tasks, summarise
    from coordlearn.experiment.readings import get_reading
    from coordlearn.experiment.reporting import check_writable, write_results

    if args.jobs < 1:
        raise UsageError(f"--jobs must be at least 1, got {args.jobs}")
    params = _params(args)
    if args.curve_bin < 1 or params.episodes % args.curve_bin:
        raise UsageError(
            f"--curve-bin must divide --episodes ({params.episodes}), got {args.curve_bin}"
        )
    out = check_writable(args.out)
    reading = get_reading(args.reading)
    tasks = make_tasks(domains, approaches, reading, params, args.seed, curve_bin=args.curve_bin)
    print(
        f"coordlearn: {len(domains)} domain(s) x {len(approaches)} approach(es) x "
        f"{params.runs} runs x {params.episodes} episodes, {reading.name} reading, "
        f"{args.jobs} job(s); writing to {out}",
        file=sys.stderr,
    )
    with tqdm(total=len(tasks), unit="run", file=sys.stderr, dynamic_ncols=True) as bar:

        def tick(r):
            bar.set_postfix_str(f"{r.domain} {r.approach}", refresh=False)
            bar.update()

        runs = run_tasks(tasks, args.jobs, tick)
    result = ExperimentResult(runs, summarise(runs), reading, params, args.curve_bin)
    paths = write_results(result, out, trajectory_domains)
    for p in paths:
        print(f"wrote {p}", file=sys.stderr)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command == "show":
            from coordlearn.experiment.readings import get_reading

            name = _names([args.domain], DOMAIN_NAMES, "domain")[0]
            print(get_reading(args.reading).domain(name).describe())
            return 0
        if args.command == "run":
            domain = _names([args.domain], DOMAIN_NAMES, "domain")
            approach = _names([args.approach], approach_names(), "approach")
            return _run_cells(args, domain, approach, None)
        if args.command == "reproduce":
            domains = _names(args.domains, DOMAIN_NAMES, "domain")
            approaches = _names(args.approaches, approach_names(), "approach")
            traj = (
                set(_names(args.trajectory_domains, DOMAIN_NAMES, "domain"))
                if args.trajectory_domains
                else set()
            )
            return _run_cells(args, domains, approaches, traj)
        if args.command == "identify":
            from coordlearn.experiment.identify import main as identify_main

            return identify_main(args)
    except UsageError as exc:
        print(f"coordlearn: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, KeyError, MapError, OSError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"coordlearn: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("coordlearn: interrupted; no result file was written", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
