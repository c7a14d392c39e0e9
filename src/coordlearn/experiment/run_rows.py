"""The rows of a sweep's run store: the columns of ``runs.csv.gz`` and ``degrees.csv.gz``,
the rows a cell's runs make (:func:`run_rows`, :func:`degree_rows`), and the rows read back
and checked (:func:`read_runs`, :func:`read_degrees`, :func:`read_summary`,
:func:`check_rows`: the columns, one row per run key and run, finite numbers, whole cells),
each failure one SweepError naming the file, the line and the problem.  The stores that
hold these rows and write them are :mod:`coordlearn.experiment.run_store`.
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.folder_files import DATA_FILES, MANIFEST_FILE, repair_command
from coordlearn.experiment.run_keys import (
    CODE_VERSION_FILE,
    stored_code_version,
)
from coordlearn.experiment.task import RunSummary


def run_row(r: RunSummary) -> dict[str, object]:
    """One run's measures and counts as a row: the one flattening of a
    :class:`~coordlearn.experiment.task.RunSummary` that ``runs.csv``, the identification
    study and the sweeps all take their columns from (both Step metrics are among the
    ``extras``, as ``steps_max`` and ``steps_mean``)."""
    return {
        "domain": r.domain,
        "approach": r.approach,
        "run": r.run,
        "seed": r.seed,
        "reward": r.reward,
        "collision_fraction": r.collision_fraction,
        "steps": r.steps,
        "arrived_fraction": r.arrived_fraction,
        "states": r.states,
        "actions": r.actions,
        "q_values": r.q_values,
        **r.extras,
    }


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


#: The columns of ``degrees.csv``: per run key of an approach with options of its own (IDL,
#: CL), its mean independent degree per robot and cell over the runs (Fig. 7; for CL, 1 - the
#: share of runs in which the cell was coordinated).  An approach that reports none stores
#: one row with ``robot`` 0, so that its key still counts as complete.
DEGREE_COLUMNS = ("run_key", "robot", "cell", "independent_degree")


def run_rows(key: str, rid: str, results: list[RunSummary]) -> pd.DataFrame:
    rows = [
        {"run_key": key, "reading_id": rid, **run_row(r)}
        for r in sorted(results, key=lambda r: r.run)
    ]
    return pd.DataFrame(rows, columns=list(RUN_COLUMNS))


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


def read_runs(path: Path) -> pd.DataFrame:
    """The stored runs of ``path`` (plain or gzip CSV by its name), every column of
    :data:`RUN_COLUMNS` in its type; an empty frame if there is no such file.

    The rows are checked as they are read: one row per run key and run, the runs of a key
    stored together and whole (runs 0 to n-1), text where text belongs and finite numbers
    (``steps_max`` and ``steps_mean`` are blank exactly when no episode arrived).  A failure
    is one SweepError naming the file, the line and the problem."""
    if not path.exists():
        return pd.DataFrame({c: pd.Series(dtype=_dtype(c)) for c in RUN_COLUMNS})
    # the keys as text (a key of digits only is not a number) and every measure as a float,
    # so that the summary of a file does not depend on which rows it holds
    frame = _read_table(path, RUN_COLUMNS, {c: _dtype(c) for c in RUN_COLUMNS}, "runs")
    bad = _first_bad(path, frame)
    if bad is not None:
        raise bad
    return frame


def read_degrees(path: Path) -> pd.DataFrame:
    """The stored independent degrees of ``path``, checked as they are read: one row per run
    key, robot and cell, every key whole (robots 1 and 2 over the same cells 0 to n-1, or
    the one row ``robot`` 0, ``cell`` -1 with a blank degree of an approach that reports
    none) and every degree a number in [0, 1]; a failure is one SweepError naming the file,
    the line and the problem."""
    dtypes = {"run_key": str, "robot": "int64", "cell": "int64", "independent_degree": "float64"}
    frame = _read_table(path, DEGREE_COLUMNS, dtypes, "degrees")

    def fail(index: int, problem: str) -> SweepError:
        return _row_error(path, index, problem)

    blank_key = frame["run_key"].isna()
    if blank_key.any():
        raise fail(int(np.flatnonzero(blank_key)[0]), "a blank run_key")
    robot, cell, xi = frame["robot"], frame["cell"], frame["independent_degree"]
    placeholder = robot == 0
    wrong = ~robot.isin([0, 1, 2]) | (placeholder & ((cell != -1) | xi.notna()))
    wrong |= ~placeholder & (cell < 0)
    if wrong.any():
        i = int(np.flatnonzero(wrong)[0])
        raise fail(i, f"robot {robot[i]}, cell {cell[i]} is not a robot's cell")
    value = ~placeholder & ~(np.isfinite(xi) & (xi >= 0) & (xi <= 1))
    if value.any():
        i = int(np.flatnonzero(value)[0])
        shown = "blank" if pd.isna(xi[i]) else repr(float(xi[i]))
        raise fail(i, f"independent_degree is {shown}, not a number in [0, 1]")
    twice = frame.duplicated(["run_key", "robot", "cell"])
    if twice.any():
        i = int(np.flatnonzero(twice)[0])
        raise fail(i, f"run key {frame['run_key'][i]}, robot {robot[i]}, cell {cell[i]} again")
    _check_blocks(path, frame)
    # every key whole, computed per (key, robot) at once (a store holds thousands of keys)
    stats = frame.groupby(["run_key", "robot"], sort=False)["cell"].agg(["size", "min", "max"])
    stats = stats.reset_index()
    by_key = stats.groupby("run_key", sort=False)
    robots = by_key["robot"].size()
    with_none = stats["robot"].eq(0).groupby(stats["run_key"], sort=False).any()
    single = stats["size"].groupby(stats["run_key"], sort=False).max() == 1
    contiguous = (
        (stats["min"].eq(0) & stats["max"].eq(stats["size"] - 1))
        .groupby(stats["run_key"], sort=False)
        .all()
    )
    same_cells = by_key["size"].nunique() == 1
    mixed = with_none & ~((robots == 1) & single)
    partial = ~with_none & ~((robots == 2) & contiguous & same_cells)
    for wrong, problem in (
        (mixed, "has a robot-0 row and others"),
        (partial, "has degrees that are not whole (robots 1 and 2 over the same cells 0 to n-1)"),
    ):
        if wrong.any():
            key = wrong.index[np.flatnonzero(wrong.to_numpy())[0]]
            first = int(np.flatnonzero((frame["run_key"] == key).to_numpy())[0])
            raise fail(first, f"the cell {key} {problem}")
    return frame


def _read_table(
    path: Path, columns: Sequence[str], dtypes: Mapping[str, Any], kind: str
) -> pd.DataFrame:
    """``path`` parsed with ``dtypes`` after its header is checked; a parse failure is one
    SweepError naming the line (blank lines are kept as rows, so that the line of row ``i``
    is ``i + 2``)."""
    what = f"not a sweep's {kind} file"
    try:
        head = pd.read_csv(path, nrows=0)
    except pd.errors.EmptyDataError:
        raise SweepError(f"{path}:1: {what} (it is empty); {_rebuild(path)}") from None
    except (ValueError, OSError, EOFError, zlib.error) as exc:
        # (pandas' parser and decoding errors are ValueErrors, gzip's are OSErrors)
        raise SweepError(f"{path}: {what} ({_one_line(exc)}); {_rebuild(path)}") from None
    if tuple(head.columns) != tuple(columns):
        raise SweepError(
            f"{path}:1: {what} (its columns are {', '.join(map(str, head.columns))}); "
            "choose another --out folder"
        )
    options: dict[str, Any] = {"keep_default_na": False, "na_values": [""]}
    try:
        return pd.read_csv(path, dtype=dict(dtypes), skip_blank_lines=False, **options)
    except (ValueError, OSError, EOFError, zlib.error) as exc:
        first = exc
    # find the line: every field as text, then the first that is not of its column's type
    try:
        text = pd.read_csv(path, dtype=str, skip_blank_lines=False, **options)
    except (ValueError, OSError, EOFError, zlib.error) as exc:
        raise SweepError(f"{path}: {what} ({_one_line(exc)}); {_rebuild(path)}") from None
    for column, kind_of in dtypes.items():
        if kind_of is str:
            continue
        values = text[column]
        parsed = pd.to_numeric(values, errors="coerce")
        wrong = parsed.isna() & values.notna()
        if kind_of == "int64":
            wrong |= values.isna() | (parsed.notna() & (parsed != parsed.round()))
        if wrong.any():
            i = int(np.flatnonzero(wrong)[0])
            shown = "blank" if pd.isna(values[i]) else repr(values[i])
            raise _row_error(path, i, f"{column} is {shown}, not a {_word(kind_of)}")
    raise SweepError(f"{path}: {what} ({_one_line(first)}); {_rebuild(path)}")


def _word(kind: Any) -> str:
    return "whole number" if kind == "int64" else "number"


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _rebuild(path: Path) -> str:
    if not (path.parent / MANIFEST_FILE).exists():  # nothing to repair from: start it again
        return f"remove {path.name} and run its sweep again"
    return f"rebuild it with {repair_command(path.parent)}"


def _row_error(path: Path, index: int, problem: str) -> SweepError:
    return SweepError(f"{path}:{index + 2}: {problem}; {_rebuild(path)}")


def _check_blocks(path: Path, frame: pd.DataFrame) -> None:
    """Every run key's rows stored together (the store writes them so)."""
    keys = frame["run_key"]
    starts = keys.ne(keys.shift())
    again = starts & keys[starts].duplicated().reindex(keys.index, fill_value=False)
    if again.any():
        i = int(np.flatnonzero(again)[0])
        raise _row_error(path, i, f"the rows of run key {keys[i]} are not stored together")


