"""Results for a chapter run where the repository's committed results are not at hand.

The chapters read the full-protocol results committed in the repository's ``data/results/``
(:func:`coordlearn.paths.results_dir`).  A chapter downloaded on its own and run where only
the package is installed finds none there; :func:`results_dir` then says so in one line and
computes a classroom-size version of the same files (:data:`CLASSROOM`: every map and
approach of Tables II and III, 5 runs of 2,000 episodes, the last 500 averaged) into
:func:`coordlearn.paths.classroom_dir`, where the next chapter finds it.  The folder is keyed
on the package's sources, so an edited package computes it afresh.  While a chapter shows
classroom numbers (:func:`active`), every table it prints says so
(:func:`coordlearn.paper.tables.md_table`).
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass
from pathlib import Path

from coordlearn import paths


@dataclass(frozen=True)
class Size:
    """The size of a set of results: runs per cell, episodes per run, the episodes averaged
    at each run's end, and the episodes per point of the learning curves."""

    runs: int
    episodes: int
    window: int
    curve_bin: int

    def words(self) -> str:
        return f"{self.runs} runs × {self.episodes:,} episodes, the last {self.window:,} averaged"


#: The paper's protocol (Table I), at which the committed results were computed.
PAPER = Size(runs=25, episodes=10_000, window=2_000, curve_bin=50)
#: The classroom size: seconds per reading on a laptop once Numba's cache is warm.
CLASSROOM = Size(runs=5, episodes=2_000, window=500, curve_bin=50)

_ACTIVE: set[str] = set()


def committed(reading: str) -> bool:
    """Whether the repository's full-protocol results of ``reading`` are at hand."""
    return (paths.results_dir(reading) / "summary.csv").is_file()


def active() -> bool:
    """Whether this process has shown classroom numbers (some reading's results were
    computed or read from the classroom folder)."""
    return bool(_ACTIVE)


def size_of(reading: str) -> Size:
    """The size of the results that :func:`results_dir` gives for ``reading``."""
    return CLASSROOM if reading in _ACTIVE else PAPER


def label() -> str:
    """The line that marks every table of classroom numbers."""
    return (
        f"Classroom numbers ({CLASSROOM.words()}), computed here because the repository's "
        f"results were not found: not the paper's {PAPER.runs} × {PAPER.episodes:,}."
    )


def _code_key() -> str:
    digest = hashlib.sha256()
    package = paths.PACKAGE_ROOT
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def classroom_folder(reading: str) -> Path:
    """Where the classroom results of ``reading`` are kept for this version of the package."""
    return paths.classroom_dir() / f"{reading}-{_code_key()}"


def compute(reading: str, folder: Path, jobs: int | None = None) -> None:
    """``coordlearn reproduce`` at the classroom size: every cell of Tables II and III under
    ``reading``, written to ``folder`` as one set (the files of ``data/results/<reading>``;
    trajectories, for Fig. 6, on HG only)."""
    from coordlearn.env.domains import DOMAIN_NAMES
    from coordlearn.experiment.protocol import run_experiment
    from coordlearn.experiment.reporting import write_results
    from coordlearn.learners import approach_names
    from coordlearn.params import Parameters

    size = CLASSROOM
    result = run_experiment(
        list(DOMAIN_NAMES),
        list(approach_names(paper_only=True)),
        runs=size.runs,
        episodes=size.episodes,
        reading=reading,
        params=Parameters(averaged_episodes=size.window),
        jobs=jobs or max(1, min(4, os.cpu_count() or 1)),
        curve_bin=size.curve_bin,
    )
    folder.parent.mkdir(parents=True, exist_ok=True)
    write_results(result, folder, trajectory_domains={"HG"})


def results_dir(reading: str) -> Path:
    """The folder of ``reading``'s results: the committed one, or else the classroom version
    (computed the first time, with one line saying so)."""
    if committed(reading):
        return paths.results_dir(reading)
    folder = classroom_folder(reading)
    if not (folder / "summary.csv").is_file():
        print(
            f"No results of the {reading} reading in {paths.results_dir(reading)}: computing "
            f"a classroom version ({CLASSROOM.words()}) into {folder} ...",
            end="",
            flush=True,
        )
        start = time.perf_counter()
        compute(reading, folder)
        print(f" {time.perf_counter() - start:.0f} s", flush=True)
    _ACTIVE.add(reading)
    return folder


def have(path: Path, what: str) -> bool:
    """Whether a committed file or folder the chapter reads is at hand; if not, one line says
    what is missing and that the part of the chapter that needs it is left out."""
    if path.exists():
        return True
    print(f"{what} is not in {path} (a clone of the repository has it): left out here.")
    return False
