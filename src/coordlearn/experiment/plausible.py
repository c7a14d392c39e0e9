"""From the baseline screens to the plausible set: the grid files of the multiverse's steps 2
and 3 (which readings to re-run with a second seed, and which to run on all 45 cells).

The screens (:data:`SCREENS`: one factor at a time around each named reading, and a Latin
hypercube sample) score every reading against the paper's IL and JSAL rows under the three
objectives of :mod:`coordlearn.experiment.multiverse`.  Then::

    python -m coordlearn.experiment.plausible noise   # writes data/sweep/noise.toml
    coordlearn sweep data/sweep/noise.toml --out data/sweep/noise --jobs 2
    python -m coordlearn.experiment.plausible set     # writes data/sweep/plausible.toml
    coordlearn sweep data/sweep/plausible.toml --out data/sweep/plausible --jobs 2

``noise`` lists the best readings (the union of the :data:`TOP` best under each objective)
for a re-run of the 18 baseline cells under master seed :data:`NOISE_SEED`; the largest
change of a reading's score between the two seeds is the objective's noise.  ``set`` lists
the plausible set, every reading that no objective puts further than its noise from the best
(:func:`multiverse.plausible`), for a run on all 45 cells.  When that set is smaller than
:data:`MIN_PLAUSIBLE` it is filled up to that size with the next readings in the order of
their worst rank over the objectives: a rule of this reproduction (the issue asks for at
least 30 readings), stated in the file and in the book.  CL's and IDL's rows choose nothing.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS
from coordlearn.experiment import multiverse as mv
from coordlearn.experiment.grid_readings import list_grid_text
from coordlearn.experiment.manifest import verify
from coordlearn.experiment.output import OutputError, write_whole
from coordlearn.experiment.readings import Reading, reading_from_row
from coordlearn.experiment.reporting import paper_tables
from coordlearn.learners import approach_names
from coordlearn.paths import data_dir

#: The baseline screens (folders of ``data/sweep``), in the order their readings are pooled.
SCREENS = ("screen-identified", "screen-literal", "screen-sample")
#: The sweeps whose stored cells the plausible set's grid reuses.
TABLES = ("tables-identified", "tables-literal")
#: The best readings per objective that are re-run with the second seed.
TOP = 10
#: The second master seed (the screens ran with seed 0).
NOISE_SEED = 1
#: The least number of readings run on all 45 cells (the issue's "at least 30").
MIN_PLAUSIBLE = 30
#: Names up to this length are their own label (the one-at-a-time screens' are).
LABEL_WIDTH = 40
#: The paper's protocol: 25 runs of 10,000 episodes, the last 2,000 averaged.
RUNS, EPISODES, WINDOW = 25, 10_000, 2_000


#: The columns of a screen's ``summary.csv`` that its scores read (:func:`multiverse.misfits`:
#: a missing one would be taken silently from the paper's side of the merge).
SUMMARY_COLUMNS = ("reading_id", "domain", "approach", *mv.COLUMNS, *mv.CI.values())
#: The numbers of ``summary.csv`` that may be blank (Step is undefined when no episode had
#: both robots arrive); every other number must be a finite number.
MAY_BE_BLANK = ("steps", "steps_ci95")
#: The columns of a screen's ``readings.csv`` that are read (the fields come with them).
READING_COLUMNS = ("reading_id", "name")


class PlausibleError(ValueError):
    """A screen or the noise sweep is missing or incomplete (one line, naming the command)."""


def _rebuild(name: str) -> str:
    return f"run: coordlearn sweep data/sweep/{name}.toml --out data/sweep/{name} --jobs 2"


def read_table(name: str, file: str) -> pd.DataFrame:
    """``data/sweep/<name>/<file>`` (``summary.csv`` or ``readings.csv``), checked as its
    scores need it: it parses, it has rows and the columns that are read, every number is a
    finite number (or blank where a blank means undefined), and a summary has every
    baseline row of each of its readings; PlausibleError naming the file otherwise."""
    path = sweep_folder(name) / file
    readings = file == "readings.csv"
    try:
        table = pd.read_csv(path, keep_default_na=not readings, dtype={"reading_id": str})
    except pd.errors.EmptyDataError:
        raise PlausibleError(f"{path}: empty; {_rebuild(name)}") from None
    except (ValueError, UnicodeDecodeError, OSError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise PlausibleError(f"{path}: {first}; {_rebuild(name)}") from None
    columns = READING_COLUMNS if readings else SUMMARY_COLUMNS
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise PlausibleError(f"{path}: no column {', '.join(missing)}; {_rebuild(name)}")
    if table.empty:
        raise PlausibleError(f"{path}: no rows; {_rebuild(name)}")
    if readings:
        for i, row in enumerate(table.to_dict("records")):
            try:  # each line must name a reading (its fields and values as the grid takes them)
                reading_from_row(row, name=str(row["name"]))
            except (ValueError, KeyError, TypeError) as exc:
                problem = exc.args[0] if exc.args else type(exc).__name__
                raise PlausibleError(f"{path}, line {i + 2}: {problem}; {_rebuild(name)}") from None
        return table
    for col in (*mv.COLUMNS, *mv.CI.values()):
        values = pd.to_numeric(table[col], errors="coerce")
        bad = np.isinf(values) | (values.isna() & table[col].notna())
        if col not in MAY_BE_BLANK:
            bad |= values.isna()
        if bad.any():
            line = int(np.flatnonzero(bad.to_numpy())[0]) + 2  # the header is line 1
            raw = table[col].iloc[line - 2]
            shown = "blank" if pd.isna(raw) else repr(str(raw))
            raise PlausibleError(
                f"{path}, line {line}: {col} is {shown}, not a finite number; {_rebuild(name)}"
            )
        table[col] = values
    paper = paper_tables()
    wanted = set(
        map(
            tuple,
            paper.loc[paper["approach"].isin(mv.BASELINES), ["domain", "approach"]].to_numpy(),
        )
    )
    base = table[table["approach"].isin(mv.BASELINES)]
    for rid, rows in base.groupby("reading_id", sort=False):
        cells = list(map(tuple, rows[["domain", "approach"]].to_numpy()))
        if len(cells) != len(set(cells)) or set(cells) != wanted:
            raise PlausibleError(
                f"{path}: reading {rid} has {len(set(cells))} of the {len(wanted)} baseline "
                f"rows{' (some twice)' if len(cells) != len(set(cells)) else ''}; "
                f"{_rebuild(name)}"
            )
    return table


def sweep_folder(name: str) -> Path:
    """``data/sweep/<name>``."""
    return data_dir() / "sweep" / name


def pooled(screens: Sequence[str] = SCREENS) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The screens' ``readings.csv`` and ``summary.csv`` together, each reading once (a
    reading in two screens has the same runs in both: the same run keys).  The readings get
    a short ``label``: the name, or for a name longer than :data:`LABEL_WIDTH` (a sample's)
    the screen and the reading's place in it (``sample-017``)."""
    readings, summaries = [], []
    for name in screens:
        complete_folder(name)
        table = read_table(name, "readings.csv")
        # a sample's readings are named by all their values; label them by their place
        short = table["name"].str.len() <= LABEL_WIDTH
        numbered = [f"{name.removeprefix('screen-')}-{k:03d}" for k in range(1, len(table) + 1)]
        table["label"] = table["name"].where(short, pd.Series(numbered, index=table.index))
        readings.append(table)
        summaries.append(read_table(name, "summary.csv"))
    r = pd.concat(readings, ignore_index=True).drop_duplicates("reading_id")
    s = pd.concat(summaries, ignore_index=True)
    s = s.drop_duplicates(["reading_id", "domain", "approach"])
    return r.reset_index(drop=True), s.reset_index(drop=True)


