"""The experiments of the chapter "More than two robots, and what the paper left open".

Three parts, each a result folder of its own (``summary.csv``, ``runs.csv``, ``curves.csv``,
written as one set), all under the reading, protocol and seed of ``data/future-work.toml``
(the literal reading with the first identification's rules, spelled out, so that the
results do not move when the ``identified`` reading is redefined):

* ``teams`` (``data/results/future-teams``): n = 2, 3, 4 robots on HG, TTG, TR, ISR, CIT and
  CMU (the standard placements, an invented rule), IL, JSAL, IDL-pairwise and IDL-pooled.
  JSAL runs where its run takes at most :data:`JSAL_BUDGET` bytes by the registry's memory
  hint; the other JSAL cells are rows with their table sizes and ``status`` saying why
  they did not run;
* ``delayed`` (``data/results/future-delayed``): the two-robot IDL on the nine maps with the
  delayed update of xi, K = 1 (the paper's rule), 10 and 100 episodes (an invented rule);
* ``cq`` (``data/results/future-cq``): CQ-learning (a reference, not one of the paper's
  approaches) beside the paper's IL, CL1, CL2, IDL and JSAL on the nine maps.

The ``delayed`` and ``cq`` folders also hold ``independent_degrees.csv`` (the mean final xi
per robot and cell over the runs, for IDL, CL and CQ), ``teams`` too (every robot's).

Usage::

    python -m coordlearn.experiment.future_work all --jobs 2      # the chapter's results
    python -m coordlearn.experiment.future_work teams --runs 3 --episodes 500 --out-root /tmp/x

Every run's seed comes from the master seed as in ``coordlearn reproduce``, so a cell's
numbers depend on nothing else (not on ``--jobs``), and the two-robot cells are those that
``coordlearn run`` gives under the same reading.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import pandas as pd
from tqdm import tqdm

from coordlearn.env.domains import DOMAIN_NAMES
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.executors import run_tasks
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.manifest import MANIFEST_FILE, entry, manifest_bytes
from coordlearn.experiment.metrics import summarise_frame
from coordlearn.experiment.output import ResultFolder
from coordlearn.experiment.readings import Reading
from coordlearn.experiment.reporting import csv_text
from coordlearn.experiment.run_rows import run_row
from coordlearn.experiment.task import RunSummary, Task, make_tasks
from coordlearn.experiment.teams import fits, gib, team_reading
from coordlearn.learners.team import team_spec
from coordlearn.params import Parameters
from coordlearn.paths import data_dir

PARTS = ("teams", "delayed", "cq")
TEAM_MAPS = ("HG", "TTG", "TR", "ISR", "CIT", "CMU")
TEAM_APPROACHES = ("IL", "JSAL", "IDL-PAIRWISE", "IDL-POOLED")
ROBOTS = (2, 3, 4)
#: K of the delayed update of xi (1 is the paper's immediate rule).
WINDOWS = (1, 10, 100)
#: CQ-learning beside the paper's five approaches (so that Section V's claims can be judged
#: on the same runs, with IDL's delayed update in place of IDL).
CQ_APPROACHES = ("IL", "CL1", "CL2", "IDL", "JSAL", "CQ")
#: The most bytes one JSAL run may take (the registry's memory hint): 1 GiB.
JSAL_BUDGET = float(2**30)
#: Learning curves: episodes per point.
CURVE_BIN = 50
#: The extra per-run figures that the summaries average.
EXTRAS = ("joint_states", "coordinated_fraction", "arrived_fraction")


def grid_path() -> Path:
    """The chapter's grid file: the reading, the protocol and the seed."""
    return data_dir() / "future-work.toml"


def folder(part: str, root: Path | None = None) -> Path:
    """Where a part's result folder is (``data/results/future-<part>``)."""
    return (root or data_dir() / "results") / f"future-{part}"


@dataclass(frozen=True)
class Cell:
    """One (labels, reading, domain, approach) of a part; ``status`` is ``ran`` or why not."""

    labels: dict[str, Any]
    reading: Reading
    domain: str
    approach: str
    status: str = "ran"


@dataclass
class Part:
    name: str
    cells: list[Cell]
    params: Parameters
    seed: int
    runs: list[RunSummary] = field(default_factory=list)


def base_reading(path: Path) -> tuple[Reading, Parameters, int]:
    """The reading, protocol and seed of the chapter's grid file."""
    grid = load_grid(path)
    return grid.base_reading.replace(name="future-work"), grid.params, grid.seed


