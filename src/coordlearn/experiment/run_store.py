"""The run store of a sweep's folder: ``runs.csv.gz`` (one row per run, by run key),
``degrees.csv.gz`` (IDL's and CL's independent degrees per cell) and ``code_version.csv``
(the code of every stored run), read, checked and written.

Rows are kept in the grid's order and every file is written atomically (gzip with a fixed
header: the same rows give the same bytes), so a folder is the same bytes whether its sweep
ran in one go or was resumed.  A folder whose runs another code version computed is refused
until :mod:`coordlearn.experiment.carry` has checked and carried them; so is a folder of the
older layout (plain ``runs.csv`` whose keys hashed the code), which ``carry`` converts.

**A store that proves what it holds.**  Every change of the folder is one atomic step that
also writes its manifest (:func:`~coordlearn.experiment.manifest.commit`: the runs and the
degrees of a cell land together or not at all, so no cell is ever stored twice), every
reader checks the manifest first (:func:`check_store`,
:func:`~coordlearn.experiment.run_rows.read_summary`, :func:`cell_degrees`), and the rows are
checked as they are read (:mod:`coordlearn.experiment.run_rows`: the columns, one row per run
key and run, finite numbers, whole cells), each failure one line naming the file, the line
and the problem.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import pandas as pd

from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.manifest import (
    DATA_FILES,
    ManifestError,
    commit,
    repair_command,
    verify,
)
from coordlearn.experiment.reporting import csv_bytes, write_csv_atomic
from coordlearn.experiment.run_keys import (
    CODE_VERSION_FILE,
    code_version,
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
)
from coordlearn.experiment.task import RunSummary
from coordlearn.learners import get_spec


def check_store(folder: Path, grid: str = "GRID") -> bool:
    """Whether ``folder`` holds stored runs that the current code may use (True) or none
    (False); SweepError when it holds runs of another code version or of the older layout,
    naming the command that carries them, and ManifestError when a file does not match its
    manifest (or there is none), naming the command that rebuilds it."""
    carry = f"python -m coordlearn.experiment.carry {grid} --out {folder}"
    legacy = [name for name in LEGACY_FILES if (folder / name).exists()]
    if legacy:
        raise SweepError(
            f"{folder} stores its runs in the older layout ({legacy[0]}); convert them first: "
            f"{carry}"
        )
    if not any((folder / name).exists() for name in DATA_FILES):
        return False
    version = stored_code_version(folder)
    if version is None and (folder / RUNS_FILE).exists():
        raise SweepError(
            f"{folder / RUNS_FILE}: no {CODE_VERSION_FILE} beside it names the code of its "
            "runs; choose another --out folder"
        )
    if version is not None and version != code_version():
        raise SweepError(
            f"{folder}: its runs were computed by code version {version}, the package is "
            f"{code_version()}; carry them first ({carry}) or choose another --out folder"
        )
    verify(folder, repair_command(folder, None if grid == "GRID" else grid))
    return (folder / RUNS_FILE).exists()


def current_store(folder: Path) -> bool:
    """Whether ``folder`` holds runs of the current code (a folder to reuse cells from); a
    folder of other code is passed over, a damaged one refused (ManifestError)."""
    try:
        return check_store(folder)
    except ManifestError:
        raise
    except SweepError:
        return False


def save(
    folder: Path,
    store: RunStore,
    degrees: DegreeStore,
    extra: Mapping[str, bytes | None] | None = None,
) -> list[Path]:
    """Write what changed in ``store`` and ``degrees`` (and the files of ``extra``) in one
    atomic step with the folder's manifest: a cell's runs and its degrees are stored
    together or not at all, and a failed write changes nothing (the stores keep their new
    rows for the next call).  ``code_version.csv`` goes with the first rows."""
    changes = {**degrees.changes(), **store.changes(), **(extra or {})}
    if not changes:
        return []
    if stored_code_version(folder) is None and CODE_VERSION_FILE not in changes:
        changes[CODE_VERSION_FILE] = code_version_bytes()
    paths = commit(folder, changes)
    degrees.saved()
    store.saved()
    return paths


def code_version_bytes(version: str | None = None) -> bytes:
    """The bytes of ``code_version.csv`` naming ``version`` (by default the current one)."""
    frame = pd.DataFrame({"code_version": [code_version() if version is None else version]})
    return csv_bytes(frame, CODE_VERSION_FILE)


def write_code_version(folder: Path, version: str | None = None) -> None:
    """Write ``folder/code_version.csv`` naming ``version`` (by default the current one) on
    its own, without the folder's manifest (:func:`save` writes it with the runs)."""
    write_csv_atomic(
        pd.DataFrame({"code_version": [code_version() if version is None else version]}),
        folder / CODE_VERSION_FILE,
    )


