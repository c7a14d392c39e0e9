"""Carry a sweep's stored runs across a code change that leaves their numbers as they were.

A sweep's folder names the code of all its runs in ``code_version.csv`` (a hash of every
module that determines a run's numbers, :func:`~coordlearn.experiment.run_keys.code_version`),
so any edit of those modules makes the stored runs stale, even one that adds a new open point
whose default is the old behaviour (a new field, a new map change), and ``coordlearn sweep``
refuses the folder.  Running the whole study again costs hours; this module instead *proves*
for a sample of cells that the new code gives the stored numbers, and then names the new
version:

1. every stored cell must be one of the grid's, or nothing is changed;
2. ``check`` cells per approach, drawn at random (seeded) from the stored ones, run again
   under the current code, and their rows of ``runs.csv.gz`` (and of ``degrees.csv.gz``, for
   IDL and CL) must be the stored bytes, or nothing is changed;
3. ``code_version.csv`` names the new version (one small file: the run keys do not hash the
   code, so no stored row changes).

A code change known to change some cells' numbers (a mended bug) names them with ``--rerun
APPROACH:FIELD=VALUE[,...]`` (repeatable): those cells are dropped from the store instead of
checked and carried, and the next ``coordlearn sweep`` runs them again.

A folder of the older layout (plain ``runs.csv`` and ``degrees.csv``, whose run keys hashed
the code version too) is converted on the way: after the same checks its rows are written to
``runs.csv.gz`` and ``degrees.csv.gz`` under today's keys, ``summary.csv``'s ``run_key``
column follows, and the plain files are removed (each file atomically; a second call
finishes an interrupted one).

The folder is checked first: every file against its manifest (a folder of an older
coordlearn has none: its rows are still checked as they are read), so that damaged runs are
refused, never carried; and every change is written in one atomic step with the new
manifest (:func:`~coordlearn.experiment.manifest.commit`).

After it, ``coordlearn sweep GRID --out DIR`` finds every carried cell stored, runs only what
is new and writes ``readings.csv`` and ``summary.csv`` as usual.

Usage::

    python -m coordlearn.experiment.carry data/sweep/screen-literal.toml \\
        --out data/sweep/screen-literal

(the stored runs' version from the folder's ``code_version.csv``; ``--from VERSION`` names
another).
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.grid_readings import Grid
from coordlearn.experiment.manifest import (
    FOLDER_FILES,
    MANIFEST_FILE,
    clean_swaps,
    commit,
    verify,
)
from coordlearn.experiment.output import OutputError, claim
from coordlearn.experiment.readings import LITERAL, resolve
from coordlearn.experiment.reporting import csv_bytes, csv_text, write_csv_atomic
from coordlearn.experiment.run_keys import (
    CODE_VERSION_FILE,
    code_version,
    legacy_run_key,
    run_key,
    stored_code_version,
)
from coordlearn.experiment.run_rows import (
    DEGREE_COLUMNS,
    DEGREES_FILE,
    LEGACY_FILES,
    RUNS_FILE,
    degree_rows,
    read_degrees,
    read_runs,
    read_summary,
    run_rows,
)
from coordlearn.experiment.run_store import code_version_bytes, has_degrees
from coordlearn.experiment.task import RunSummary, execute, make_tasks
from coordlearn.learners import get_spec

#: Cells per approach run again by default before any key is renamed.
CHECK_CELLS = 2
#: The seed of the draw of the cells that are run again.
CHECK_SEED = 0


class CarryError(ValueError):
    """A folder or version that cannot be carried; one line naming the problem."""


@dataclass(frozen=True)
class CarryResult:
    """What :func:`carry` did: the stored runs' version, the cells carried, the cells already
    at the current version, the cells run again (as ``reading id, domain, approach``), the
    files written, whether the folder was converted from the older layout, and the cells
    dropped for the sweep to run again (``--rerun``)."""

    old: str
    carried: int
    already: int
    checked: tuple[str, ...]
    paths: tuple[Path, ...]
    converted: bool = False
    dropped: int = 0


def key_map(grid: Grid, old: str | None = None) -> dict[str, tuple[str, int, str, str]]:
    """Every cell's stored key -> (its key now, and the first reading index, domain and
    approach of that cell in the grid); the stored key is today's, or with ``old`` the key
    of the older layout under that code version."""
    readings = grid.readings()
    params = grid.params
    out: dict[str, tuple[str, int, str, str]] = {}
    for ri, reading in enumerate(readings):
        for d in grid.domains:
            for a in grid.approaches:
                now = run_key(reading, d, a, params, grid.seed)
                before = (
                    now if old is None else legacy_run_key(reading, d, a, params, grid.seed, old)
                )
                if before not in out:
                    out[before] = (now, ri, d, a)
    return out


def _same_text(
    frame: pd.DataFrame,
    stored: pd.DataFrame,
    columns: Sequence[str],
    read: Callable[[Path], pd.DataFrame],
) -> bool:
    # both through the file format (written, then read back by the store's own reader): the
    # fresh rows are rounded exactly as a flush rounds them
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rows.csv"
        write_csv_atomic(frame, path)
        fresh = read(path)
    mine = stored.reset_index(drop=True)[list(columns)]
    return csv_text(fresh[list(columns)]) == csv_text(mine)


@dataclass(frozen=True)
class Rerun:
    """Cells that a code change is known to change (a mended bug): those of ``approach``
    whose reading has every value of ``values`` (open point -> value).  They are dropped
    from the store instead of carried, and the sweep runs them again."""

    approach: str
    values: tuple[tuple[str, Any], ...]

    @classmethod
    def parse(cls, text: str) -> Rerun:
        """``APPROACH:FIELD=VALUE[,FIELD=VALUE...]``, e.g. ``JSAL:jsal_arrived=fixed``."""
        approach, sep, rest = text.partition(":")
        pairs = [part.partition("=") for part in rest.split(",") if part.strip()]
        if not sep or not approach.strip() or not pairs or any(not eq for _, eq, _ in pairs):
            raise CarryError(f"--rerun takes APPROACH:FIELD=VALUE[,FIELD=VALUE...], got {text!r}")
        try:
            name = get_spec(approach.strip()).name
            values = []
            for key, _, value in pairs:
                op = resolve(key.strip())
                probe = LITERAL.replace(**{f"{op.group}.{op.name}": value.strip()})
                values.append((f"{op.group}.{op.name}", probe.fields()[f"{op.group}.{op.name}"]))
        except (KeyError, ValueError) as exc:
            raise CarryError(f"--rerun {text!r}: {exc.args[0] if exc.args else exc}") from None
        return cls(name, tuple(values))

    def matches(self, fields: dict[str, Any], approach: str) -> bool:
        """Whether the cell of ``approach`` under a reading with ``fields`` (its
        :meth:`Reading.fields`) is one of these."""
        return approach == self.approach and all(fields[k] == v for k, v in self.values)


def carry(
    grid: Grid,
    out: str | Path,
    old: str | None = None,
    check: int = CHECK_CELLS,
    rerun: Sequence[Rerun] = (),
) -> CarryResult:
    """Carry the runs stored in ``out`` from code version ``old`` (by default the one its
    ``code_version.csv`` names) to the current one, after running ``check`` cells per
    approach again (see the module's docstring); a folder of the older layout is converted.
    The cells that a :class:`Rerun` names are dropped instead (with ``summary.csv``, which
    no longer describes the store), for the sweep to run them again.

    Raises:
        CarryError: a stored cell that is not the grid's, a re-run cell whose numbers
            differ, or a folder without runs; nothing is changed then.
    """
    folder = Path(out)
    legacy = (folder / LEGACY_FILES[0]).is_file()
    runs_path = folder / (LEGACY_FILES[0] if legacy else RUNS_FILE)
    degrees_path = folder / (LEGACY_FILES[1] if legacy else DEGREES_FILE)
    if not runs_path.is_file():
        raise CarryError(f"{folder}: no {RUNS_FILE} (or {LEGACY_FILES[0]}) to carry")
    if (folder / MANIFEST_FILE).exists():  # (an older coordlearn's folder has none)
        verify(
            folder,
            f"python -m coordlearn.experiment.manifest repair {folder}, then coordlearn sweep "
            f"{grid.path} --out {folder} (the cells that went with it run again)",
        )
    if old is None:
        old = stored_code_version(folder)
        if old is None:
            raise CarryError(
                f"{folder} has no {CODE_VERSION_FILE}: name the stored runs' version (--from)"
            )
    if not re.fullmatch(r"[0-9a-f]{16}", old):
        raise CarryError(f"--from must be a code version of 16 hex digits, got {old!r}")
    now = code_version()
    runs = read_runs(runs_path)
    stored = list(dict.fromkeys(runs["run_key"]))
    if old == now and not legacy:  # the runs are the current code's already: nothing to do
        return CarryResult(old, 0, len(stored), (), ())
    mapping = key_map(grid, old if legacy else None)
    strangers = [k for k in stored if k not in mapping]
    if strangers:
        raise CarryError(
            f"{runs_path}: {len(strangers)} stored cell(s) (e.g. {strangers[0]}) are not this "
            f"grid's under code version {old}; nothing changed"
        )
    degrees = read_degrees(degrees_path) if degrees_path.exists() else None
    fields = [r.fields() for r in grid.readings()] if rerun else []  # once per reading
    dropped = {
        k for k in stored if any(r.matches(fields[mapping[k][1]], mapping[k][3]) for r in rerun)
    }
    if dropped:
        runs = runs[~runs["run_key"].isin(dropped)].reset_index(drop=True)
        if degrees is not None:
            degrees = degrees[~degrees["run_key"].isin(dropped)].reset_index(drop=True)
        stored = [k for k in stored if k not in dropped]
    checked = [] if old == now else _check(grid, runs, degrees, mapping, check)
    # every change in one atomic step, with the new manifest
    changes: dict[str, bytes | None] = {}
    if dropped or legacy:  # the store without the dropped cells (their runs go again) ...
        rename = {k: mapping[k][0] for k in stored} if legacy else {}
        if degrees is not None:  # ... under today's keys, compressed, for the older layout
            changes[DEGREES_FILE] = csv_bytes(
                degrees.assign(run_key=degrees["run_key"].replace(rename)), DEGREES_FILE
            )
        changes[RUNS_FILE] = csv_bytes(
            runs.assign(run_key=runs["run_key"].replace(rename)), RUNS_FILE
        )
    if legacy:
        if (folder / "summary.csv").exists():
            summary = read_summary(folder)
            if "run_key" in summary.columns:
                summary["run_key"] = summary["run_key"].replace(rename)
                changes["summary.csv"] = csv_bytes(summary, "summary.csv")
        for name in LEGACY_FILES:  # then the plain files go
            if (folder / name).exists():
                changes[name] = None
    if dropped and (folder / "summary.csv").exists():
        changes["summary.csv"] = None  # the sweep writes it again
    changes[CODE_VERSION_FILE] = code_version_bytes(now)  # the version of every stored run now
    try:
        commit(folder, changes)
    except OutputError as exc:
        raise CarryError(str(exc)) from None
    paths = [folder / name for name, data in changes.items() if data is not None]
    paths.append(folder / MANIFEST_FILE)
    return CarryResult(old, len(stored), 0, tuple(checked), tuple(paths), legacy, len(dropped))


def _check(
    grid: Grid,
    runs: pd.DataFrame,
    degrees: pd.DataFrame | None,
    mapping: dict[str, tuple[str, int, str, str]],
    check: int,
) -> list[str]:
    """Run ``check`` of the stored cells per approach again; CarryError if one differs."""
    readings = grid.readings()
    rng = np.random.default_rng(CHECK_SEED)
    stored = set(runs["run_key"])
    out = []
    for approach in grid.approaches:
        mine = sorted(k for k in stored if mapping[k][3] == approach)
        if not mine:
            continue
        picked = rng.choice(len(mine), size=min(check, len(mine)), replace=False)
        for key in (mine[int(i)] for i in sorted(picked)):
            new, ri, d, a = mapping[key]
            rows = runs[runs["run_key"] == key]
            rid = str(rows["reading_id"].iloc[0])
            tasks = make_tasks([d], [a], readings[ri], grid.params, grid.seed, 0, grid.episodes)
            results: list[RunSummary] = [execute(t) for t in tasks]
            label = f"{rid} {d} {a}"
            fresh = run_rows(new, rid, results)
            if not _same_text(fresh, rows.assign(run_key=new), fresh.columns, read_runs):
                raise CarryError(
                    f"{label}: the current code gives other numbers than the stored runs; "
                    "they cannot be carried (run the sweep again); nothing changed"
                )
            if has_degrees(a) and degrees is not None:
                theirs = degrees[degrees["run_key"] == key].assign(run_key=new)
                if not _same_text(degree_rows(new, results), theirs, DEGREE_COLUMNS, read_degrees):
                    raise CarryError(
                        f"{label}: the current code gives other independent degrees than "
                        "the stored ones; nothing changed"
                    )
            out.append(label)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m coordlearn.experiment.carry",
        description="carry a sweep's stored runs to the current code version, after "
        "checking that re-run cells give the stored numbers",
    )
    ap.add_argument("grid", help="the sweep's grid file (TOML)")
    ap.add_argument("--out", required=True, help="the sweep's output folder")
    ap.add_argument(
        "--from",
        dest="old",
        default=None,
        help=f"the stored runs' code version (default: the one in DIR/{CODE_VERSION_FILE})",
    )
    ap.add_argument(
        "--check",
        type=int,
        default=CHECK_CELLS,
        help=f"cells per approach run again first (default {CHECK_CELLS})",
    )
    ap.add_argument(
        "--rerun",
        action="append",
        default=[],
        metavar="APPROACH:FIELD=VALUE[,...]",
        help="cells that the code change is known to change (a mended bug): dropped instead "
        "of carried, for the sweep to run again (repeatable)",
    )
    args = ap.parse_args(argv)
    try:
        if args.check < 1:
            raise CarryError(f"--check must be at least 1, got {args.check}")
        rerun = [Rerun.parse(text) for text in args.rerun]
        grid = load_grid(args.grid)
        with claim(args.out, FOLDER_FILES) as out:  # the one path, checked and locked
            clean_swaps(out)
            result = carry(grid, out, args.old, args.check, rerun)
    except (CarryError, SweepError, OutputError) as exc:
        print(f"coordlearn: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, KeyError, OSError) as exc:  # anything else: one line, never a traceback
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"coordlearn: error: {args.out}: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"coordlearn: interrupted; each file in {args.out} is whole, and the same "
            "command finishes the carry",
            file=sys.stderr,
        )
        return 130
    for label in result.checked:
        print(f"checked {label}: the stored numbers", file=sys.stderr)
    for path in result.paths:
        print(f"wrote {path}", file=sys.stderr)
    layout = " and converted to runs.csv.gz" if result.converted else ""
    dropped = (
        f"; {result.dropped} dropped for the sweep to run again "
        f"(coordlearn sweep {args.grid} --out {args.out})"
        if result.dropped
        else ""
    )
    print(
        f"{result.carried} cell(s) carried from {result.old} to {code_version()}{layout}, "
        f"{result.already} already there; {len(result.checked)} run again and identical{dropped}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