def scored(readings: pd.DataFrame, summary: pd.DataFrame) -> pd.DataFrame:
    """Every reading's scores and ranks under each objective, with its name, best first."""
    table = mv.scores(mv.misfits(summary))
    cols = ["reading_id", "name"] + (["label"] if "label" in readings else [])
    table = table.merge(readings[cols], on="reading_id")
    return table.sort_values(["mean_z", "name"]).reset_index(drop=True)


def worst_rank(table: pd.DataFrame) -> pd.Series:
    """Per reading, its worst rank over the objectives (1 = best under every objective)."""
    return table[[f"rank_{o.key}" for o in mv.OBJECTIVES]].max(axis=1)


def best_readings(table: pd.DataFrame, top: int = TOP) -> list[str]:
    """The union of the ``top`` best readings under each objective, by worst rank."""
    keep = pd.Series(False, index=table.index)
    for o in mv.OBJECTIVES:
        keep |= table[f"rank_{o.key}"] <= top
    chosen = table[keep].assign(_worst=worst_rank(table)[keep])
    return chosen.sort_values(["_worst", "mean_z", "name"])["reading_id"].tolist()


def plausible_ids(
    table: pd.DataFrame, noise: dict[str, float], minimum: int = MIN_PLAUSIBLE
) -> tuple[list[str], int]:
    """The plausible set (:func:`multiverse.plausible`) by worst rank, filled up to
    ``minimum`` readings with the next ones in the order of their worst rank; and how many
    of them are plausible in the strict sense."""
    strict = mv.plausible(table, noise)["reading_id"].tolist()
    ordered = table.assign(_worst=worst_rank(table)).sort_values(["_worst", "mean_z", "name"])
    ids = [rid for rid in ordered["reading_id"] if rid in set(strict)]
    for rid in ordered["reading_id"]:
        if len(ids) >= minimum:
            break
        if rid not in ids:
            ids.append(rid)
    return ids, len(strict)


