"""The run store of a sweep's folder: ``runs.csv.gz`` (one row per run, by run key),
``degrees.csv.gz`` (IDL's and CL's independent degrees per cell) and ``code_version.csv``
(the code of every stored run), read, checked and written.

Rows are kept in the grid's order and every file is written atomically (gzip with a fixed
header: the same rows give the same bytes), so a folder is the same bytes whether its sweep
ran in one go or was resumed.  A folder whose runs another code version computed is refused
until :mod:`coordlearn.experiment.carry` has checked and carried them; so is a folder of the
older layout (plain ``runs.csv`` whose keys hashed the code), which ``carry`` converts.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coordlearn.experiment.protocol import RunSummary
from coordlearn.experiment.reporting import run_row, write_csv_atomic
from coordlearn.experiment.run_keys import (
    CODE_VERSION_FILE,
    SweepError,
    code_version,
    stored_code_version,
    write_code_version,
)
from coordlearn.learners import get_spec

#: The columns of ``runs.csv``: one row per run; ``run_key`` names the runs of one cell (all
#: the runs of a key are stored together), ``reading_id`` the first reading that needed them.
RUN_COLUMNS = (
    "run_key",
    "reading_id",
    "domain",
    "approach",
    "run",
    "seed",
    "reward",
    "collision_fraction",
    "steps_max",
    "steps_mean",
    "arrived_fraction",
    "states",
    "actions",
    "q_values",
)
_TEXT_COLUMNS = ("run_key", "reading_id", "domain", "approach")
_INT_COLUMNS = ("run", "seed")

#: The files of a sweep's run store (compressed: a large screen stores 100,000 runs).
RUNS_FILE = "runs.csv.gz"
DEGREES_FILE = "degrees.csv.gz"
#: The plain files of the older layout, whose run keys hashed the code version too.
LEGACY_FILES = ("runs.csv", "degrees.csv")


def check_store(folder: Path, grid: str = "GRID") -> bool:
    """Whether ``folder`` holds stored runs that the current code may use (True) or none
    (False); SweepError when it holds runs of another code version or of the older layout,
    naming the command that carries them."""
    carry = f"python -m coordlearn.experiment.carry {grid} --out {folder}"
    legacy = [name for name in LEGACY_FILES if (folder / name).exists()]
    if legacy:
        raise SweepError(
            f"{folder} stores its runs in the older layout ({legacy[0]}); convert them first: "
            f"{carry}"
        )
    if not (folder / RUNS_FILE).exists():
        return False
    version = stored_code_version(folder)
    if version is None:
        raise SweepError(
            f"{folder / RUNS_FILE}: no {CODE_VERSION_FILE} beside it names the code of its "
            "runs; choose another --out folder"
        )
    if version != code_version():
        raise SweepError(
            f"{folder}: its runs were computed by code version {version}, the package is "
            f"{code_version()}; carry them first ({carry}) or choose another --out folder"
        )
    return True


def current_store(folder: Path) -> bool:
    """Whether ``folder`` holds runs of the current code (a folder to reuse cells from)."""
    try:
        return check_store(folder)
    except SweepError:
        return False


class RunStore:
    """``runs.csv.gz``: the stored runs, what is complete, and atomic rewrites in grid order.

    The folder's ``code_version.csv`` is written before the first runs, so that every
    stored run is named by the code that computed it."""

    def __init__(self, folder: Path, order: Sequence[str], runs: int) -> None:
        self.folder = folder
        self.path = folder / RUNS_FILE
        self.rank = {key: i for i, key in enumerate(order)}
        self.frame = read_runs(self.path)
        # A key whose rows do not make a whole cell (a hand-edited file) is run again.
        counts = self.frame.groupby("run_key", sort=False)["run"].nunique()
        mine = [k for k in counts.index if k in self.rank]
        broken = {k for k in mine if counts[k] != runs}
        if broken:
            self.frame = self.frame[~self.frame["run_key"].isin(broken)]
        self.complete = {k for k in mine if k not in broken}
        self.new: list[pd.DataFrame] = []
        self.dirty = bool(broken)

    def add(self, rows: pd.DataFrame) -> None:
        self.new.append(rows)
        self.complete.add(str(rows["run_key"].iloc[0]))
        self.dirty = True

    def drop(self, keys: Iterator[str] | Sequence[str]) -> None:
        """Forget stored cells that must run again (their degrees were not kept)."""
        gone = set(keys)
        self.frame = self.frame[~self.frame["run_key"].isin(gone)]
        self.complete -= gone
        self.dirty = True

    def flush(self) -> None:
        """Write every stored row, the grid's cells first in the grid's order, then runs of
        other grids in their stored order; nothing if nothing changed."""
        if not self.dirty:
            return
        frame = pd.concat([self.frame, *self.new], ignore_index=True)
        first = {k: i for i, k in enumerate(dict.fromkeys(frame["run_key"]))}
        rank = frame["run_key"].map(lambda k: self.rank.get(k, len(self.rank) + first[k]))
        frame = frame.assign(_rank=rank).sort_values(["_rank", "run"], kind="mergesort")
        self.frame = frame.drop(columns="_rank").reset_index(drop=True)
        self.new = []
        if stored_code_version(self.folder) is None:
            write_code_version(self.folder)
        write_csv_atomic(self.frame, self.path)
        self.dirty = False


#: The columns of ``degrees.csv``: per run key of an approach with options of its own (IDL,
#: CL), its mean independent degree per robot and cell over the runs (Fig. 7; for CL, 1 - the
#: share of runs in which the cell was coordinated).  An approach that reports none stores
#: one row with ``robot`` 0, so that its key still counts as complete.
DEGREE_COLUMNS = ("run_key", "robot", "cell", "independent_degree")


def read_degrees(path: Path) -> pd.DataFrame:
    # the run keys as text (a key of digits only is not a number), an empty degree as NaN
    return pd.read_csv(path, dtype={"run_key": str}, keep_default_na=False, na_values=[""])


class DegreeStore:
    """``degrees.csv.gz``: the independent degrees of the stored cells, in the runs' order."""

    def __init__(self, folder: Path, order: Sequence[str]) -> None:
        self.folder = folder
        self.path = folder / DEGREES_FILE
        self.rank = {key: i for i, key in enumerate(order)}
        if self.path.exists():
            self.frame = read_degrees(self.path)
            if tuple(self.frame.columns) != DEGREE_COLUMNS:
                raise SweepError(f"{self.path}: not a sweep's degrees file; choose another --out")
        else:
            self.frame = pd.DataFrame(
                {c: pd.Series(dtype=str if c == "run_key" else float) for c in DEGREE_COLUMNS}
            )
        self.keys = set(self.frame["run_key"])
        self.new: list[pd.DataFrame] = []
        self.dirty = False

    def adopt(self, key: str, rows: pd.DataFrame) -> None:
        """Take a cell's stored degrees from another sweep's file."""
        self.new.append(rows)
        self.keys.add(key)

    def add(self, key: str, results: list[RunSummary]) -> None:
        self.new.append(degree_rows(key, results))
        self.keys.add(key)

    def drop(self, keys: Iterator[str] | Sequence[str]) -> None:
        """Forget stored cells (``coordlearn sweep --prune``)."""
        gone = set(keys) & self.keys
        if gone:
            self.flush()
            self.frame = self.frame[~self.frame["run_key"].isin(gone)]
            self.keys -= gone
            self.dirty = True

    def flush(self) -> None:
        if not self.new and not self.dirty:
            return
        if not self.new and self.frame.empty:  # every cell pruned: no degrees file, as before
            self.path.unlink(missing_ok=True)
            self.dirty = False
            return
        frame = pd.concat([self.frame, *self.new], ignore_index=True)
        first = {k: i for i, k in enumerate(dict.fromkeys(frame["run_key"]))}
        rank = frame["run_key"].map(lambda k: self.rank.get(k, len(self.rank) + first[k]))
        frame = frame.assign(_rank=rank).sort_values(["_rank", "robot", "cell"], kind="mergesort")
        self.frame = frame.drop(columns="_rank").reset_index(drop=True)
        self.new = []
        self.dirty = False
        if stored_code_version(self.folder) is None:
            write_code_version(self.folder)
        write_csv_atomic(self.frame, self.path)