def part_cells(part: str, base: Reading) -> list[Cell]:
    """The cells of ``part`` (the module docstring)."""
    out: list[Cell] = []
    if part == "teams":
        for n in ROBOTS:
            reading = team_reading(base, n)
            for d in TEAM_MAPS:
                for a in TEAM_APPROACHES:
                    status = "ran"
                    if a == "JSAL" and not fits(d, a, n, JSAL_BUDGET):
                        need = team_spec(a).team_memory(reading.domain(d).n_cells, n)  # type: ignore[misc]
                        status = f"not run: {gib(need)} per run, above {gib(JSAL_BUDGET)}"
                    out.append(Cell({"robots": n}, reading, d, a, status))
    elif part == "delayed":
        for k in WINDOWS:
            delayed = base.replace(name=f"future-work,K={k}", **{"idl.xi_window": k})
            out.extend(Cell({"xi_window": k}, delayed, d, "IDL") for d in DOMAIN_NAMES)
    elif part == "cq":
        out.extend(Cell({}, base, d, a) for d in DOMAIN_NAMES for a in CQ_APPROACHES)
    else:
        raise ValueError(f"unknown part {part!r}; choose from {', '.join(PARTS)}")
    return out


def run_part(part: Part, jobs: int, progress: bool = True) -> float:
    """Run every cell that runs; returns the wall time in seconds."""
    tasks: list[Task] = []
    for cell in part.cells:
        if cell.status == "ran":
            tasks += make_tasks(
                [cell.domain],
                [cell.approach],
                cell.reading,
                part.params,
                part.seed,
                samples=0,
                curve_bin=CURVE_BIN,
            )
    start = time.perf_counter()
    with tqdm(
        total=len(tasks), unit="run", file=sys.stderr, disable=not progress, desc=part.name
    ) as bar:

        def tick(r: RunSummary) -> None:
            bar.set_postfix_str(f"{r.domain} {r.approach}", refresh=False)
            bar.update()

        part.runs = run_tasks(tasks, jobs, tick, isolate=jobs > 1)
    return time.perf_counter() - start


def _label_cols(cells: Sequence[Cell]) -> list[str]:
    return list(dict.fromkeys(k for c in cells for k in c.labels))


def frames(part: Part) -> dict[str, pd.DataFrame]:
    """The result files of a part that has run (the module docstring)."""
    labels = _label_cols(part.cells)
    ran = [c for c in part.cells if c.status == "ran"]
    per_cell = part.params.runs
    rows, curves, summary = [], [], []
    for k, cell in enumerate(ran):
        runs = part.runs[k * per_cell : (k + 1) * per_cell]
        assert all((r.domain, r.approach) == (cell.domain, cell.approach) for r in runs)
        rows += [{**cell.labels, **run_row(r)} for r in runs]
        episode = np.arange(1, len(runs[0].curve_reward) + 1) * CURVE_BIN
        curves.append(
            pd.DataFrame(
                {
                    **{c: cell.labels[c] for c in labels},
                    "domain": cell.domain,
                    "approach": cell.approach,
                    "episode": episode,
                    "reward": np.mean([r.curve_reward for r in runs], axis=0),
                    "collision_fraction": np.mean([r.curve_collision for r in runs], axis=0),
                }
            )
        )
    runs_frame = pd.DataFrame(rows)
    for cell in part.cells:
        head = {**cell.labels, "domain": cell.domain, "approach": cell.approach}
        if cell.status != "ran":
            spec = team_spec(cell.approach)
            n = int(cell.labels["robots"])
            states = float(cell.reading.domain(cell.domain).n_cells) ** n
            summary.append(
                {**head, "states": states, "actions": 4.0**n, "q_values": states * 4.0**n}
                | {"status": cell.status, "approach_class": spec.name}
            )
            continue
        mine = runs_frame
        for key, value in head.items():
            mine = mine[mine[key] == value]
        row = (
            summarise_frame(
                mine[
                    [
                        "domain",
                        "approach",
                        "states",
                        "q_values",
                        "reward",
                        "collision_fraction",
                        "steps",
                    ]
                ]
            )
            .iloc[0]
            .to_dict()
        )
        for extra in EXTRAS:
            if extra in mine:
                row[extra] = float(np.nanmean(mine[extra])) if mine[extra].notna().any() else None
        summary.append({**head, **row, "status": "ran"})
    return {
        "summary.csv": pd.DataFrame(summary),
        "runs.csv": runs_frame,
        "curves.csv": pd.concat(curves, ignore_index=True) if curves else pd.DataFrame(),
        "independent_degrees.csv": degrees_frame(part),
    }