def readings_of(readings: pd.DataFrame, ids: Sequence[str]) -> list[Reading]:
    rows = readings.set_index("reading_id")
    return [reading_from_row(rows.loc[i].to_dict(), name=str(rows.loc[i, "name"])) for i in ids]


def noise_grid(screens: Sequence[str] = SCREENS, top: int = TOP) -> str:
    """The grid file of the noise sweep (the best readings, the 18 baseline cells, seed 1)."""
    readings, summary = pooled(screens)
    table = scored(readings, summary)
    ids = best_readings(table, top)
    comment = (
        f"The multiverse's noise sweep: the {len(ids)} readings among the {top} best under\n"
        f"each objective of the {len(table)} readings of the screens ({', '.join(screens)}),\n"
        f"on the 18 IL and JSAL cells under a second master seed ({NOISE_SEED}).\n"
        "Written by: python -m coordlearn.experiment.plausible noise\n"
        "  coordlearn sweep data/sweep/noise.toml --out data/sweep/noise --jobs 2"
    )
    return list_grid_text(
        readings_of(readings, ids),
        base="literal",
        domains=SMALL_DOMAINS + LARGE_DOMAINS,
        approaches=mv.BASELINES,
        seed=NOISE_SEED,
        comment=comment,
        runs=RUNS,
        episodes=EPISODES,
        window=WINDOW,
    )


def complete_folder(name: str) -> Path:
    """The committed sweep ``data/sweep/<name>``, or PlausibleError naming the command that
    completes it."""
    folder = sweep_folder(name)
    if not (folder / "summary.csv").exists():
        raise PlausibleError(f"{folder} is not complete (no summary.csv); {_rebuild(name)}")
    try:  # every file as its manifest names it (a truncated or edited summary.csv is refused)
        verify(folder)
    except ValueError as exc:
        raise PlausibleError(str(exc)) from None
    return folder


def noise_of(screens: Sequence[str] = SCREENS) -> tuple[dict[str, float], pd.DataFrame]:
    """Per objective, the noise of the score (:func:`multiverse.score_noise`), and per re-run
    reading both seeds' scores and their changes, from the committed noise sweep."""
    complete_folder("noise")
    readings, summary = pooled(screens)
    first = scored(readings, summary)
    second = mv.scores(mv.misfits(read_table("noise", "summary.csv")))
    return mv.score_noise(first, second), mv.score_changes(first, second)


def plausible_grid(screens: Sequence[str] = SCREENS) -> str:
    """The grid file of the plausible set on all 45 cells (seed 0, reusing stored cells)."""
    noise, _ = noise_of(screens)
    readings, summary = pooled(screens)
    table = scored(readings, summary)
    ids, strict = plausible_ids(table, noise)
    filled = len(ids) - strict
    comment = (
        f"The multiverse's plausible set on all 45 cells: {strict} of the {len(table)} screened\n"
        "readings lie within the noise of the best under every objective ("
        + ", ".join(f"{k} {v:.2f}" for k, v in noise.items())
        + ")"
        + (
            f";\nthe next {filled} by worst rank fill it to {MIN_PLAUSIBLE} (a rule of this "
            "reproduction).\n"
            if filled
            else ".\n"
        )
        + "Written by: python -m coordlearn.experiment.plausible set\n"
        "  coordlearn sweep data/sweep/plausible.toml --out data/sweep/plausible --jobs 2"
    )
    return list_grid_text(
        readings_of(readings, ids),
        base="literal",
        domains=SMALL_DOMAINS + LARGE_DOMAINS,
        approaches=approach_names(),
        seed=0,
        comment=comment,
        reuse=[*screens, *TABLES],
        runs=RUNS,
        episodes=EPISODES,
        window=WINDOW,
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m coordlearn.experiment.plausible",
        description="write the grid file of the noise sweep or of the plausible set",
    )
    ap.add_argument("step", choices=("noise", "set"))
    args = ap.parse_args(argv)
    try:
        text = noise_grid() if args.step == "noise" else plausible_grid()
        # the one path and lock of every writer; written aside and renamed into place
        path = write_whole(
            sweep_folder("noise.toml" if args.step == "noise" else "plausible.toml"), text
        )
    except (PlausibleError, OutputError) as exc:  # (ManifestError is a PlausibleError's kin)
        print(f"coordlearn: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, KeyError, OSError) as exc:  # anything else: one line, no traceback
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"coordlearn: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("coordlearn: interrupted; no grid file was changed", file=sys.stderr)
        return 130
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
