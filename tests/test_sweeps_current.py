"""The committed sweeps (data/sweep/) are the runs the current code would make.

Every sweep's folder names the code that computed its runs (``code_version.csv``, a hash of
the modules that determine the numbers: ``run_keys.code_version``), and every run in its
``runs.csv.gz`` is stored under the run key of its cell.  After a change to that code the
book would read numbers that the code no longer computes; this test fails until the stored
runs are carried to the new version (``python -m coordlearn.experiment.carry``, when the
change keeps their numbers) or the sweeps are run again (the README's commands)."""

from __future__ import annotations

from pathlib import Path

import pytest

from coordlearn.experiment import manifest
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.run_keys import code_version, run_key, stored_code_version
from coordlearn.experiment.run_rows import LEGACY_FILES, RUNS_FILE, read_runs, read_summary

SWEEPS = Path(__file__).resolve().parents[1] / "data" / "sweep"
GRIDS = sorted(p for p in SWEEPS.glob("*.toml") if (SWEEPS / p.stem / RUNS_FILE).exists())
RESULTS = Path(__file__).resolve().parents[1] / "data" / "results"
FOLDERS = sorted([SWEEPS / p.stem for p in GRIDS] + [p for p in RESULTS.iterdir() if p.is_dir()])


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
    folder = SWEEPS / grid_file.stem
    carry = (
        f"python -m coordlearn.experiment.carry data/sweep/{grid_file.name} "
        f"--out data/sweep/{grid_file.stem}"
    )
    assert stored_code_version(folder) == code_version(), (
        f"{grid_file.stem} holds the runs of another code version; carry them ({carry}) or "
        f"rerun: coordlearn sweep data/sweep/{grid_file.name} --out data/sweep/{grid_file.stem}"
    )
    assert not any((folder / name).exists() for name in LEGACY_FILES)
    stored = set(read_runs(folder / RUNS_FILE)["run_key"])
    stale = stored - keys
    assert not stale, (
        f"{len(stale)} of {len(stored)} stored cells of {grid_file.name} are not the "
        f"grid's cells; drop them: coordlearn sweep data/sweep/{grid_file.name} "
        f"--out data/sweep/{grid_file.stem} --jobs 2 --prune"
    )
    if (folder / "summary.csv").exists():  # a finished sweep: every cell
        assert keys <= stored, f"{len(keys - stored)} cells of {grid_file.name} missing"
        # and its summary names exactly these cells
        assert set(read_summary(folder)["run_key"]) == keys


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_a_committed_folder_matches_its_manifest(folder):
    """Every committed result folder carries a manifest (written by ``python -m
    coordlearn.experiment.manifest seal`` after its rows passed the store's checks) that
    names every data file it holds, with the file's SHA-256 and rows."""
    assert manifest.verify(folder), f"{folder} has no data files"
    listed = manifest.read_manifest(folder) or {}
    present = {p.name for p in folder.iterdir() if p.name in manifest.DATA_FILES}
    assert set(listed) == present
    for name, (_, rows) in listed.items():
        data = (folder / name).read_bytes()
        assert manifest.count_rows(name, data) == rows, name
