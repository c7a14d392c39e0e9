"""``coordlearn sweep``'s engine: grid files, sample designs, reading ids, the runs store
(resume, sharing) and the same bytes wherever the runs run."""

from __future__ import annotations

import argparse
import gzip
import json
import math
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coordlearn.env.domains import load_domain
from coordlearn.experiment import (
    design,
    executors,
    grid_readings,
    manifest,
    run_keys,
    run_rows,
    run_store,
    sweep,
)
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.protocol import SUMMARY_COLUMNS
from coordlearn.experiment.readings import FIRST_IDENTIFIED, IDENTIFIED, reading_from_row
from coordlearn.experiment.run_keys import reading_id, run_key
from coordlearn.experiment.run_rows import read_runs
from coordlearn.experiment.sweep import run_sweep
from coordlearn.experiment.task import make_tasks

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "data" / "sweep" / "example.toml"
OUTPUTS = ("runs.csv.gz", "readings.csv", "summary.csv")

# The small grid of the resume and determinism tests: 2 readings x HG x IL/JSAL, 3 x 300.
SMALL = """
domains = ["HG"]
approaches = ["IL", "JSAL"]
runs = 3
episodes = 300
window = 100
seed = 7
[factors]
step_cap = [250, 1000]
"""


@pytest.fixture(scope="module", autouse=True)
def pinned_code_version():
    # Other files of the package may be edited while these tests run; the worker processes
    # started later would then see another code version than this process (and refuse to
    # run).  Pin it for the module, to this process's own hash of the sources.
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(run_keys.CODE_VERSION_ENV, run_keys._source_digest())
        yield