class RunStore:
    """``runs.csv.gz``: the stored runs, what is complete, and rewrites in grid order
    (through :func:`save`, with the degrees and the manifest in one step).

    A cell of the grid whose stored runs are not ``runs`` is refused (a damaged file: the
    store never writes part of a cell)."""

    def __init__(
        self, folder: Path, order: Sequence[str], runs: int, rebuild: str | None = None
    ) -> None:
        self.folder = folder
        self.path = folder / RUNS_FILE
        self.rank = {key: i for i, key in enumerate(order)}
        self.frame = read_runs(self.path)
        counts = self.frame.groupby("run_key", sort=False)["run"].nunique()
        broken = [k for k in counts.index if k in self.rank and counts[k] != runs]
        if broken:
            raise SweepError(
                f"{self.path}: the cell {broken[0]} holds {counts[broken[0]]} runs, the "
                f"grid's cells {runs} (a damaged file); rebuild it with "
                f"{rebuild or repair_command(folder)}"
            )
        self.complete = {k for k in counts.index if k in self.rank}
        self.new: list[pd.DataFrame] = []
        self.dirty = False
        self._next: pd.DataFrame | None = None

    def add(self, rows: pd.DataFrame) -> None:
        self.new.append(rows)
        self.complete.add(str(rows["run_key"].iloc[0]))
        self.dirty = True

    def drop(self, keys: Iterator[str] | Sequence[str]) -> None:
        """Forget stored cells that must run again (their degrees were not kept)."""
        gone = set(keys)
        self.frame = self._merged()
        self.new = []
        self.frame = self.frame[~self.frame["run_key"].isin(gone)]
        self.complete -= gone
        self.dirty = True

    def _merged(self) -> pd.DataFrame:
        """Every stored row, the grid's cells first in the grid's order, then runs of other
        grids in their stored order."""
        frame = pd.concat([self.frame, *self.new], ignore_index=True)
        first = {k: i for i, k in enumerate(dict.fromkeys(frame["run_key"]))}
        rank = frame["run_key"].map(lambda k: self.rank.get(k, len(self.rank) + first[k]))
        frame = frame.assign(_rank=rank).sort_values(["_rank", "run"], kind="mergesort")
        return frame.drop(columns="_rank").reset_index(drop=True)

    def changes(self) -> dict[str, bytes | None]:
        """The new ``runs.csv.gz`` if anything changed (for :func:`save`)."""
        if not self.dirty:
            return {}
        self._next = self._merged()
        return {RUNS_FILE: csv_bytes(self._next, RUNS_FILE)}

    def saved(self) -> None:
        """The changes are on disk."""
        if self._next is not None:
            self.frame, self.new, self._next = self._next, [], None
        self.dirty = False


class DegreeStore:
    """``degrees.csv.gz``: the independent degrees of the stored cells, in the runs' order
    (written through :func:`save`, with the runs).  A cell's degrees, added again, replace
    its stored ones: a cell is never stored twice."""

    def __init__(self, folder: Path, order: Sequence[str]) -> None:
        self.folder = folder
        self.path = folder / DEGREES_FILE
        self.rank = {key: i for i, key in enumerate(order)}
        if self.path.exists():
            self.frame = read_degrees(self.path)
        else:
            self.frame = pd.DataFrame(
                {c: pd.Series(dtype=str if c == "run_key" else float) for c in DEGREE_COLUMNS}
            )
        self.keys = set(self.frame["run_key"])
        self.new: list[pd.DataFrame] = []
        self.dirty = False
        self._next: pd.DataFrame | None = None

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
            merged = self._merged()
            self.frame = merged[~merged["run_key"].isin(gone)]
            self.new = []
            self.keys -= gone
            self.dirty = True

    def _merged(self) -> pd.DataFrame:
        fresh = {str(k) for rows in self.new for k in rows["run_key"].unique()}
        kept = self.frame[~self.frame["run_key"].isin(fresh)]  # a cell added again replaces
        frame = pd.concat([kept, *self.new], ignore_index=True)
        first = {k: i for i, k in enumerate(dict.fromkeys(frame["run_key"]))}
        rank = frame["run_key"].map(lambda k: self.rank.get(k, len(self.rank) + first[k]))
        frame = frame.assign(_rank=rank).sort_values(["_rank", "robot", "cell"], kind="mergesort")
        return frame.drop(columns="_rank").reset_index(drop=True)

    def changes(self) -> dict[str, bytes | None]:
        """The new ``degrees.csv.gz`` (None: no cell left, no file) if anything changed."""
        if not self.new and not self.dirty:
            return {}
        self._next = self._merged()
        if self._next.empty:  # every cell pruned: no degrees file, as before
            return {DEGREES_FILE: None} if self.path.exists() else {}
        return {DEGREES_FILE: csv_bytes(self._next, DEGREES_FILE)}

    def saved(self) -> None:
        if self._next is not None:
            self.frame, self.new, self._next = self._next, [], None
        self.dirty = False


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


#: The columns of :func:`cell_degrees` (those of ``coordlearn reproduce``'s
#: ``independent_degrees.csv`` and the reading's id).
CELL_DEGREE_COLUMNS = ("reading_id", "domain", "approach", "robot", "cell", "independent_degree")


def cell_degrees(folder: str | Path, summary: pd.DataFrame | None = None) -> pd.DataFrame:
    """A complete sweep's independent degrees per cell of IDL or CL: each row of
    ``summary.csv`` (reading, domain, approach; or of ``summary``, that file already read)
    joined by its run key with ``degrees.csv.gz``; an empty frame when the sweep has no IDL or
    CL cells."""
    where = Path(folder)
    verify(where)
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
    "DegreeStore",
    "RunStore",
    "adopt",
    "cell_degrees",
    "check_store",
    "code_version_bytes",
    "current_store",
    "has_degrees",
    "save",
    "write_code_version",
]