def _first_bad(path: Path, frame: pd.DataFrame) -> SweepError | None:
    """The first problem of a runs file's rows (see :func:`read_runs`), or None."""
    for column in _TEXT_COLUMNS:
        blank = frame[column].isna()
        if blank.any():
            return _row_error(path, int(np.flatnonzero(blank)[0]), f"{column} is blank")
    negative = (frame["run"] < 0) | (frame["seed"] < 0)
    if negative.any():
        return _row_error(path, int(np.flatnonzero(negative)[0]), "a negative run or seed")
    arrived = frame["arrived_fraction"] > 0
    for column in RUN_COLUMNS:
        if column in _TEXT_COLUMNS or column in _INT_COLUMNS:
            continue
        values = frame[column].to_numpy()
        wrong = ~np.isfinite(values)
        if column in ("steps_max", "steps_mean"):  # blank when no episode arrived
            wrong &= ~(np.isnan(values) & ~arrived.to_numpy())
        if wrong.any():
            i = int(np.flatnonzero(wrong)[0])
            shown = "blank" if np.isnan(values[i]) else repr(float(values[i]))
            return _row_error(path, i, f"{column} is {shown}, not a finite number")
    twice = frame.duplicated(["run_key", "run"])
    if twice.any():
        i = int(np.flatnonzero(twice)[0])
        first = int(
            np.flatnonzero(
                (frame["run_key"] == frame["run_key"][i]) & (frame["run"] == frame["run"][i])
            )[0]
        )
        return _row_error(
            path,
            i,
            f"run {frame['run'][i]} of run key {frame['run_key'][i]} again (first "
            f"on line {first + 2})",
        )
    try:
        _check_blocks(path, frame)
    except SweepError as exc:
        return exc
    grouped = frame.groupby("run_key", sort=False)["run"]
    sizes, lows, highs = grouped.size(), grouped.min(), grouped.max()
    gaps = sizes.index[(lows != 0) | (highs != sizes - 1)]
    if len(gaps):
        key = gaps[0]
        i = int(np.flatnonzero(frame["run_key"] == key)[0])
        return _row_error(
            path,
            i,
            f"the cell {key} holds {sizes[key]} runs numbered {lows[key]} to "
            f"{highs[key]} (a run is missing)",
        )
    return None