def write(tmp_path: Path, text: str, name: str = "grid.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def grid_text(extra: str = "", factors: str = "", **keys: str) -> str:
    base = {
        "domains": '["HG", "SUNY"]',
        "approaches": '["IL", "JSAL"]',
        "runs": "3",
        "episodes": "300",
    }
    base.update(keys)
    lines = [f"{k} = {v}" for k, v in base.items() if v != "DROP"]
    return "\n".join(lines) + "\n" + extra + ("\n[factors]\n" + factors if factors else "")


def same_files(a: Path, b: Path) -> None:
    for name in OUTPUTS:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


# ------------------------------------------------------------------------------ grid files


def test_the_example_grid_crosses_its_two_factors():
    grid = load_grid(EXAMPLE)
    assert (grid.domains, grid.approaches) == (("HG", "TTG"), ("IL", "JSAL"))
    assert (grid.runs, grid.episodes, grid.window, grid.seed) == (5, 1000, 500, 0)
    readings = grid.readings()
    assert [(r.dynamics.step_cap, r.dynamics.swap_is_collision) for r in readings] == [
        (250, True),
        (250, False),
        (1000, True),
        (1000, False),
    ]
    # everything else is the identified reading's
    assert (
        readings[3].replace(name="identified").fields()
        == IDENTIFIED.replace(step_cap=1000, swap_is_collision=False).fields()
    )


@pytest.mark.parametrize(
    ("text", "key", "problem"),
    [
        (grid_text(colour="1"), "colour", "unknown key"),
        (grid_text(domains="DROP"), "domains", "missing"),
        (grid_text(domains="[]"), "domains", "non-empty list"),
        (grid_text(domains='["HG", "XX"]'), "domains", "unknown domain 'XX'"),
        (grid_text(domains='["HG", "hg"]'), "domains", "HG is listed twice"),
        (grid_text(approaches='["IL", "FOO"]'), "approaches", "unknown approach 'FOO'"),
        (grid_text(runs="1"), "runs", "at least 2"),
        (grid_text(runs="true"), "runs", "at least 2"),
        (grid_text(runs='"5"'), "runs", "at least 2"),
        (grid_text(window="300"), "window", "below episodes"),
        (grid_text(seed="-1"), "seed", ">= 0"),
        (grid_text(base='"other"'), "base", "literal, identified"),
        (grid_text(mode='"random"'), "mode", "grid, sample"),
        (grid_text(mode='"sample"', size="2"), "sample_seed", "missing"),
        (grid_text(size="2"), "size", 'only with mode = "sample"'),
        (grid_text(factors="nonsense = [1]"), "factors.nonsense", "unknown open point"),
        (grid_text(factors="step_cap = []"), "factors.step_cap", "non-empty list"),
        (grid_text(factors="step_cap = 250"), "factors.step_cap", "non-empty list"),
        (grid_text(factors='step_cap = ["a"]'), "factors.step_cap", "not a whole number"),
        (grid_text(factors="step_cap = [2.5]"), "factors.step_cap", "not a whole number"),
        (grid_text(factors="swap_is_collision = [1]"), "factors.swap_is_collision", "boolean"),
        (grid_text(factors="step_cap = [0]"), "factors.step_cap", "rejected"),
        (
            grid_text(factors='collision_update = ["sideways"]'),
            "factors.collision_update",
            "rejected",
        ),
        (grid_text(factors='"idl.decay" = ["fast"]'), "factors.idl.decay", "rejected"),
        (grid_text(factors="step_cap = [250, 250]"), "factors.step_cap", "listed twice"),
        (
            grid_text(factors='step_cap = [250]\n"environment.step_cap" = [500]'),
            "factors.environment.step_cap",
            "same open point as factors.step_cap",
        ),
        (
            grid_text(factors='"robot_cells.SUNY" = [[[0, 0], [0, 1]]]'),
            "factors.robot_cells.SUNY",
            "not a free cell",
        ),
        (
            grid_text(factors='"robot_cells.SUNY" = [[[1, 2], [1, 2]]]'),
            "factors.robot_cells.SUNY",
            "same cell",
        ),
        (
            grid_text(factors='"robot_cells.SUNY" = [[1, 2]]'),
            "factors.robot_cells.SUNY",
            "not a pair",
        ),
        (
            grid_text(factors='"robot_cells.CIT" = [[[10, 10], [11, 0]]]'),
            "factors.robot_cells.CIT",
            "not among the grid's domains",
        ),
        (
            grid_text(mode='"sample"', size="3", sample_seed="0", factors="step_cap = [250, 500]"),
            "size",
            "more than the 2 readings",
        ),
        (grid_text(factors="blocked_cells = [[]]"), "factors.blocked_cells", "name the domain"),
        (
            grid_text(factors='"blocked_cells.MIT" = [[], [[2, 0]]]'),
            "factors.blocked_cells.MIT",
            "not among the grid's domains",
        ),
        *(
            (
                grid_text(domains='["HG", "MIT"]', factors=f'"blocked_cells.MIT" = {values}'),
                "factors.blocked_cells.MIT",
                problem,
            )
            for values, problem in [
                ("[]", "non-empty list of cell lists"),
                ("[[2, 0]]", "not a list of [row, col] cells"),
                ("[[[0, 0]]]", "(0, 0) is not a free cell"),
                ("[[[0, 2]]]", "robot's start or goal cell"),
                ("[[[2, 1]]]", "cuts (2, 0) off"),
                ("[[], [[2, 0]], [[2, 0]]]", "listed twice"),
            ]
        ),
        (
            grid_text(
                domains='["MIT"]',
                factors='"blocked_cells.MIT" = [[], [[2, 0]]]\n'
                '"robot_cells.MIT" = [[[2, 0], [16, 2]]]',
            ),
            "factors.robot_cells.MIT",
            "[2, 0] is a cell that a reading blocks",
        ),
        (grid_text(factors='"robot_cells.SUNY" = "all"'), "factors.robot_cells.SUNY", "pairs"),
        (grid_text("fixed = 3"), "fixed", "must be a table"),
        (grid_text("[fixed]\nstep_cap = [250]"), "fixed.step_cap", "not a whole number"),
        (grid_text("[fixed]\nnonsense = 1"), "fixed.nonsense", "unknown open point"),
        (
            grid_text('[fixed]\n"robot_cells.SUNY" = "pairs"'),
            "fixed.robot_cells.SUNY",
            "not a pair",
        ),
        (
            grid_text("[fixed]\nstep_cap = 250", factors="step_cap = [500, 1000]"),
            "fixed.step_cap",
            "also varies",
        ),
    ],
)
def test_each_bad_grid_gives_one_clear_error(tmp_path, text, key, problem):
    assert_one_clear_error(write(tmp_path, text), key, problem)


def assert_one_clear_error(path: Path, key: str, problem: str) -> None:
    """load_grid refuses ``path`` with one line: the file, the key, then the problem."""
    with pytest.raises(SweepError) as err:
        load_grid(path)
    message = str(err.value)
    assert isinstance(err.value, ValueError)
    assert message.startswith(f"{path}: {key}: "), message
    assert problem in message and "\n" not in message


def test_unreadable_files_give_one_clear_error(tmp_path):
    with pytest.raises(SweepError, match="no such grid file"):
        load_grid(tmp_path / "missing.toml")
    with pytest.raises(SweepError, match="not valid TOML"):
        load_grid(write(tmp_path, "domains = [HG"))


def test_factor_names_plain_grouped_nested_and_declared_values(tmp_path):
    plain = load_grid(write(tmp_path, grid_text(factors='decay = ["gamma_times_lambda"]'), "a"))
    quoted = load_grid(
        write(tmp_path, grid_text(factors='"idl.decay" = ["gamma_times_lambda"]'), "b")
    )
    nested = load_grid(
        write(tmp_path, grid_text(factors='idl.decay = ["gamma_times_lambda"]'), "c")
    )
    assert plain.factors[0].name == quoted.factors[0].name == nested.factors[0].name == "idl.decay"
    assert plain.readings()[0].fields() == nested.readings()[0].fields()
    declared = load_grid(write(tmp_path, grid_text(factors='initial_q = "values"'), "d"))
    assert len(declared.readings()) == 9 and declared.factors[0].values[0] == 0.0


def test_robot_cells_factors_move_the_robots_of_that_domain_only(tmp_path):
    text = grid_text(factors='"robot_cells.SUNY" = [[[20, 1], [20, 7]], [[3, 2], [8, 4]]]')
    readings = load_grid(write(tmp_path, text)).readings()
    second = readings[1].domain("SUNY")
    assert second.starts == (second.cell(3, 2), second.cell(8, 4))
    assert readings[1].robot_cells["PTG"] == IDENTIFIED.robot_cells["PTG"]
    # the first pair is the identified reading's own: the same reading, the same runs
    assert reading_id(readings[0]) == reading_id(IDENTIFIED)
    params = load_grid(write(tmp_path, text)).params
    hg = [run_key(r, "HG", "IL", params, 0) for r in readings]
    suny = [run_key(r, "SUNY", "IL", params, 0) for r in readings]
    assert hg[0] == hg[1] and suny[0] != suny[1]


def test_blocked_cells_factors_change_that_map_only(tmp_path):
    text = grid_text(
        domains='["HG", "MIT"]',
        mode='"oat"',
        factors='"blocked_cells.MIT" = [[], [[6, 0]], [[14, 4], [2, 0]]]',
    )
    grid = load_grid(write(tmp_path, text))
    readings = grid.readings()
    assert [r.domain("MIT").n_cells for r in readings] == [50, 49, 48]
    assert readings[2].blocked_cells == {"MIT": ((2, 0), (14, 4))}  # kept sorted
    assert reading_id(readings[0]) == reading_id(IDENTIFIED)  # [] blocks none: the base
    hg = {run_key(r, "HG", "IL", grid.params, 0) for r in readings}
    mit = {run_key(r, "MIT", "IL", grid.params, 0) for r in readings}
    assert len(hg) == 1 and len(mit) == 3
    # a list grid carries the blocked cells (and robot cells next to them) through a file
    moved = readings[1].replace(robot_cells={**IDENTIFIED.robot_cells, "MIT": [[1, 1], [15, 3]]})
    listed = grid_readings.list_grid_text(
        [readings[2], moved],
        base="identified",
        domains=["MIT"],
        approaches=["IL"],
        runs=2,
        episodes=10,
        window=5,
        seed=0,
    )
    assert '"blocked_cells.MIT" = [[2, 0], [14, 4]]' in listed
    back = load_grid(write(tmp_path, listed, "list.toml")).readings()
    assert [r.fields() for r in back] == [readings[2].fields(), moved.fields()]


def test_pairs_enumerate_every_unordered_pair_of_cells_that_no_reading_blocks(tmp_path):
    text = grid_text(
        domains='["HG", "MIT"]',
        mode='"grid"',
        factors='"blocked_cells.MIT" = [[[2, 0]]]\n"robot_cells.MIT" = "pairs"',
    )
    grid = load_grid(write(tmp_path, text))
    readings = grid.readings()
    free = load_domain("MIT").n_cells - 1  # 50 cells, one blocked in every reading
    assert len(readings) == free * (free - 1) // 2 == 1176
    pairs = [r.robot_cells.get("MIT") for r in readings]
    own = ((0, 2), (16, 2))  # the map file's pair is no departure: the base's cells
    assert pairs.count(None) == 1 and own not in pairs
    named = [p or own for p in pairs]
    assert len(set(named)) == len(named)
    assert all(a < b and (2, 0) not in (a, b) for a, b in named)  # unordered, never blocked
    assert readings[0].name == "blocked_cells.MIT=[[2, 0]],robot_cells.MIT=[[0, 2], [1, 1]]"
    # HG is the same in every reading: its cells share one run key
    assert len({run_key(r, "HG", "IL", grid.params, 0) for r in readings}) == 1


def test_a_fixed_table_makes_any_reading_a_base(tmp_path):
    fixed = '[fixed]\nstep_cap = 250\n"baselines.tie_break" = "first"\n'
    fixed += '"robot_cells.SUNY" = [[7, 5], [13, 5]]\n'
    text = grid_text(
        fixed, mode='"oat"', factors="initial_q = [0.0, 5.0]", base='"first-identified"'
    )
    grid = load_grid(write(tmp_path, text))
    base = FIRST_IDENTIFIED.replace(
        step_cap=250,
        tie_break="first",
        robot_cells={**FIRST_IDENTIFIED.robot_cells, "SUNY": [[7, 5], [13, 5]]},
    )
    assert grid.base_reading.fields() == base.fields()
    assert grid.base_reading.name.startswith("first-identified+")
    readings = grid.readings()
    assert [reading_id(r) for r in readings] == [
        reading_id(base),  # the base (initial_q 5.0 is its own value) and the one change
        reading_id(base.replace(initial_q=0.0)),
    ]


# ---------------------------------------------------------------------------- sample designs


def test_a_sample_balances_every_factors_levels_and_has_distinct_readings(tmp_path):
    factors = (
        "step_cap = [250, 500, 1000]\ninitial_q = [0, 2, 4, 5]\nswap_is_collision = [true, false]"
    )
    text = grid_text('mode = "sample"\nsize = 10\nsample_seed = 3', factors)
    grid = load_grid(write(tmp_path, text))
    readings = grid.readings()
    assert len(readings) == 10 and len({reading_id(r) for r in readings}) == 10
    for factor, get in [
        (3, lambda r: r.dynamics.step_cap),
        (4, lambda r: r.dynamics.initial_q),
        (2, lambda r: r.dynamics.swap_is_collision),
    ]:
        counts = Counter(get(r) for r in readings)
        assert len(counts) == factor
        assert set(counts.values()) <= {10 // factor, math.ceil(10 / factor)}
    # seeded: the same file draws the same sample, another seed another one
    assert [r.fields() for r in load_grid(write(tmp_path, text)).readings()] == [
        r.fields() for r in readings
    ]
    other = load_grid(write(tmp_path, text.replace("sample_seed = 3", "sample_seed = 4")))
    assert [r.fields() for r in other.readings()] != [r.fields() for r in readings]


def test_a_full_size_latin_hypercube_is_the_whole_grid():
    whole = design.latin_hypercube([2, 3, 2], 12, seed=0)
    assert sorted(map(tuple, whole.tolist())) == sorted(np.ndindex(2, 3, 2))
    big = design.latin_hypercube([5, 7], 30, seed=1)
    for j, n in enumerate((5, 7)):
        assert set(Counter(big[:, j].tolist()).values()) <= {30 // n, -(-30 // n)}


# -------------------------------------------------------------------------------- reading ids


def test_reading_ids_are_stable_hashes_of_the_fields_only(tmp_path):
    reading = IDENTIFIED.replace(step_cap=250, **{"idl.decay": "gamma_times_lambda"})
    rid = reading_id(reading)
    assert len(rid) == 12 and int(rid, 16) >= 0
    assert reading_id(reading.replace(name="another name")) == rid
    assert reading_id(IDENTIFIED) != rid
    code = (
        "from coordlearn.experiment.readings import IDENTIFIED as I\n"
        "from coordlearn.experiment.run_keys import reading_id\n"
        "print(reading_id(I.replace(step_cap='250', **{'idl.decay': 'gamma_times_lambda'})))"
    )
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert other.returncode == 0, other.stderr
    assert other.stdout.strip() == rid


# --------------------------------------------------------------------- runs store and resume


@pytest.fixture(scope="module")
def small_grid(tmp_path_factory):
    return load_grid(write(tmp_path_factory.mktemp("grid"), SMALL))


@pytest.fixture(scope="module")
def one_go(small_grid, tmp_path_factory):
    out = tmp_path_factory.mktemp("one-go")
    result = run_sweep(small_grid, out, progress=False)
    return out, result


def test_one_go_writes_the_three_tables(one_go, small_grid):
    out, result = one_go
    assert result.complete and result.executed == 12 and (result.ran, result.reused) == (4, 0)
    runs = pd.read_csv(out / "runs.csv.gz")
    assert tuple(runs.columns) == run_rows.RUN_COLUMNS and len(runs) == 12
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary.columns) == ["reading_id", *SUMMARY_COLUMNS, "run_key"]
    ids = [reading_id(r) for r in small_grid.readings()]
    assert list(summary["reading_id"]) == [ids[0], ids[0], ids[1], ids[1]]
    # each row names the runs it summarises: the two readings (step caps) share none
    assert list(summary["run_key"].astype(str)) == list(dict.fromkeys(runs["run_key"].astype(str)))
    assert list(summary["approach"]) == ["IL", "JSAL", "IL", "JSAL"]
    # Step is the reading's own metric (the identified reading's mean) of the stored runs
    first = runs[runs["run_key"] == runs["run_key"].iloc[0]]
    assert summary["steps"].iloc[0] == pytest.approx(first["steps_mean"].mean(), rel=1e-5)
    table = pd.read_csv(out / "readings.csv")
    assert list(table["reading_id"]) == ids
    back = [reading_from_row(row) for row in table.to_dict("records")]
    assert [reading_id(r) for r in back] == ids  # readings.csv gives the readings back


def test_a_resumed_sweep_writes_the_same_bytes_and_recomputes_nothing(
    one_go, small_grid, tmp_path, monkeypatch
):
    calls = []
    real = executors.execute

    def counting(task):
        calls.append((task.domain, task.approach, task.reading.dynamics.step_cap, task.run))
        return real(task)

    monkeypatch.setattr(executors, "execute", counting)
    first = run_sweep(small_grid, tmp_path, progress=False, limit=1)
    assert not first.complete and first.executed == 3 and first.summary is None
    assert not (tmp_path / "summary.csv").exists()
    assert len(pd.read_csv(tmp_path / "runs.csv.gz")) == 3
    rest = run_sweep(small_grid, tmp_path, progress=False)
    assert rest.complete and (rest.reused, rest.ran, rest.executed) == (1, 3, 9)
    assert len(calls) == 12 and len(set(calls)) == 12  # no run was computed twice
    same_files(one_go[0], tmp_path)
    again = run_sweep(small_grid, tmp_path, progress=False)
    assert again.executed == 0 and len(calls) == 12
    same_files(one_go[0], tmp_path)


def test_an_interrupted_sweep_keeps_its_finished_cells(one_go, small_grid, tmp_path, monkeypatch):
    calls = []
    real = executors.execute

    def failing(task):
        if len(calls) == 7:  # in the third cell
            raise RuntimeError("interrupted")
        calls.append(task)
        return real(task)

    monkeypatch.setattr(executors, "execute", failing)
    with pytest.raises(RuntimeError, match="interrupted"):
        run_sweep(small_grid, tmp_path, progress=False)
    assert len(pd.read_csv(tmp_path / "runs.csv.gz")) == 6  # the two finished cells
    monkeypatch.setattr(executors, "execute", real)
    rest = run_sweep(small_grid, tmp_path, progress=False)
    assert (rest.reused, rest.executed) == (2, 6)
    same_files(one_go[0], tmp_path)


def test_an_extended_grid_runs_only_its_new_cells(one_go, small_grid, tmp_path):
    smaller = load_grid(write(tmp_path, SMALL.replace("[250, 1000]", "[1000]"), "small.toml"))
    out = tmp_path / "out"
    assert run_sweep(smaller, out, progress=False).executed == 6
    bigger = run_sweep(small_grid, out, progress=False)
    assert (bigger.reused, bigger.executed) == (2, 6)
    same_files(one_go[0], out)


def test_prune_drops_the_cells_a_smaller_grid_no_longer_names(one_go, small_grid, tmp_path):
    out = tmp_path / "out"
    text = SMALL.replace('approaches = ["IL", "JSAL"]', 'approaches = ["IL", "IDL"]')
    run_sweep(load_grid(write(tmp_path, text, "with-idl.toml")), out, progress=False)
    smaller = load_grid(write(tmp_path, SMALL.replace("[250, 1000]", "[1000]"), "small.toml"))
    kept = run_sweep(smaller, out, progress=False)  # by default the other cells stay
    assert kept.executed == 3 and read_runs(out / "runs.csv.gz")["run_key"].nunique() == 5
    pruned = run_sweep(smaller, out, progress=False, prune=True)
    assert pruned.executed == 0
    keys = set(read_runs(out / "runs.csv.gz")["run_key"])
    assert keys == set(pruned.summary["run_key"]) and len(keys) == 2  # IL and JSAL at 1000
    assert not (out / "degrees.csv.gz").exists()  # IDL's cells went with their degrees
    # the pruned folder is the one a sweep of the smaller grid alone writes
    alone = tmp_path / "alone"
    run_sweep(smaller, alone, progress=False)
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in alone.iterdir())
    for name in ("runs.csv.gz", "summary.csv", "readings.csv"):
        assert (out / name).read_bytes() == (alone / name).read_bytes(), name


def test_readings_that_differ_only_in_idl_options_or_the_metric_share_runs(tmp_path):
    text = SMALL.replace(
        "step_cap = [250, 1000]",
        '"idl.decay" = ["gamma_pow_lambda", "gamma_times_lambda"]\nstep_metric = ["max", "mean"]',
    )
    grid = load_grid(write(tmp_path, text))
    result = run_sweep(grid, tmp_path / "out", progress=False)
    assert (result.cells, result.distinct, result.executed) == (8, 2, 6)
    summary = result.summary
    assert summary is not None and len(summary) == 8
    runs = pd.read_csv(tmp_path / "out" / "runs.csv.gz")
    il = runs[runs["approach"] == "IL"]
    by_metric = summary[summary["approach"] == "IL"].set_index("reading_id")["steps"]
    for r in grid.readings():
        metric = r.dynamics.step_metric
        assert by_metric[reading_id(r)] == pytest.approx(il[f"steps_{metric}"].mean(), rel=1e-5)
    # IDL reads its options, so there they make other runs; the baselines' keys are equal
    a, b = grid.readings()[0], grid.readings()[2]
    assert a.options("idl") != b.options("idl")
    assert run_key(a, "HG", "IL", grid.params, 7) == run_key(b, "HG", "IL", grid.params, 7)
    assert run_key(a, "HG", "IDL", grid.params, 7) != run_key(b, "HG", "IDL", grid.params, 7)


@pytest.mark.parametrize("compressed", [False, True])
def test_a_foreign_runs_file_is_refused(small_grid, tmp_path, compressed):
    text = "key,candidate\nx,y\n"
    store = tmp_path / "runs.csv.gz"
    store.write_bytes(gzip.compress(text.encode()) if compressed else text.encode())
    with pytest.raises(SweepError, match="no code_version.csv beside it"):
        run_sweep(small_grid, tmp_path, progress=False)
    run_store.write_code_version(tmp_path)
    with pytest.raises(SweepError, match="no MANIFEST.csv proves what it holds"):
        run_sweep(small_grid, tmp_path, progress=False)
    with pytest.raises(SweepError, match="not a sweep's runs file"):  # nor can it be certified
        manifest.seal(tmp_path)


def test_a_folder_of_other_code_or_of_the_older_layout_is_refused(small_grid, tmp_path):
    run_sweep(small_grid, tmp_path / "a", progress=False, limit=1)
    run_store.write_code_version(tmp_path / "a", "0" * 16)  # as if the code had changed since
    with pytest.raises(SweepError, match=r"code version 0{16}, the package is .*carry them"):
        run_sweep(small_grid, tmp_path / "a", progress=False)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "runs.csv").write_text("run_key\n")
    with pytest.raises(SweepError, match=r"older layout \(runs.csv\); convert them first"):
        run_sweep(small_grid, tmp_path / "b", progress=False)