def degree_rows(key: str, results: list[RunSummary]) -> pd.DataFrame:
    """A cell's rows of ``degrees.csv``: the mean independent degree over its runs."""
    xs = [r.independent_degree for r in results if r.independent_degree is not None]
    if not xs:
        return pd.DataFrame(
            {"run_key": [key], "robot": [0], "cell": [-1], "independent_degree": [np.nan]}
        )
    xi = np.mean(xs, axis=0)
    robot = np.repeat([1, 2], xi.shape[1])
    cell = np.tile(np.arange(xi.shape[1]), 2)
    return pd.DataFrame(
        {"run_key": key, "robot": robot, "cell": cell, "independent_degree": xi.reshape(-1)}
    )


def adopt(
    other: Path,
    store: RunStore,
    degrees: DegreeStore,
    first: Mapping[str, tuple[int, str, str]],
    ids: Sequence[str],
    runs: int,
) -> None:
    """Take from another sweep's folder the whole cells that this sweep needs and lacks (with
    their degrees, for IDL and CL), as if they had run here: the rows name this grid's first
    reading of the cell, so the files are the same bytes as without reuse."""
    if not current_store(other):  # no runs, or another code's: nothing to take
        return
    theirs = read_runs(other / RUNS_FILE)
    wanted = theirs["run_key"].isin([k for k in first if k not in store.complete])
    theirs = theirs[wanted]
    their_degrees = pd.DataFrame(columns=list(DEGREE_COLUMNS))
    if (other / DEGREES_FILE).exists():
        their_degrees = read_degrees(other / DEGREES_FILE)
    with_degrees = set(their_degrees["run_key"])
    for key, rows in theirs.groupby("run_key", sort=False):
        key = str(key)
        if rows["run"].nunique() != runs or len(rows) != runs:
            continue
        ri, _, approach = first[key]
        if has_degrees(approach):
            if key not in with_degrees:
                continue
            if key not in degrees.keys:
                degrees.adopt(key, their_degrees[their_degrees["run_key"] == key])
        store.add(rows.assign(reading_id=ids[ri]).reset_index(drop=True))


