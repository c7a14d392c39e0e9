"""A sweep's store proves what it holds (issue 18, items 2 and 3).

Every damage class that a hostile or unlucky user can leave in a sweep's folder (a
duplicated line, a truncated last line, an edited value, blank or infinite numbers, a
missing manifest) is refused by every reader (resume, ``reuse``, ``carry``, the book's
loaders) with one line, exit status 2 from the command line, and nothing changed on disk; a
write that fails midway leaves no cell stored twice; and a sweep is measured against the
machine before any work (special and oversized grid files, huge sizes, idle workers)."""

from __future__ import annotations

import gzip
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coordlearn import cli
from coordlearn.experiment import carry, grid_file, manifest, run_keys, run_store, sweep
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.manifest import MANIFEST_FILE, ManifestError
from coordlearn.experiment.run_rows import read_degrees, read_runs
from coordlearn.experiment.sweep import run_sweep
from coordlearn.paper.robust_claims import load_sweep

# 2 readings x HG x IL/IDL (IDL keeps degrees), 2 runs of 200 episodes: 4 cells, 8 runs.
GRID = """
domains = ["HG"]
approaches = ["IL", "IDL"]
runs = 2
episodes = 200
window = 50
seed = 5
[factors]
step_cap = [250, 500]
"""


@pytest.fixture(scope="module", autouse=True)
def pinned_code_version():
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(run_keys.CODE_VERSION_ENV, run_keys._source_digest())
        yield


@pytest.fixture(scope="module")
def stored(tmp_path_factory) -> tuple[Path, Path]:
    """The grid file and a complete sweep's folder (copy it before damaging it)."""
    where = tmp_path_factory.mktemp("stored")
    grid = where / "grid.toml"
    grid.write_text(GRID, encoding="utf-8")
    run_sweep(load_grid(grid), where / "one-go", progress=False)
    return grid, where / "one-go"


def copy(stored: tuple[Path, Path], tmp_path: Path, name: str = "out") -> Path:
    shutil.copytree(stored[1], tmp_path / name)
    return tmp_path / name


def state(where: Path) -> dict[str, bytes]:
    """Every file under ``where`` (hidden ones too) and its bytes: what 'nothing changed on
    disk' compares."""
    return {
        str(p.relative_to(where)): (p.read_bytes() if p.is_file() else b"<dir>")
        for p in sorted(where.rglob("*"))
    }


# ------------------------------------------------------------------------- the damage classes


def edit_text(path: Path, change: Callable[[list[str]], list[str]]) -> None:
    """Change the lines of a (gzip) CSV file, written back as the store writes it."""
    raw = path.read_bytes()
    text = (gzip.decompress(raw) if path.suffix == ".gz" else raw).decode()
    new = "".join(change(text.splitlines(keepends=True))).encode()
    if path.suffix == ".gz":
        new = gzip.compress(new, mtime=0)
    path.write_bytes(new)


def set_field(lines: list[str], line: int, column: str, value: str) -> list[str]:
    header = lines[0].rstrip("\n").split(",")
    fields = lines[line - 1].rstrip("\n").split(",")
    fields[header.index(column)] = value
    lines[line - 1] = ",".join(fields) + "\n"
    return lines