def test_a_worker_with_other_code_refuses_to_run(small_grid):
    task = make_tasks(["HG"], ["IL"], IDENTIFIED, small_grid.params, 0, 0, 300)[0]
    with pytest.raises(SweepError, match="code version"):
        executors.execute_checked([(0, task)], "not-this-code")


# ------------------------------------------------------------------- where it runs, same bytes


@pytest.mark.parametrize(("jobs", "dask"), [(2, None), (2, "local")])
def test_the_same_bytes_on_workers_and_on_dask(one_go, small_grid, tmp_path, jobs, dask):
    result = run_sweep(small_grid, tmp_path, jobs=jobs, dask=dask, progress=False)
    assert result.executed == 12
    same_files(one_go[0], tmp_path)


# ------------------------------------------------------------------------------ command line


def test_the_sweep_subcommand(small_grid, tmp_path, capsys):
    parser = argparse.ArgumentParser(prog="coordlearn")
    sweep.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["sweep", str(small_grid.path), "--out", str(tmp_path / "o")])
    assert (args.jobs, args.dask) == (1, None)
    assert sweep.main(args) == 0
    captured = capsys.readouterr()
    assert "writing to" in captured.err and str(tmp_path / "o") in captured.err
    assert captured.out.count("\n") == 1 and "2 readings, 4 cells" in captured.out
    bad = parser.parse_args(["sweep", str(small_grid.path), "--out", str(tmp_path), "--jobs", "0"])
    with pytest.raises(SweepError, match="--jobs must be at least 1"):
        sweep.main(bad)
    bad = parser.parse_args(["sweep", str(small_grid.path), "--out", str(tmp_path), "--dask", "x"])
    with pytest.raises(SweepError, match="--dask takes local or"):
        sweep.main(bad)
    assert json.loads(json.dumps(small_grid.readings()[0].fields()))  # plain JSON values


