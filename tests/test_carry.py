"""Carrying stored runs across a code change (``python -m coordlearn.experiment.carry``): the
new code version is named only after re-run cells gave their stored bytes, and never partly;
a folder of the older layout (plain files, keys that hashed the code) is converted."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from coordlearn.experiment import carry, manifest, run_keys, run_store
from coordlearn.experiment.carry import CarryError
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.reporting import write_csv_atomic
from coordlearn.experiment.run_keys import legacy_run_key, run_key
from coordlearn.experiment.run_rows import read_degrees, read_runs, read_summary
from coordlearn.experiment.sweep import run_sweep

OLD, NEW = "0" * 16, "1" * 16  # two code versions, as code_version() reports them
GRID = """
domains = ["HG", "MIT"]
approaches = ["IL", "IDL"]
runs = 2
episodes = 200
window = 50
seed = 3
[factors]
step_cap = [250, 500]
"""
FILES = ("runs.csv.gz", "degrees.csv.gz", "summary.csv", "readings.csv", "code_version.csv")


def sweep_under(version: str, grid: Path, out: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(run_keys.CODE_VERSION_ENV, version)
    run_sweep(load_grid(grid), out, progress=False)


@pytest.fixture()
def stored(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[Path, Path]:
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID, encoding="utf-8")
    sweep_under(OLD, grid, tmp_path / "old", monkeypatch)
    monkeypatch.setenv(run_keys.CODE_VERSION_ENV, NEW)
    return grid, tmp_path / "old"


def as_older_layout(grid: Path, folder: Path, version: str) -> None:
    """Rewrite a folder as an older coordlearn stored it: plain runs.csv and degrees.csv whose
    keys hashed the code version, and summary.csv naming those keys."""
    g = load_grid(grid)
    rename = {
        run_key(r, d, a, g.params, g.seed): legacy_run_key(r, d, a, g.params, g.seed, version)
        for r in g.readings()
        for d in g.domains
        for a in g.approaches
    }
    for name, read in (("runs.csv", read_runs), ("degrees.csv", read_degrees)):
        frame = read(folder / f"{name}.gz")
        frame.assign(run_key=frame["run_key"].replace(rename)).to_csv(
            folder / name, index=False, float_format="%.6g"
        )
        (folder / f"{name}.gz").unlink()
    summary = read_summary(folder)  # (the runs.csv.gz it names are gone)
    summary.assign(run_key=summary["run_key"].replace(rename)).to_csv(
        folder / "summary.csv", index=False, float_format="%.6g"
    )
    (folder / manifest.MANIFEST_FILE).unlink()  # (an older coordlearn wrote none)


def test_carried_runs_are_the_runs_the_new_code_would_store(stored, tmp_path, monkeypatch):
    grid, old = stored
    rows_before = (old / "runs.csv.gz").read_bytes()
    result = carry.carry(load_grid(grid), old, OLD, check=1)
    assert (result.carried, result.already, len(result.checked)) == (8, 0, 2)
    # the keys do not hash the code: only the version file changes (and the manifest)
    assert [p.name for p in result.paths] == ["code_version.csv", "MANIFEST.csv"]
    assert (old / "runs.csv.gz").read_bytes() == rows_before
    after = run_sweep(load_grid(grid), old, progress=False)
    assert after.ran == 0 and after.reused == 8  # nothing runs again
    sweep_under(NEW, grid, tmp_path / "fresh", monkeypatch)
    for name in FILES:
        assert (old / name).read_bytes() == (tmp_path / "fresh" / name).read_bytes(), name
    # from the folder's own version (now the current one): nothing to do
    same = carry.carry(load_grid(grid), old, check=1)
    assert (same.old, same.carried, same.already, same.checked, same.paths) == (NEW, 0, 8, (), ())


@pytest.mark.parametrize("version", [OLD, NEW])
def test_a_folder_of_the_older_layout_is_converted(stored, tmp_path, monkeypatch, version):
    grid, old = stored
    run_store.write_code_version(old, version)  # (NEW: the layout alone is old, not the code)
    as_older_layout(grid, old, version)
    with pytest.raises(Exception, match="older layout"):
        run_sweep(load_grid(grid), old, progress=False)
    result = carry.carry(load_grid(grid), old, check=1)
    assert result.carried == 8 and len(result.checked) == (2 if version == OLD else 0)
    assert not (old / "runs.csv").exists() and not (old / "degrees.csv").exists()
    sweep_under(NEW, grid, tmp_path / "fresh", monkeypatch)
    for name in FILES:
        assert (old / name).read_bytes() == (tmp_path / "fresh" / name).read_bytes(), name
    assert run_sweep(load_grid(grid), old, progress=False).ran == 0


def test_cells_a_mended_bug_changes_are_dropped_and_run_again(stored, tmp_path, monkeypatch):
    grid, old = stored
    runs = read_runs(old / "runs.csv.gz")
    runs.loc[runs["approach"] == "IL", "reward"] += 1.0  # the bug's numbers, now mended
    write_csv_atomic(runs, old / "runs.csv.gz")
    manifest.seal(old)  # (as the old code would have stored them)
    # a carry that checks every cell refuses (the IL cells differ) ...
    with pytest.raises(CarryError, match="other numbers"):
        carry.carry(load_grid(grid), old, check=8)
    # ... one told that the fix changes IL under step_cap 250 carries the rest only
    rerun = [carry.Rerun.parse("IL:step_cap=250")]
    with pytest.raises(CarryError, match="other numbers"):  # IL at 500 differs too
        carry.carry(load_grid(grid), old, check=8, rerun=rerun)
    rerun.append(carry.Rerun.parse("il:environment.step_cap=500"))
    result = carry.carry(load_grid(grid), old, check=8, rerun=rerun)
    assert (result.carried, result.dropped) == (4, 4) and not (old / "summary.csv").exists()
    after = run_sweep(load_grid(grid), old, progress=False)
    assert (after.ran, after.reused) == (4, 4)  # the dropped cells run again, nothing else
    sweep_under(NEW, grid, tmp_path / "fresh", monkeypatch)
    for name in FILES:
        assert (old / name).read_bytes() == (tmp_path / "fresh" / name).read_bytes(), name


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("IL", "APPROACH:FIELD=VALUE"),
        ("IL:", "APPROACH:FIELD=VALUE"),
        ("IL:step_cap", "APPROACH:FIELD=VALUE"),
        ("XX:step_cap=250", "unknown approach"),
        ("IL:colour=red", "unknown open point"),
        ("IL:step_cap=-3", "step_cap"),
    ],
)
def test_a_bad_rerun_is_one_line_and_status_2(stored, capsys, text, problem):
    grid, old = stored
    assert carry.main([str(grid), "--out", str(old), "--rerun", text]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coordlearn: ") and problem in err and err.count("\n") == 1, err


def test_numbers_that_the_new_code_does_not_give_are_not_carried(stored):
    grid, old = stored
    runs = read_runs(old / "runs.csv.gz")
    runs.loc[3, "reward"] += 0.5  # as if the code change had moved one run's numbers
    write_csv_atomic(runs, old / "runs.csv.gz")
    manifest.seal(old)  # (as the old code would have stored them)
    before = {p.name: p.read_bytes() for p in old.iterdir()}
    with pytest.raises(CarryError, match="other numbers than the stored runs; .*nothing changed"):
        carry.carry(load_grid(grid), old, OLD, check=8)  # every cell is run again
    assert {p.name: p.read_bytes() for p in old.iterdir()} == before


def test_a_folder_of_another_grid_is_refused(stored, tmp_path):
    grid, old = stored
    other = tmp_path / "other.toml"
    other.write_text(GRID.replace("seed = 3", "seed = 4"), encoding="utf-8")
    with pytest.raises(CarryError, match="are not this grid's under code version"):
        carry.carry(load_grid(other), old, OLD)


@pytest.mark.parametrize(
    ("args", "problem"),
    [
        (["--from", "abc"], "--from must be a code version of 16 hex digits, got 'abc'"),
        (["--from", OLD, "--check", "0"], "--check must be at least 1, got 0"),
        (["--from", OLD, "--out", "NOWHERE"], "nowhere: no runs.csv.gz (or runs.csv) to carry"),
        (["--check", "1", "DROP_VERSION"], "has no code_version.csv: name the stored runs'"),
    ],
)
def test_bad_input_is_one_line_and_status_2(stored, tmp_path, capsys, args, problem):
    grid, old = stored
    if "DROP_VERSION" in args:
        (old / "code_version.csv").unlink()  # an older coordlearn's folder ...
        (old / manifest.MANIFEST_FILE).unlink()  # ... had no manifest either
        args = [a for a in args if a != "DROP_VERSION"]
    args = [str(tmp_path / "nowhere") if a == "NOWHERE" else a for a in args]
    out = ["--out", str(old)] if "--out" not in args else []
    before = (old / "runs.csv.gz").read_bytes()
    assert carry.main([str(grid), *out, *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coordlearn: ") and problem in err, err
    assert err.count("\n") == 1
    assert (old / "runs.csv.gz").read_bytes() == before


def test_the_command_carries_and_says_what_it_checked(stored, capsys):
    grid, old = stored
    # the stored runs' version is the one the sweep wrote beside them
    assert (old / "code_version.csv").read_text() == f"code_version\n{OLD}\n"
    assert carry.main([str(grid), "--out", str(old), "--check", "1"]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip() == (
        f"8 cell(s) carried from {OLD} to {NEW}, 0 already there; 2 run again and identical"
    )
    assert captured.err.count("the stored numbers") == 2
    assert (old / "code_version.csv").read_text() == f"code_version\n{NEW}\n"
    summary = pd.read_csv(old / "summary.csv")
    assert len(summary) == 8