def degrees_frame(part: Part) -> pd.DataFrame:
    """Per cell of the part with independent degrees: the mean final xi of every robot and
    map cell over the runs (the layout of ``reporting.independent_degrees_frame``)."""
    labels = _label_cols(part.cells)
    ran = [c for c in part.cells if c.status == "ran"]
    per_cell = part.params.runs
    frames = []
    for k, cell in enumerate(ran):
        xs = [r.independent_degree for r in part.runs[k * per_cell : (k + 1) * per_cell]]
        if any(x is None for x in xs):  # an approach without independent degrees
            continue
        xi = np.mean([np.asarray(x) for x in xs if x is not None], axis=0)
        dom = cell.reading.domain(cell.domain)
        for robot in range(xi.shape[0]):
            frames.append(
                pd.DataFrame(
                    {
                        **{c: cell.labels[c] for c in labels},
                        "domain": cell.domain,
                        "approach": cell.approach,
                        "robot": robot + 1,
                        "cell": np.arange(dom.n_cells),
                        "row": dom.coords[:, 0],
                        "col": dom.coords[:, 1],
                        "independent_degree": xi[robot],
                    }
                )
            )
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def rebuild_command(part: str) -> str:
    """The command that writes a part's folder again (named when a file does not match its
    manifest)."""
    return f"python -m coordlearn.experiment.future_work {part} --jobs 2"


def write_part(part: Part, target: Path) -> list[Path]:
    """Write a part's files and their manifest (SHA-256 and rows of each) as one set (a
    :class:`ResultFolder`)."""
    out = frames(part)
    with ResultFolder(target) as held:
        paths = [held.write_text(name, csv_text(frame)) for name, frame in out.items()]
        entries = {name: entry(name, held.path(name).read_bytes()) for name in out}
        paths.append(held.write_text(MANIFEST_FILE, manifest_bytes(entries).decode("ascii")))
        held.commit()
    return paths


class _Usage(Exception):
    """A bad command line: one line on stderr and exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one clear line, not the usage block
        raise _Usage(message)


def _protocol(args: argparse.Namespace) -> tuple[Reading, Parameters, int]:
    """The grid file's reading, protocol and seed with the flags' changes, checked (the
    window and the episodes' other bounds by :class:`~coordlearn.params.Parameters`)."""
    for flag, value, low in (("--jobs", args.jobs, 1), ("--runs", args.runs, 2)):
        if value is not None and value < low:
            raise _Usage(f"{flag} must be at least {low}, got {value}")
    base, params, seed = base_reading(args.grid or grid_path())
    changes = {
        k: v
        for k, v in (
            ("runs", args.runs),
            ("episodes", args.episodes),
            ("averaged_episodes", args.window),
        )
        if v is not None
    }
    params = params.replace(**changes)
    if params.episodes < CURVE_BIN or params.episodes % CURVE_BIN:
        raise _Usage(
            f"--episodes must be a positive multiple of {CURVE_BIN}, got {params.episodes}"
        )
    return base, params, seed


def main(argv: Sequence[str] | None = None) -> int:
    ap = _Parser(
        prog="python -m coordlearn.experiment.future_work", description=__doc__.split("\n")[0]
    )
    ap.add_argument("part", choices=(*PARTS, "all"))
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--runs", type=int, help="runs per cell (default: the grid file's)")
    ap.add_argument("--episodes", type=int, help="episodes per run (default: the grid file's)")
    ap.add_argument("--window", type=int, help="last episodes averaged (default: the grid's)")
    ap.add_argument("--grid", type=Path, default=None, help="default data/future-work.toml")
    ap.add_argument("--out-root", type=Path, default=None, help="default data/results")
    try:
        args = ap.parse_args(argv)
        base, params, seed = _protocol(args)
    except (_Usage, SweepError, ValueError) as exc:
        print(f"future_work: error: {exc}", file=sys.stderr)
        return 2
    for name in PARTS if args.part == "all" else (args.part,):
        part = Part(name, part_cells(name, base), params, seed)
        target = folder(name, args.out_root)
        print(
            f"future_work {name}: {len(part.cells)} cells x {params.runs} runs x "
            f"{params.episodes} episodes, {args.jobs} job(s); writing to {target}",
            file=sys.stderr,
        )
        seconds = run_part(part, args.jobs)
        for path in write_part(part, target):
            print(f"wrote {path}", file=sys.stderr)
        print(f"future_work {name}: {seconds:.0f} s of wall time", file=sys.stderr)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