def test_ids_and_keys_see_only_departures_from_the_literal_reading():
    """A new open point is declared with the literal value as its default: readings that do
    not set it keep their ids and their stored runs."""
    import hashlib

    from coordlearn.experiment.readings import LITERAL
    from coordlearn.experiment.run_keys import reading_id, run_key
    from coordlearn.params import Parameters

    assert reading_id(LITERAL) == hashlib.sha256(b"{}").hexdigest()[:12]
    same = LITERAL.replace(action_noise=0.0, **{"idl.decay": "gamma_pow_lambda"})
    assert reading_id(same) == reading_id(LITERAL)
    params = Parameters(runs=3, episodes=300, averaged_episodes=100)
    for approach in ("IL", "IDL"):
        assert run_key(same, "HG", approach, params, 0) == run_key(
            LITERAL, "HG", approach, params, 0
        )
    assert run_key(LITERAL.replace(action_noise=0.1), "HG", "IL", params, 0) != run_key(
        LITERAL, "HG", "IL", params, 0
    )


def test_one_at_a_time_changes_one_factor_from_the_base(tmp_path):
    path = tmp_path / "oat.toml"
    path.write_text(
        'domains = ["HG", "PTG"]\napproaches = ["IL"]\nruns = 2\nepisodes = 300\n'
        'window = 100\nbase = "first-identified"\nmode = "oat"\n[factors]\n'
        "step_cap = [250, 1000]\nswap_is_collision = [true, false]\n"
        '"robot_cells.PTG" = [[[6, 1], [7, 5]], [[0, 0], [6, 1]]]\n'
    )
    from coordlearn.experiment.grid_file import load_grid
    from coordlearn.experiment.readings import FIRST_IDENTIFIED
    from coordlearn.experiment.run_keys import reading_id

    readings = load_grid(path).readings()
    # the base, then only the values that differ from it (1000 and False are the base's)
    assert [r.name for r in readings] == [
        "first-identified",
        "step_cap=250",
        "swap_is_collision=True",
        "robot_cells.PTG=[[0, 0], [6, 1]]",
    ]
    assert reading_id(readings[0]) == reading_id(FIRST_IDENTIFIED)
    assert readings[1].departures[0] == "episodes are cut after T = 250 steps"
    assert "PTG" not in readings[3].robot_cells  # the map file's own cells: no departure