def has_degrees(approach: str) -> bool:
    # the approaches with open options of their own (IDL, CL) are the ones that learn where
    # to coordinate; their degrees are kept beside their runs
    return get_spec(approach).options is not None


def read_runs(path: Path) -> pd.DataFrame:
    """The stored runs of ``path`` (plain or gzip CSV by its name), every column of
    :data:`RUN_COLUMNS` in its type; an empty frame if there is no such file."""
    if not path.exists():
        return pd.DataFrame({c: pd.Series(dtype=_dtype(c)) for c in RUN_COLUMNS})
    try:
        head = pd.read_csv(path, nrows=0)
        if tuple(head.columns) == RUN_COLUMNS:
            # the keys as text (a key of digits only is not a number) and every measure as
            # a float, so that the summary of a file does not depend on which rows it holds
            return pd.read_csv(
                path,
                dtype={c: _dtype(c) for c in RUN_COLUMNS},
                keep_default_na=False,
                na_values=[""],
            )
    except (ValueError, OSError, EOFError, zlib.error) as exc:
        # (pandas' parser and decoding errors are ValueErrors, gzip's are OSErrors)
        raise SweepError(f"{path}: not a sweep's runs file ({exc})") from None
    raise SweepError(
        f"{path}: not a sweep's runs file (its columns are {', '.join(head.columns)}); "
        "choose another --out folder"
    )


def _dtype(column: str) -> Any:
    if column in _TEXT_COLUMNS:
        return str
    return "int64" if column in _INT_COLUMNS else "float64"


def run_rows(key: str, rid: str, results: list[RunSummary]) -> pd.DataFrame:
    rows = [
        {"run_key": key, "reading_id": rid, **run_row(r)}
        for r in sorted(results, key=lambda r: r.run)
    ]
    return pd.DataFrame(rows, columns=list(RUN_COLUMNS))


def read_summary(folder: str | Path) -> pd.DataFrame:
    """A sweep's ``summary.csv``, its reading ids and run keys as text."""
    return pd.read_csv(Path(folder) / "summary.csv", dtype={"reading_id": str, "run_key": str})


#: The columns of :func:`cell_degrees` (those of ``coordlearn reproduce``'s
#: ``independent_degrees.csv`` and the reading's id).
CELL_DEGREE_COLUMNS = ("reading_id", "domain", "approach", "robot", "cell", "independent_degree")


def cell_degrees(folder: str | Path, summary: pd.DataFrame | None = None) -> pd.DataFrame:
    """A complete sweep's independent degrees per cell of IDL or CL: each row of
    ``summary.csv`` (reading, domain, approach; or of ``summary``, that file already read)
    joined by its run key with ``degrees.csv.gz``; an empty frame when the sweep has no IDL or
    CL cells."""
    where = Path(folder)
    path = where / DEGREES_FILE
    if not path.exists():
        return pd.DataFrame(columns=list(CELL_DEGREE_COLUMNS))
    stored = read_degrees(path)
    stored = stored[stored["robot"] > 0]
    if summary is None:
        summary = read_summary(where)
    if "run_key" not in summary.columns:
        raise SweepError(
            f"{where / 'summary.csv'}: no run_key column (written by an older coordlearn); "
            f"run the sweep again to rewrite it"
        )
    cells = summary[["reading_id", "domain", "approach", "run_key"]]
    out = cells.merge(stored, on="run_key", how="inner", sort=False)[list(CELL_DEGREE_COLUMNS)]
    return out.astype({"robot": int, "cell": int}).reset_index(drop=True)


__all__ = [
    "CELL_DEGREE_COLUMNS",
    "DEGREES_FILE",
    "DEGREE_COLUMNS",
    "DegreeStore",
    "LEGACY_FILES",
    "RUNS_FILE",
    "RUN_COLUMNS",
    "RunStore",
    "adopt",
    "cell_degrees",
    "check_store",
    "current_store",
    "degree_rows",
    "has_degrees",
    "read_degrees",
    "read_runs",
    "read_summary",
    "run_rows",
]