DAMAGE: dict[str, Callable[[Path], None]] = {
    "duplicated line": lambda f: edit_text(f / "runs.csv.gz", lambda ls: ls[:3] + ls[2:]),
    "truncated last line": lambda f: edit_text(
        f / "runs.csv.gz", lambda ls: ls[:-1] + [ls[-1][: len(ls[-1]) // 2]]
    ),
    "edited value": lambda f: edit_text(
        f / "runs.csv.gz", lambda ls: set_field(ls, 3, "reward", "-1.5")
    ),
    "blank number": lambda f: edit_text(
        f / "runs.csv.gz", lambda ls: set_field(ls, 3, "reward", "")
    ),
    "infinite number": lambda f: edit_text(
        f / "runs.csv.gz", lambda ls: set_field(ls, 3, "collision_fraction", "inf")
    ),
    "duplicated degree": lambda f: edit_text(f / "degrees.csv.gz", lambda ls: ls[:3] + ls[2:]),
    "edited summary": lambda f: edit_text(
        f / "summary.csv", lambda ls: set_field(ls, 2, "reward", "0")
    ),
    "missing manifest": lambda f: (f / MANIFEST_FILE).unlink(),
    "edited manifest": lambda f: edit_text(
        f / MANIFEST_FILE, lambda ls: [ls[0], ls[1].replace(",", ",0", 1), *ls[2:]]
    ),
}


def one_line(message: str) -> None:
    assert "\n" not in message.strip() and "Traceback" not in message, message


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_resume_of_a_damaged_folder_is_refused_and_changes_nothing(stored, tmp_path, damage):
    out = copy(stored, tmp_path)
    DAMAGE[damage](out)
    before = state(tmp_path)
    with pytest.raises(SweepError) as err:
        run_sweep(load_grid(stored[0]), out, progress=False)
    message = str(err.value)
    one_line(message)
    assert "manifest" in message.lower() or "MANIFEST" in message, message
    assert state(tmp_path) == before


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_the_sweep_command_refuses_a_damaged_folder_with_one_line_and_status_2(
    stored, tmp_path, capsys, damage
):
    out = copy(stored, tmp_path)
    DAMAGE[damage](out)
    before = state(tmp_path)
    assert cli.main(["sweep", str(stored[0]), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coordlearn: error: ") and err.count("\n") == 1, err
    if damage != "missing manifest":
        assert "does not match its manifest" in err or "not a manifest" in err, err
        assert "rebuild it with" in err, err
    assert state(tmp_path) == before


@pytest.mark.parametrize("damage", ["duplicated line", "blank number", "missing manifest"])
def test_a_reuse_of_a_damaged_folder_is_refused(stored, tmp_path, damage):
    other = copy(stored, tmp_path, "other")
    DAMAGE[damage](other)
    grid = tmp_path / "reuse.toml"
    grid.write_text(f'reuse = ["{other}"]\n' + GRID, encoding="utf-8")
    before = state(tmp_path)
    with pytest.raises(SweepError) as err:
        run_sweep(load_grid(grid), tmp_path / "new", progress=False)
    one_line(str(err.value))
    assert str(other) in str(err.value)
    shutil.rmtree(tmp_path / "new", ignore_errors=True)  # (created empty before the check)
    assert state(tmp_path) == before


@pytest.mark.parametrize("damage", ["duplicated line", "edited value", "missing manifest"])
def test_the_books_loaders_refuse_a_damaged_folder(stored, tmp_path, damage):
    out = copy(stored, tmp_path)
    DAMAGE[damage](out)
    # (run_rows' readers of one file, read_runs, read_degrees and read_summary, leave the
    # manifest to these callers)
    for load in (load_sweep, run_store.cell_degrees):
        with pytest.raises(ManifestError) as err:
            load(out)
        one_line(str(err.value))


@pytest.mark.parametrize("damage", ["duplicated line", "edited value", "duplicated degree"])
def test_carry_refuses_a_damaged_folder(stored, tmp_path, monkeypatch, capsys, damage):
    out = copy(stored, tmp_path)
    run_store.write_code_version(out, "0" * 16)  # as if the code had changed since ...
    manifest.seal(out)  # ... and the folder were whole
    DAMAGE[damage](out)
    before = state(tmp_path)
    assert carry.main([str(stored[0]), "--out", str(out), "--check", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coordlearn: error: ") and err.count("\n") == 1, err
    assert "does not match its manifest" in err
    assert state(tmp_path) == before


def test_an_intact_folder_resumes_byte_identical(stored, tmp_path):
    out = copy(stored, tmp_path)
    before = state(out)
    again = run_sweep(load_grid(stored[0]), out, progress=False)
    assert again.executed == 0 and state(out) == before
    assert manifest.verify(out)


# ------------------------------------------------------------------------- rows checked on read


@pytest.mark.parametrize(
    ("damage", "problem"),
    [
        ("duplicated line", r"runs\.csv\.gz:4: run 1 of run key \w+ again \(first on line 3\)"),
        ("truncated last line", r"runs\.csv\.gz:9: \w+ is blank"),
        ("blank number", r"runs\.csv\.gz:3: reward is blank, not a finite number"),
        ("infinite number", r"runs\.csv\.gz:3: collision_fraction is inf, not a finite number"),
        ("duplicated degree", r"degrees\.csv\.gz:4: run key \w+, robot 1, cell 1 again"),
    ],
)
def test_rows_are_checked_on_read_naming_the_file_the_line_and_the_problem(
    stored, tmp_path, capsys, damage, problem
):
    out = copy(stored, tmp_path)
    DAMAGE[damage](out)
    read = read_degrees if "degree" in damage else read_runs
    name = "degrees.csv.gz" if "degree" in damage else "runs.csv.gz"
    with pytest.raises(SweepError, match=problem) as err:
        read(out / name)
    one_line(str(err.value))
    # and such a folder cannot be certified as it is
    before = state(tmp_path)
    assert manifest.main(["seal", str(out)]) == 2
    err_text = capsys.readouterr().err
    assert err_text.startswith("coordlearn: error: ") and err_text.count("\n") == 1, err_text
    assert state(tmp_path) == before


def test_a_cell_missing_a_run_and_keys_out_of_their_block_are_refused(stored, tmp_path):
    out = copy(stored, tmp_path)
    edit_text(out / "runs.csv.gz", lambda ls: ls[:1] + ls[2:])  # the first cell's run 0 is gone
    with pytest.raises(SweepError, match=r":2: the cell \w+ holds 1 runs numbered 1 to 1"):
        read_runs(out / "runs.csv.gz")
    # its last run gone, a cell looks whole in the file alone: the grid's runs tell
    out = copy(stored, tmp_path, "short")
    edit_text(out / "runs.csv.gz", lambda ls: ls[:2] + ls[3:])
    manifest.seal(out)  # (its rows pass: even so, a resume refuses the cell)
    with pytest.raises(SweepError, match=r"the cell \w+ holds 1 runs, the grid's cells 2"):
        run_sweep(load_grid(stored[0]), out, progress=False)
    out2 = copy(stored, tmp_path, "moved")
    edit_text(out2 / "runs.csv.gz", lambda ls: [ls[0], ls[2], ls[1], *ls[3:]])
    read_runs(out2 / "runs.csv.gz")  # (the order within a cell does not matter)
    edit_text(out2 / "runs.csv.gz", lambda ls: [ls[0], ls[2], ls[3], ls[1], *ls[4:]])
    with pytest.raises(SweepError, match="not stored together"):
        read_runs(out2 / "runs.csv.gz")


# ---------------------------------------------------------------- a failed write, no duplicate


def test_a_write_that_fails_midway_leaves_no_cell_stored_twice(stored, tmp_path, monkeypatch):
    """Before: the degrees were written, then the runs' write failed (no space); the resumed
    sweep ran the cell again and stored its degrees a second time."""
    grid = load_grid(stored[0])
    real = gzip.GzipFile.write
    failed = []

    def no_space(self, data):  # the runs file cannot be written, the first time
        if not failed and bytes(data).startswith(b"run_key,reading_id"):
            failed.append(True)
            raise OSError(28, "No space left on device")
        return real(self, data)

    monkeypatch.setattr(gzip.GzipFile, "write", no_space)
    with pytest.raises(OSError, match="No space left"):
        run_sweep(grid, tmp_path / "out", progress=False)
    monkeypatch.setattr(gzip.GzipFile, "write", real)
    rest = run_sweep(grid, tmp_path / "out", progress=False)
    assert rest.complete
    raw = pd.read_csv(tmp_path / "out" / "degrees.csv.gz", dtype={"run_key": str})
    assert not raw.duplicated(["run_key", "robot", "cell"]).any()
    for name in ("runs.csv.gz", "degrees.csv.gz", "summary.csv", "readings.csv", MANIFEST_FILE):
        assert (tmp_path / "out" / name).read_bytes() == (stored[1] / name).read_bytes(), name


def test_a_commit_that_fails_leaves_the_folder_as_it_was(stored, tmp_path, monkeypatch):
    out = copy(stored, tmp_path)
    before = state(tmp_path)

    def broken(tmp, real):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(manifest, "_swap", broken)
    with pytest.raises(OSError, match=r"No space left on device; .* is unchanged"):
        manifest.commit(out, {"summary.csv": b"x\n"})
    assert state(tmp_path) == before  # and no temporary folder is left beside it


def test_a_cell_added_again_replaces_its_degrees(tmp_path):
    store = run_store.DegreeStore(tmp_path, ["k"])
    rows = pd.DataFrame(
        {"run_key": "k", "robot": [1, 2], "cell": [0, 0], "independent_degree": 0.5}
    )
    store.adopt("k", rows)
    changes = store.changes()
    store.saved()
    store.add("k", [])  # the same cell again (an approach that reports none)
    store.changes()
    store.saved()
    assert list(store.frame["robot"]) == [0] and "degrees.csv.gz" in changes


# --------------------------------------------------------------------- repair and the property


@pytest.mark.parametrize("damage", ["duplicated line", "edited summary", "duplicated degree"])
def test_repair_drops_what_does_not_match_and_the_sweep_rebuilds_it(stored, tmp_path, damage):
    out = copy(stored, tmp_path)
    DAMAGE[damage](out)
    result = run_sweep(load_grid(stored[0]), out, progress=False, repair=True)
    assert result.complete
    for name in ("runs.csv.gz", "degrees.csv.gz", "summary.csv", "readings.csv", MANIFEST_FILE):
        assert (out / name).read_bytes() == (stored[1] / name).read_bytes(), name


def test_random_damage_is_always_refused_or_repaired_never_averaged(stored, tmp_path):
    rng = np.random.default_rng(18)
    grid = load_grid(stored[0])
    names = ["runs.csv.gz", "degrees.csv.gz", "summary.csv", "readings.csv", "code_version.csv"]
    for trial in range(12):
        out = copy(stored, tmp_path, f"t{trial}")
        name = names[int(rng.integers(len(names)))]

        def damage(lines: list[str]) -> list[str]:
            i = int(rng.integers(1, len(lines)))
            kind = int(rng.integers(4))
            if kind == 0:
                return lines[: i + 1] + lines[i:]  # a line twice
            if kind == 1:
                return lines[:i] + lines[i + 1 :] if len(lines) > 2 else lines[:1]  # gone
            line = lines[i]
            j = int(rng.integers(len(line) - 1)) if len(line) > 1 else 0
            if kind == 2:
                return lines[:i] + [line[:j] + "9" + line[j + 1 :]] + lines[i + 1 :]
            return lines[:i] + [line[:j]]  # cut short

        edit_text(out / name, damage)
        if (out / name).read_bytes() == (stored[1] / name).read_bytes():
            continue  # (the damage happened to write the same bytes)
        before = state(out)
        with pytest.raises(SweepError):
            run_sweep(grid, out, progress=False)
        assert state(out) == before
        run_sweep(grid, out, progress=False, repair=True)
        assert (out / "summary.csv").read_bytes() == (stored[1] / "summary.csv").read_bytes()


# --------------------------------------------------------------------------- limits before work


def test_a_fifo_grid_file_is_refused_at_once(tmp_path, capsys):
    fifo = tmp_path / "grid.toml"
    os.mkfifo(fifo)
    began = time.monotonic()
    with pytest.raises(SweepError, match=r"not a regular file \(a FIFO\)"):
        load_grid(fifo)
    assert cli.main(["sweep", str(fifo), "--out", str(tmp_path / "out")]) == 2
    assert time.monotonic() - began < 5
    err = capsys.readouterr().err
    assert err.startswith("coordlearn: error: ") and err.count("\n") == 1, err
    assert not (tmp_path / "out").exists()


def test_dev_zero_and_oversized_grid_files_are_refused_before_reading(tmp_path, capsys):
    with pytest.raises(SweepError, match=r"not a regular file \(a character device\)"):
        load_grid("/dev/zero")
    big = tmp_path / "big.toml"
    big.write_text(GRID + "#" * grid_file.MAX_GRID_BYTES, encoding="utf-8")
    with pytest.raises(SweepError, match="above the limit of 1048576 bytes for a grid file"):
        load_grid(big)
    for path in ("/dev/zero", str(big), str(tmp_path)):
        assert cli.main(["sweep", path, "--out", str(tmp_path / "out")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("coordlearn: error: ") and err.count("\n") == 1, err
    assert not (tmp_path / "out").exists()


def grid_with(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "huge.toml"
    path.write_text(text, encoding="utf-8")
    return path


HUGE = {
    # 2,000 x 2^6 readings: above MAX_READINGS (100,000), found from the factors alone
    "grid product": (
        GRID.replace(
            "step_cap = [250, 500]",
            f"step_cap = {list(range(100, 2100))}\nswap_is_collision = [true, false]\n"
            "arrived_leaves = [true, false]\ncollision_ends_episode = [true, false]\n"
            "baseline_trace = [true, false]\nscan_check = [true, false]\n"
            "optimistic_bootstrap = [true, false]",
        ),
        r"factors: 128000 readings, above the limit of 100000",
    ),
    "sample size": (
        GRID.replace("[factors]", 'mode = "sample"\nsize = 1000000\nsample_seed = 0\n[factors]'),
        r"size: 1000000 is above the limit of 10000",
    ),
    "runs": (GRID.replace("runs = 2", "runs = 100000000"), r"runs: .* above the limit of 10000000"),
    "episodes": (
        GRID.replace("episodes = 200", "episodes = 100000000000"),
        r"need about [\d.]+ [GT]iB .* more than the .* available",
    ),
}


@pytest.mark.parametrize("case", list(HUGE))
def test_huge_sizes_are_refused_before_any_work(tmp_path, capsys, case):
    text, problem = HUGE[case]
    path = grid_with(tmp_path, text)
    began = time.monotonic()
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    assert time.monotonic() - began < 60
    err = capsys.readouterr().err
    assert err.startswith("coordlearn: error: ") and err.count("\n") == 1, err
    assert __import__("re").search(problem, err), err
    assert not (tmp_path / "out").exists()


def test_the_memory_estimate_counts_the_workers(tmp_path, monkeypatch):
    grid = load_grid(grid_with(tmp_path, GRID))
    sweep.check_limits(grid, 1, None)  # a small sweep fits
    monkeypatch.setattr(sweep, "available_memory", lambda: 1e4)
    with pytest.raises(SweepError, match="more than the 10 KiB available"):
        sweep.check_limits(grid, 1, None)


def test_workers_are_capped_at_the_work_there_is(tmp_path, capsys, monkeypatch):
    grid = load_grid(grid_with(tmp_path, GRID.replace('["IL", "IDL"]', '["IL"]')))
    seen = []
    real = sweep.results

    def spy(tasks, units, jobs, dask):
        seen.append(jobs)
        return real(tasks, units, jobs, dask)

    monkeypatch.setattr(sweep, "results", spy)
    run_sweep(grid, tmp_path / "out", jobs=6, progress=False)
    assert seen == [2]  # two cells of two runs: two batches
    err = capsys.readouterr().err
    assert "coordlearn: note: --jobs 6: 2 worker(s) for the 2 batch(es) of 4 run(s)" in err


def test_a_sweep_can_be_interrupted_in_a_real_process_and_resumed_whole(stored, tmp_path):
    """A sweep killed while it writes (SIGKILL at a random moment, in a real process) leaves
    the old set or the new one: the folder always verifies."""
    script = (
        "import sys\n"
        "from coordlearn.experiment import sweep\n"
        "from coordlearn.experiment.grid_file import load_grid\n"
        "sweep._FLUSH_SECONDS = 0.0\n"
        "sweep.run_sweep(load_grid(sys.argv[1]), sys.argv[2], progress=False)\n"
    )
    out = tmp_path / "out"
    env = os.environ.copy()  # (the pinned code version too)
    proc = subprocess.Popen([sys.executable, "-c", script, str(stored[0]), str(out)], env=env)
    deadline = time.monotonic() + 120
    while not (out / "runs.csv.gz").exists() and time.monotonic() < deadline:
        if proc.poll() is not None:
            break
        time.sleep(0.02)
    proc.kill()
    proc.wait()
    manifest.clean_swaps(out)
    if out.exists():
        manifest.verify(out)  # (the old or the new set, whole)
    run_sweep(load_grid(stored[0]), out, progress=False)
    for name in ("runs.csv.gz", "degrees.csv.gz", "summary.csv", MANIFEST_FILE):
        assert (out / name).read_bytes() == (stored[1] / name).read_bytes(), name
    assert not list(tmp_path.glob(".out.swap-*"))


@pytest.mark.parametrize("damage", ["edited summary", "missing manifest"])
def test_plausibles_readers_refuse_a_damaged_screen(stored, tmp_path, monkeypatch, damage):
    from coordlearn.experiment import plausible

    out = copy(stored, tmp_path, "screen-literal")
    DAMAGE[damage](out)
    monkeypatch.setattr(plausible, "sweep_folder", lambda name: tmp_path / name)
    with pytest.raises(plausible.PlausibleError) as err:
        plausible.complete_folder("screen-literal")
    one_line(str(err.value))
    assert "manifest" in str(err.value).lower()


def test_the_robot_cell_studys_readers_refuse_a_damaged_sweep(stored, tmp_path, monkeypatch):
    from coordlearn.experiment import robot_cells

    out = copy(stored, tmp_path, "cells-identified-CIT")
    DAMAGE["edited summary"](out)
    monkeypatch.setattr(robot_cells, "sweep_folder", lambda name: tmp_path / name)
    with pytest.raises(robot_cells.CellsError, match="does not match its manifest") as err:
        robot_cells.complete_folder("cells-identified-CIT")
    one_line(str(err.value))