def test_idl_and_cl_keep_their_independent_degrees(tmp_path):
    """IDL's and CL's cells store their mean degrees per robot and cell (Fig. 7's claims need
    them across readings); a store without them runs those cells again, and the files come
    out the same as in one go."""
    text = SMALL.replace('approaches = ["IL", "JSAL"]', 'approaches = ["IL", "IDL", "CL1"]')
    grid = load_grid(write(tmp_path, text))
    out = tmp_path / "out"
    first = run_sweep(grid, out, progress=False)
    cells = run_store.cell_degrees(out)
    n = 21  # HG's cells
    assert len(cells) == 2 * 2 * 2 * n  # 2 readings x (IDL, CL1) x 2 robots x N cells
    assert set(cells["approach"]) == {"IDL", "CL1"}
    assert cells["independent_degree"].between(0.0, 1.0).all()
    # each cell's degrees are its runs' (summary.csv names the key), the same as one cell's
    # own, and the two readings (step caps 250 and 1000) learn different degrees
    summary = pd.read_csv(out / "summary.csv", dtype={"run_key": str})
    stored = pd.read_csv(out / "degrees.csv.gz", dtype={"run_key": str})
    one = summary[(summary["approach"] == "IDL")].iloc[1]
    mine = cells[(cells["reading_id"] == one["reading_id"]) & (cells["approach"] == "IDL")]
    theirs = stored[stored["run_key"] == one["run_key"]]
    assert mine["independent_degree"].tolist() == theirs["independent_degree"].tolist()
    idl = cells[cells["approach"] == "IDL"].groupby("reading_id")["independent_degree"]
    assert len({tuple(g) for _, g in idl}) == 2
    before = {
        name: (out / name).read_bytes() for name in ("runs.csv.gz", "summary.csv", "degrees.csv.gz")
    }
    (out / "degrees.csv.gz").unlink()  # as a store written before degrees were kept ...
    manifest.seal(out)  # ... and certified so
    again = run_sweep(grid, out, progress=False)
    assert again.executed == first.executed * 2 // 3  # IDL's and CL's cells, not IL's
    for name, data in before.items():
        assert (out / name).read_bytes() == data, name