def _dtype(column: str) -> Any:
    if column in _TEXT_COLUMNS:
        return str
    return "int64" if column in _INT_COLUMNS else "float64"


def read_summary(folder: str | Path) -> pd.DataFrame:
    """A sweep's ``summary.csv``, its reading ids and run keys as text (the caller has
    checked the folder against its manifest: :func:`coordlearn.experiment.manifest.verified`)."""
    where = Path(folder)
    try:
        return pd.read_csv(where / "summary.csv", dtype={"reading_id": str, "run_key": str})
    except pd.errors.EmptyDataError:
        raise SweepError(
            f"{where / 'summary.csv'}: empty; {_rebuild(where / 'summary.csv')}"
        ) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise SweepError(f"{where / 'summary.csv'}: {_one_line(exc)}") from None


def check_rows(folder: Path) -> None:
    """Check every data file of ``folder`` as its reader does (what ``seal`` certifies): a
    sweep's run store, degrees, code version and tables, or a result folder's tables; one
    SweepError naming the file, the line and the problem."""
    sweep = any((folder / n).exists() for n in (RUNS_FILE, DEGREES_FILE, CODE_VERSION_FILE))
    if not sweep:
        for name in DATA_FILES:
            if (folder / name).exists():
                _plain_table(folder / name)
        return
    runs = read_runs(folder / RUNS_FILE)
    keys = set(runs["run_key"])
    if (folder / DEGREES_FILE).exists():
        strays = set(read_degrees(folder / DEGREES_FILE)["run_key"]) - keys
        if strays:
            raise SweepError(
                f"{folder / DEGREES_FILE}: the degrees of {len(strays)} cell(s) without runs "
                f"(e.g. {sorted(strays)[0]}); {_rebuild(folder / DEGREES_FILE)}"
            )
    if stored_code_version(folder) is None:
        raise SweepError(f"{folder}: no {CODE_VERSION_FILE} names the code of its runs")
    for name in ("readings.csv", "summary.csv"):
        if (folder / name).exists():
            _plain_table(folder / name)
    if (folder / "summary.csv").exists():
        summary = read_summary(folder)
        if "run_key" in summary.columns:
            missing = set(summary["run_key"]) - keys
            if missing:
                raise SweepError(
                    f"{folder / 'summary.csv'}: {len(missing)} row(s) name runs the store "
                    f"lacks (e.g. {sorted(missing)[0]}); {_rebuild(folder / 'summary.csv')}"
                )


def _plain_table(path: Path) -> None:
    # a table of a result folder: it parses, every line has the header's fields, no blank line
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False, skip_blank_lines=False)
    except (ValueError, OSError, EOFError, zlib.error) as exc:
        raise SweepError(f"{path}: {_one_line(exc)}") from None
    blank = (frame == "").all(axis=1) if len(frame.columns) else pd.Series(dtype=bool)
    if blank.any():
        raise _row_error(path, int(np.flatnonzero(blank)[0]), "a blank line")
    text = path.read_bytes()
    if text and not text.endswith(b"\n"):
        raise SweepError(f"{path}: its last line has no end (a truncated file)")


__all__ = [
    "DEGREES_FILE",
    "DEGREE_COLUMNS",
    "LEGACY_FILES",
    "RUNS_FILE",
    "RUN_COLUMNS",
    "check_rows",
    "degree_rows",
    "read_degrees",
    "read_runs",
    "read_summary",
    "run_row",
    "run_rows",
]
