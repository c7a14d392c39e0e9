"""The files a result folder may hold, by kind, and the command that rebuilds a damaged one.

The names that the manifest (:mod:`coordlearn.experiment.manifest`), the run store's rows
(:mod:`coordlearn.experiment.run_rows`) and the writers share, below all of them.
"""

from __future__ import annotations

from pathlib import Path

from coordlearn.experiment.output import RESULT_FILES

#: The manifest's file name.
MANIFEST_FILE = "MANIFEST.csv"

#: Files a result folder may hold that its manifest does not cover: ``trajectories.csv``
#: (Fig. 6's sampled episodes, tens of megabytes, never committed; the committed folders keep
#: ``transitions.csv``, which is covered), so that the manifest ``reproduce`` writes on a
#: clone is byte for byte the committed one.
UNCOVERED_FILES = ("trajectories.csv",)

#: The files of the identification study's folder (``coordlearn identify``) that only it
#: writes (its ``runs.csv`` and ``readings.csv`` have the names of the others' files).
STUDY_ONLY_FILES = ("rows.csv", "cells.csv", "identified.csv")

#: The data files a manifest covers: a sweep's run store and tables, a result folder's
#: files (``runs.csv`` and ``independent_degrees.csv`` are also the older sweep layout's),
#: and the identification study's.
DATA_FILES = tuple(
    dict.fromkeys(
        (
            "runs.csv.gz",
            "degrees.csv.gz",
            "code_version.csv",
            "readings.csv",
            "summary.csv",
            *(n for n in RESULT_FILES if n != "MANIFEST.csv" and n not in UNCOVERED_FILES),
            "degrees.csv",
            *STUDY_ONLY_FILES,
        )
    )
)

#: What a sweep's folder may hold (:func:`~coordlearn.experiment.output.claim` refuses a
#: folder holding anything else: someone else's files are never replaced).
FOLDER_FILES = tuple(
    n for n in (*DATA_FILES, *UNCOVERED_FILES, MANIFEST_FILE) if n not in STUDY_ONLY_FILES
)


def repair_command(folder: Path, grid: str | Path | None = None) -> str:
    """The command that rebuilds a damaged sweep's folder: the sweep with ``--repair``, its
    grid file named (or guessed: ``DIR.toml`` beside a folder ``DIR``, the layout of
    data/sweep/), else the tool that drops the damaged files."""
    if grid is None:
        guess = folder.parent / f"{folder.name}.toml"
        grid = guess if guess.is_file() else None
    if grid is None:
        return (
            f"python -m coordlearn.experiment.manifest repair {folder} (then run its sweep again)"
        )
    return f"coordlearn sweep {grid} --out {folder} --repair"


__all__ = [
    "DATA_FILES",
    "FOLDER_FILES",
    "MANIFEST_FILE",
    "STUDY_ONLY_FILES",
    "UNCOVERED_FILES",
    "repair_command",
]