# ------------------------------------------------------------------------------ list mode


LISTED = """
domains = ["HG", "SUNY"]
approaches = ["IL"]
runs = 2
episodes = 300
window = 100
mode = "list"
[[readings]]
step_cap = 250
[[readings]]
"environment.step_cap" = 500
swap_is_collision = true
"robot_cells.SUNY" = [[3, 2], [8, 4]]
[[readings]]
"""


def test_a_list_grid_runs_exactly_the_readings_it_lists(tmp_path):
    readings = load_grid(write(tmp_path, LISTED)).readings()
    assert [r.name for r in readings] == [
        "environment.step_cap=250",
        "environment.step_cap=500,environment.swap_is_collision=True,"
        "robot_cells.SUNY=[[3, 2], [8, 4]]",
        "identified",  # an empty table is the base reading
    ]
    assert readings[0].dynamics.step_cap == 250 and readings[1].dynamics.step_cap == 500
    assert readings[1].dynamics.swap_is_collision and not readings[0].dynamics.swap_is_collision
    suny = readings[1].domain("SUNY")
    assert suny.starts == (suny.cell(3, 2), suny.cell(8, 4))
    assert reading_id(readings[2]) == reading_id(IDENTIFIED)
    result = run_sweep(load_grid(write(tmp_path, LISTED)), tmp_path / "out", progress=False)
    summary = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert result.complete and len(summary) == 3 * 2
    assert list(dict.fromkeys(summary["reading_id"])) == [reading_id(r) for r in readings]


