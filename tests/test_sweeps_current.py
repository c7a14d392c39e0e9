"""The committed sweeps (data/sweep/) are the runs the current code would make.

Every run in a sweep's ``runs.csv`` is stored under a run key that hashes the code that
determines its numbers (``run_keys.code_version``).  After a change to that code the stored runs
no longer match any key of their grid, and the book would read numbers that the code no
longer computes; this test fails until the stored runs are carried to the new version
(``python -m coordlearn.experiment.carry``, when the change keeps their numbers) or the sweeps
are run again (the README's commands; each resumes and reruns only what is stale)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.run_keys import code_version, run_key, stored_code_version

SWEEPS = Path(__file__).resolve().parents[1] / "data" / "sweep"
GRIDS = sorted(p for p in SWEEPS.glob("*.toml") if (SWEEPS / p.stem / "runs.csv").exists())


def test_the_committed_sweeps_are_found():
    names = {p.stem for p in GRIDS}
    assert {"screen-identified", "screen-literal", "tables-identified"} <= names


@pytest.mark.parametrize("grid_file", GRIDS, ids=lambda p: p.stem)
def test_a_committed_sweep_holds_only_current_runs(grid_file):
    grid = load_grid(grid_file)
    params = grid.params
    keys = {
        run_key(r, d, a, params, grid.seed)
        for r in grid.readings()
        for d in grid.domains
        for a in grid.approaches
    }
    stored = set(pd.read_csv(SWEEPS / grid_file.stem / "runs.csv", dtype=str)["run_key"])
    stale = stored - keys
    assert not stale, (
        f"{len(stale)} of {len(stored)} stored cells of {grid_file.name} are not what the "
        f"current code runs; carry them (python -m coordlearn.experiment.carry "
        f"data/sweep/{grid_file.name} --out data/sweep/{grid_file.stem}) or rerun: "
        f"coordlearn sweep data/sweep/{grid_file.name} --out data/sweep/{grid_file.stem} --jobs 2"
    )
    if (SWEEPS / grid_file.stem / "summary.csv").exists():  # a finished sweep: every cell
        assert keys <= stored, f"{len(keys - stored)} cells of {grid_file.name} missing"
        # and it names the version of its runs, the one a carry starts from
        assert stored_code_version(SWEEPS / grid_file.stem) == code_version()
