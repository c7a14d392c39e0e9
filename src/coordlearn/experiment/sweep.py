"""Sweeps over readings: the engine of ``coordlearn sweep`` (the multiverse).

The paper leaves many rules open (:mod:`coordlearn.open_points`), and the two readings that
travel through the reproduction are two points among many defensible ones.  A *multiverse
analysis* (Steegen, Tuerlinckx, Gelman & Vanpaemel 2016, "Increasing transparency through a
multiverse analysis", *Perspectives on Psychological Science* 11(5)) runs every defensible
combination of such decisions and reports all of them; a *specification curve* (Simonsohn,
Simmons & Nelson 2020, "Specification curve analysis", *Nature Human Behaviour* 4) sorts the
results to show how much the conclusion depends on them.  This module computes the universes:
one table row per (reading, domain, approach) cell, each at the paper's protocol or a smaller
one.

**The grid file** (TOML, :func:`load_grid`) names the domains, the approaches, the protocol
(``runs``, ``episodes``, ``window``, ``seed``), the base reading (``literal`` or
``identified``) and a ``[factors]`` table: open point (plain or grouped name, as
:func:`~coordlearn.experiment.readings.resolve` takes it) -> list of values, or
``robot_cells.<DOMAIN>`` -> list of (row, col) pairs, or ``blocked_cells.<DOMAIN>`` -> list
of lists of (row, col) cells to block (``[]``: none, the map file's own).  ``mode = "grid"``
crosses the factors; ``mode = "oat"`` changes one factor at a time from the base (the base reading
itself first, then each other value of each factor: a one-at-a-time screen); ``mode =
"sample"`` draws ``size`` readings as a Latin hypercube over the factors'
value lists (each factor's levels balanced; among a few such draws the one whose readings
lie farthest apart, the maximin criterion of Morris & Mitchell 1995), seeded with
``sample_seed``; ``mode = "list"`` runs the readings listed under ``[[readings]]``, each a
table of departures from the base with the same keys as ``[factors]`` and one value each (a
re-run of chosen readings: the best ones under a second seed, the plausible set on every
cell).  A factor given as the string ``"values"`` takes the open point's declared
defensible values.  Every mistake in the file is one :class:`SweepError` naming the file,
the key and the problem.

**Runs are stored once and shared** (:mod:`~coordlearn.experiment.run_store`).  Every run
goes to ``runs.csv.gz`` under a *run key*, a hash of exactly what determines its numbers
besides the code (:func:`~coordlearn.experiment.run_keys.run_key`): the approach, the domain
as the reading uses it (map and robot cells), the protocol and seed, the dynamics except the
Step metric (which only reads the stored ``steps_max`` / ``steps_mean``), and only the
option group that the approach reads (IDL's options for IDL, none for IL and JSAL).  The
code is named once per folder, in ``code_version.csv``
(:func:`~coordlearn.experiment.run_keys.code_version`): a folder of another code version is
refused until :mod:`coordlearn.experiment.carry` has checked and carried it.  So readings
that differ only in IDL's options share their IL and JSAL runs, a reading that differs only
in ``metric.step_metric`` shares all of them, an interrupted sweep resumes, and an extended
grid runs only what is new.  A grid's ``reuse`` key names other sweeps' folders whose
stored cells it takes instead of running them (the one-at-a-time screens' IL and JSAL cells
for their tables on every cell; a folder of another code version is passed over).  A reading
is named by :func:`~coordlearn.experiment.run_keys.reading_id`, a hash of its fields.

**Independent degrees.**  The cells of IDL and CL also keep their mean independent degree
per robot and cell in ``degrees.csv.gz`` (by run key; ``summary.csv`` names each cell's run
key), and :func:`~coordlearn.experiment.run_store.cell_degrees` gives them per cell of the
grid: Fig. 7's claims are judged on them across readings.

**Where the runs run** (:mod:`~coordlearn.experiment.executors`): in this process, on
``jobs`` worker processes (a fork pool, as for ``run``) or on a Dask cluster, the runs of a
cell a few at a time (:data:`~coordlearn.experiment.executors.BATCH_RUNS`) in one call of a
worker.

**Outputs are deterministic.**  Runs are stored cell by cell (atomically, every few seconds
and whenever the sweep stops, even by an interruption; gzip with a fixed header), the run
store is kept in the grid's order, and ``summary.csv`` is always computed from the stored
(rounded) rows; so the files are byte-identical whether the sweep ran in one go or was
resumed, on one process, on ``jobs`` worker processes or on a Dask cluster.

**The folder proves what it holds** (:mod:`~coordlearn.experiment.manifest`).  Each write is
one atomic swap of the whole set with its ``MANIFEST.csv`` (every file's SHA-256 and rows),
so a cell's runs and degrees land together or not at all; a resume or a ``reuse`` refuses a
folder whose files do not match it, with one line naming the file and the command that
rebuilds it (``--repair``: drop what does not match, run it again).  **Limits come before
work**: the grid's size (:data:`~coordlearn.experiment.grid_file.MAX_READINGS` and its
neighbours) when the file is read, and :func:`check_limits` (``run``'s memory estimate for
the runs in progress, plus what the sweep keeps) before the folder is touched; no more
workers start than there are batches of runs.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
from tqdm import tqdm

from coordlearn.experiment import manifest
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.executors import BATCH_RUNS, check_dask, results
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.grid_readings import Grid
from coordlearn.experiment.metrics import summarise_frame
from coordlearn.experiment.protocol import SUMMARY_COLUMNS, available_memory, memory_needed
from coordlearn.experiment.readings import Reading
from coordlearn.experiment.reporting import check_writable, csv_bytes
from coordlearn.experiment.run_keys import (
    CODE_VERSION_FILE,
    reading_id,
    run_key,
    stored_code_version,
)
from coordlearn.experiment.run_rows import RUNS_FILE, read_runs, run_rows
from coordlearn.experiment.run_store import (
    DegreeStore,
    RunStore,
    adopt,
    check_store,
    code_version_bytes,
    has_degrees,
    save,
)
from coordlearn.experiment.task import RunSummary, Task, run_seeds

# How often finished cells are written to the run store while a sweep goes on: rewriting the
# whole file after every cell would cost more than the runs in a large sweep of short cells.
# At least every _FLUSH_SECONDS, and never more often than _FLUSH_SHARE of the time (a store
# of 100,000 runs takes a while to compress).  An interruption (an exception, Ctrl-C) still
# writes every finished cell.
_FLUSH_SECONDS = 5.0
_FLUSH_SHARE = 0.02

# What a sweep keeps in memory besides the runs in progress (rough upper bounds, from the
# sizes alone): a stored run's row (in the store's frame, and its task), and a reading
# (its fields, id and cells' keys).
_ROW_BYTES = 1_000.0
_READING_BYTES = 20_000.0


def check_limits(grid: Grid, jobs: int, dask: str | None) -> None:
    """Refuse a sweep whose runs would need more memory than this machine has, before any
    work: ``run``'s estimate (:func:`~coordlearn.experiment.protocol.memory_needed`) for
    the runs in progress on this machine's workers, plus what the sweep keeps (the pending
    runs of the cells in progress, every stored run's row, the readings)."""
    readings = grid.readings()
    pairs = [(d, a) for d in grid.domains for a in grid.approaches]
    step_cap = max(r.dynamics.step_cap for r in readings)
    params = grid.params
    per_cell = [
        memory_needed([c], params, step_cap, samples=0, curve_bin=grid.episodes) for c in pairs
    ]
    per_run = max(p for p, _ in per_cell)
    kept_run = max(k for _, k in per_cell)
    cells = len(readings) * len(pairs)
    units = cells * -(-grid.runs // BATCH_RUNS)
    workers = min(jobs, units)
    local = 1 if dask not in (None, "local") else workers  # a cluster's workers are not ours
    running = per_run * local
    kept = (
        kept_run * grid.runs * (workers + 1)
        + _ROW_BYTES * cells * grid.runs
        + _READING_BYTES * len(readings)
    )
    have = available_memory()
    if running + kept > have:
        raise SweepError(
            f"{grid.path}: {len(readings)} reading(s) x {len(pairs)} cell(s) x {grid.runs} runs "
            f"x {grid.episodes} episodes need about {_gib(running + kept)} ({_gib(running)} "
            f"for the runs in progress, {_gib(kept)} kept), more than the {_gib(have)} "
            "available; lower runs, episodes or the readings, or --jobs"
        )


def _gib(n: float) -> str:
    if n >= 2**28:
        return f"{n / 2**30:.1f} GiB"
    return f"{n / 2**20:.0f} MiB" if n >= 2**20 else f"{n / 2**10:.0f} KiB"


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes:
        out: the output folder.
        readings, reading_ids: the grid's readings and their ids, in grid order.
        cells: reading x domain x approach cells.
        distinct: the distinct run keys among them (cells sharing runs count once).
        reused: run keys that were already stored; ``ran`` = those run now.
        executed: runs executed by this call.
        complete: every cell is stored (False when ``limit`` stopped the sweep early);
            ``readings.csv`` and ``summary.csv`` are written only then.
        summary: the rows of ``summary.csv`` (None when not complete).
        paths: the files written.
    """

    out: Path
    readings: tuple[Reading, ...]
    reading_ids: tuple[str, ...]
    cells: int
    distinct: int
    reused: int
    ran: int
    executed: int
    complete: bool
    summary: pd.DataFrame | None
    paths: tuple[Path, ...]


def run_sweep(
    grid: Grid,
    out: str | Path,
    jobs: int = 1,
    dask: str | None = None,
    progress: bool = True,
    *,
    limit: int | None = None,
    prune: bool = False,
    repair: bool = False,
) -> SweepResult:
    """Run every (reading, domain, approach) cell of ``grid`` that ``out/runs.csv.gz``
    lacks, then write ``readings.csv`` and ``summary.csv``.

    Args:
        grid: the sweep (:func:`load_grid`).
        out: the output folder; its stored runs are reused (a sweep resumes).
        jobs: worker processes (a fork pool), or Dask workers with ``dask="local"``.
        dask: None (this machine), ``"local"`` (a local Dask cluster of ``jobs`` worker
            processes) or a scheduler's address (``tcp://host:8786``).
        progress: show a progress bar on stderr.
        limit: run at most this many missing cells (distinct run keys), then stop without
            writing the summary (for tests and for spreading a sweep over sessions).
        prune: once every cell is stored, drop the stored cells that are not the grid's
            (runs of readings that a rewritten list no longer names); by default they stay,
            so that a grid that names them again reuses them.
        repair: first drop the files of ``out`` that do not match its manifest
            (:func:`coordlearn.experiment.manifest.repair`), then run what they held.

    Raises:
        SweepError: a bad argument, a sweep larger than the memory (before any work), a
            folder of other code, or a damaged folder (ManifestError, or a row that fails
            its check), one line naming the file and the command that rebuilds it.
    """
    if jobs < 1:
        raise SweepError(f"jobs must be at least 1, got {jobs}")
    check_dask(dask)
    check_limits(grid, jobs, dask)
    folder = check_writable(out)
    manifest.check_swappable(folder)
    if repair:
        manifest.repair(folder)
    readings = grid.readings()
    ids = [reading_id(r) for r in readings]
    params = grid.params
    cells = [
        (ri, d, a) for ri in range(len(readings)) for d in grid.domains for a in grid.approaches
    ]
    keys = [run_key(readings[ri], d, a, params, grid.seed) for ri, d, a in cells]
    order = list(dict.fromkeys(keys))
    check_store(folder, str(grid.path))
    rebuild = manifest.repair_command(folder, grid.path)
    store = RunStore(folder, order, grid.runs, rebuild)
    degrees = DegreeStore(folder, order)
    first: dict[str, tuple[int, str, str]] = {}  # the first cell (and reading) of each key
    for cell, k in zip(cells, keys):
        first.setdefault(k, cell)
    for other in grid.reuse:
        if other.is_dir():  # only a folder of the current code's runs (adopt checks)
            adopt(other, store, degrees, first, ids, grid.runs)
    # a cell is stored when its runs are, and (for IDL and CL) its degrees too
    missing = [
        k
        for k in order
        if k not in store.complete or (has_degrees(first[k][2]) and k not in degrees.keys)
    ]
    if any(k in store.complete for k in missing):
        store.drop(k for k in missing if k in store.complete)
    reused = len(order) - len(missing)
    todo = missing if limit is None else missing[: max(limit, 0)]
    tasks: list[Task] = []
    task_keys: list[str] = []
    units: list[list[int]] = []  # the runs of a cell, a few at a time, go to a worker together
    seeds = run_seeds(grid.seed, params.runs, params.episodes, params.averaged_episodes, 0)
    for k in todo:
        ri, d, a = first[k]
        runs = [
            Task(d, a, readings[ri], params, r, s, sampled, grid.episodes)
            for r, (s, sampled) in enumerate(seeds)
        ]
        for start in range(len(tasks), len(tasks) + len(runs), BATCH_RUNS):
            units.append(list(range(start, min(start + BATCH_RUNS, len(tasks) + len(runs)))))
        tasks += runs
        task_keys += [k] * len(runs)

    workers = min(jobs, max(len(units), 1))
    if units and jobs > workers:
        print(
            f"coordlearn: note: --jobs {jobs}: {workers} worker(s) for the {len(units)} "
            f"batch(es) of {len(tasks)} run(s) to do",
            file=sys.stderr,
        )
    pending: dict[str, list[RunSummary]] = {}
    executed = 0
    bar = tqdm(
        total=len(tasks),
        desc="sweep",
        unit="run",
        file=sys.stderr,
        dynamic_ncols=True,
        disable=not progress,
    )
    last, cost = time.monotonic(), 0.0
    try:
        for i, result in results(tasks, units, workers, dask):
            k = task_keys[i]
            executed += 1
            ri, d, a = first[k]
            bar.set_postfix_str(f"reading {ri + 1}/{len(readings)} {d} {a}", refresh=False)
            bar.update()
            pending.setdefault(k, []).append(result)
            if len(pending[k]) == grid.runs:
                done = pending.pop(k)
                store.add(run_rows(k, ids[ri], done))
                if has_degrees(a):
                    degrees.add(k, done)
                if time.monotonic() - last >= max(_FLUSH_SECONDS, cost / _FLUSH_SHARE):
                    began = time.monotonic()
                    save(folder, store, degrees)
                    last = time.monotonic()
                    cost = last - began
    finally:
        bar.close()
        # every finished cell, even when the sweep was interrupted: its runs and degrees in
        # one step with the manifest (a failed write leaves the folder as it was)
        save(folder, store, degrees)

    complete = len(todo) == len(missing)
    if complete and prune:
        others = set(store.frame["run_key"]) - set(order)
        if others:
            store.drop(sorted(others))
            degrees.drop(sorted(others))
            save(folder, store, degrees)
    summary = None
    paths: list[Path] = [store.path] if store.path.exists() else []
    if complete:
        # from the stored (rounded) rows, never from the runs in memory: a resumed sweep
        # then writes the same bytes as one run in one go
        stored = read_runs(store.path)
        summary = _summary(stored, readings, ids, cells, keys)
        table = pd.DataFrame(
            [{"reading_id": rid, "name": r.name, **r.fields()} for r, rid in zip(readings, ids)]
        )
        tables: dict[str, bytes | None] = {
            "readings.csv": csv_bytes(table, "readings.csv"),
            "summary.csv": csv_bytes(summary, "summary.csv"),
        }
        if stored_code_version(folder) is None:  # (a folder whose cells were all stored has it)
            tables[CODE_VERSION_FILE] = code_version_bytes()
        # earlier versions kept the degrees per cell in a file of their own, which would now
        # describe another set than the one just written (cell_degrees() joins them instead)
        if (folder / "independent_degrees.csv").exists():
            tables["independent_degrees.csv"] = None
        # (a folder already whole is left as it is: the same bytes are not swapped in again)
        tables = {
            name: data
            for name, data in tables.items()
            if not ((folder / name).is_file() and (folder / name).read_bytes() == data)
        }
        if tables:
            manifest.commit(folder, tables)
        paths += [folder / "readings.csv", folder / "summary.csv", folder / CODE_VERSION_FILE]
        if degrees.path.exists():
            paths.append(degrees.path)
        paths.append(folder / manifest.MANIFEST_FILE)
    return SweepResult(
        folder,
        tuple(readings),
        tuple(ids),
        len(cells),
        len(order),
        reused,
        len(todo),
        executed,
        complete,
        summary,
        tuple(paths),
    )


def _summary(
    stored: pd.DataFrame,
    readings: Sequence[Reading],
    ids: Sequence[str],
    cells: Sequence[tuple[int, str, str]],
    keys: Sequence[str],
) -> pd.DataFrame:
    """One row per cell: the reading's id, the columns of Tables II and III (Step from the
    reading's own metric, ``steps_max`` or ``steps_mean`` of the stored runs) and the run key
    of the cell's runs (in ``runs.csv`` and, for IDL and CL, ``degrees.csv``)."""
    by_key = {
        str(k): g.sort_values("run", kind="mergesort")
        for k, g in stored.groupby("run_key", sort=False)
    }
    # Each (runs, Step metric) is summarised once, all in one call: many readings share runs.
    units: dict[tuple[str, str], int] = {}
    parts = []
    for (ri, _, _), k in zip(cells, keys):
        metric = readings[ri].dynamics.step_metric
        if (k, metric) in units:
            continue
        units[k, metric] = len(units)
        g = by_key[k]
        parts.append(
            pd.DataFrame(
                {
                    "domain": str(units[k, metric]),  # one group per unit
                    "approach": g["approach"].to_numpy(),
                    "states": g["states"].to_numpy(),
                    "q_values": g["q_values"].to_numpy(),
                    "reward": g["reward"].to_numpy(),
                    "collision_fraction": g["collision_fraction"].to_numpy(),
                    "steps": g[f"steps_{metric}"].to_numpy(),
                }
            )
        )
    table = summarise_frame(pd.concat(parts, ignore_index=True)) if parts else None
    rows = []
    for (ri, d, _), k in zip(cells, keys):
        assert table is not None
        row = table.iloc[units[k, readings[ri].dynamics.step_metric]].to_dict()
        row["domain"] = d
        rows.append({"reading_id": ids[ri], **row, "run_key": k})
    return pd.DataFrame(rows, columns=["reading_id", *SUMMARY_COLUMNS, "run_key"])


# ---------------------------------------------------------------------------- the command line


def add_parser(sub: argparse._SubParsersAction[Any]) -> None:
    """Add ``coordlearn sweep GRID.toml --out DIR [--jobs N] [--dask local|ADDRESS]``."""
    p = sub.add_parser(
        "sweep",
        help="run a grid of readings of the open points (the multiverse) and summarise it",
    )
    p.add_argument("grid", help="the grid file (TOML), e.g. data/sweep/example.toml")
    p.add_argument(
        "--out", required=True, help="output folder (its stored runs are reused: a sweep resumes)"
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="worker processes, or Dask workers with --dask local (default 1)",
    )
    p.add_argument(
        "--dask",
        default=None,
        metavar="local|ADDRESS",
        help="run on Dask: a local cluster, or a scheduler's address (tcp://host:8786)",
    )
    p.add_argument(
        "--prune",
        action="store_true",
        help="once complete, drop the stored cells that are not the grid's (a rewritten list)",
    )
    p.add_argument(
        "--repair",
        action="store_true",
        help="first drop the files of --out that do not match its manifest, then run what "
        "they held",
    )


def main(args: argparse.Namespace) -> int:
    """``coordlearn sweep``: run the grid file ``args.grid`` into ``args.out``."""
    grid = load_grid(args.grid)
    if args.jobs < 1:
        raise SweepError(f"--jobs must be at least 1, got {args.jobs}")
    check_dask(args.dask)
    check_limits(grid, args.jobs, args.dask)
    out = check_writable(args.out)
    manifest.clean_swaps(out)  # (the caller holds the folder's lock)
    if not args.repair:
        check_store(out, str(grid.path))  # a damaged folder: one line, before the banner
    where = (
        f"{args.jobs} job(s)"
        if args.dask is None
        else (f"a local Dask cluster of {args.jobs}" if args.dask == "local" else args.dask)
    )
    print(
        f"coordlearn: sweep {grid.path}: {len(grid.readings())} reading(s) x "
        f"{len(grid.domains)} domain(s) x {len(grid.approaches)} approach(es) x {grid.runs} "
        f"runs x {grid.episodes} episodes, on {where}; writing to {out}",
        file=sys.stderr,
    )
    try:
        result = run_sweep(grid, out, args.jobs, args.dask, prune=args.prune, repair=args.repair)
    except KeyboardInterrupt:
        print(
            f"coordlearn: interrupted; the finished cells are kept in {out / RUNS_FILE}, "
            "and the same command resumes",
            file=sys.stderr,
        )
        return 130
    for path in result.paths:
        print(f"wrote {path}", file=sys.stderr)
    print(
        f"{len(result.readings)} readings, {result.cells} cells ({result.distinct} distinct "
        f"runs of {grid.runs}): {result.ran} run now ({result.executed} runs), "
        f"{result.reused} reused; summary in {out / 'summary.csv'}"
    )
    return 0


__all__ = ["SweepResult", "add_parser", "check_limits", "main", "run_sweep"]