def test_list_grid_text_round_trips_any_readings(tmp_path):
    sample = load_grid(EXAMPLE.with_name("screen-sample.toml")).readings()[:25]
    text = grid_readings.list_grid_text(
        sample,
        base="identified",
        domains=["HG", "MIT", "PTG", "CIT", "SUNY"],
        approaches=["IL", "JSAL"],
        runs=3,
        episodes=300,
        window=100,
        seed=1,
        comment="the first 25 readings of the sample screen",
    )
    assert text.startswith("# the first 25 readings of the sample screen\n")
    grid = load_grid(write(tmp_path, text))
    assert grid.mode == "list" and grid.seed == 1 and grid.combinations == 25
    assert [reading_id(r) for r in grid.readings()] == [reading_id(r) for r in sample]
    assert [r.fields() for r in grid.readings()] == [r.fields() for r in sample]


@pytest.mark.parametrize(
    ("text", "key", "problem"),
    [
        (grid_text(mode='"list"'), "readings", "missing or empty"),
        (grid_text(mode='"list"', readings="[]"), "readings", "missing or empty"),
        (grid_text(mode='"list"', readings="[1]"), "readings[1]", "must be a table"),
        (grid_text("[[readings]]\nstep_cap = 250"), "readings", 'only with mode = "list"'),
        (
            grid_text('mode = "list"\n[[readings]]\nstep_cap = 250', factors="step_cap = [1]"),
            "factors",
            'not with mode = "list"',
        ),
        (
            grid_text('mode = "list"\n[[readings]]\nnonsense = 1'),
            "readings.nonsense",
            "unknown open point",
        ),
        (
            grid_text('mode = "list"\n[[readings]]\nstep_cap = 250\n"environment.step_cap" = 9'),
            "readings[1]",
            "environment.step_cap is set twice",
        ),
        (
            grid_text(
                'mode = "list"\n[[readings]]\nswap_is_collision = true\n'
                "[[readings]]\nswap_is_collision = 1"
            ),
            "readings.environment.swap_is_collision",
            "boolean",
        ),
        (
            grid_text('mode = "list"\n[[readings]]\nstep_cap = 250\n[[readings]]\nstep_cap = 250'),
            "readings[2]",
            "the same reading as readings[1]",
        ),
    ],
)
def test_each_bad_list_grid_gives_one_clear_error(tmp_path, text, key, problem):
    assert_one_clear_error(write(tmp_path, text), key, problem)


def test_a_grid_reuses_the_cells_of_another_sweep_with_the_same_bytes(tmp_path):
    # sweep A holds IL and IDL; B adds JSAL and takes A's cells (IDL's degrees too)
    a = write(tmp_path, SMALL.replace('["IL", "JSAL"]', '["IL", "IDL"]'), "a.toml")
    run_sweep(load_grid(a), tmp_path / "a", progress=False)
    both = SMALL.replace('["IL", "JSAL"]', '["IL", "JSAL", "IDL"]')
    fresh = run_sweep(load_grid(write(tmp_path, both, "b.toml")), tmp_path / "b", progress=False)
    reusing = both.replace("seed = 7\n", 'seed = 7\nreuse = ["a"]\n')
    result = run_sweep(
        load_grid(write(tmp_path, reusing, "c.toml")), tmp_path / "c", progress=False
    )
    assert fresh.ran == 6 and result.ran == 2 and result.reused == 4  # only JSAL ran
    for name in (*OUTPUTS, "degrees.csv.gz"):
        assert (tmp_path / "b" / name).read_bytes() == (tmp_path / "c" / name).read_bytes(), name
    # a folder that does not exist only saves nothing: its cells run here, the same bytes
    missing = both.replace("seed = 7\n", 'seed = 7\nreuse = ["a", "nowhere"]\n')
    again = run_sweep(load_grid(write(tmp_path, missing, "d.toml")), tmp_path / "d", progress=False)
    assert (
        again.ran == 2
        and (tmp_path / "d" / "summary.csv").read_bytes()
        == (tmp_path / "b" / "summary.csv").read_bytes()
    )
    (tmp_path / "afile").write_text("")
    with pytest.raises(SweepError, match="reuse: afile: not a folder"):
        load_grid(write(tmp_path, both.replace("seed = 7\n", 'seed = 7\nreuse = ["afile"]\n')))
