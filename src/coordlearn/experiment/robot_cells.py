"""Where were the paper's robots?  The exhaustive screen of the robot cells of MIT, PTG, CIT
and SUNY, and the plausible cells it leaves.

The maps of MIT, PENTAGON, CIT and SUNY come from POMDP files that do not mark the paper's
robots; the paper says only that "the original state of one robot is the other's goal"
(Fig. 4's caption).  The robot cells decide how often the IL robots meet, and so most of
Table III.  Instead of a few hand-picked candidates, every unordered pair of free cells is
screened (both robots' cells; each goal is the other's start), on the map's own IL and JSAL
rows only (CL's and IDL's rows choose nothing):

1. **The screen** (:func:`screen_grids`): one grid file per map and base reading,
   ``data/sweep/cells-<base>-<MAP>.toml``, every pair (``robot_cells.<MAP> = "pairs"``) at
   the full episode count (10,000 episodes, the last 2,000 averaged) and
   :data:`SCREEN_RUNS` runs.  The bases (:data:`BASES`) are the first identification's
   reading and the best reading of the pooled baseline screen (:func:`best_of_pool`: the
   lowest mean rank over the three uncapped objectives of
   :mod:`coordlearn.experiment.multiverse`).  Each base is written out as the literal reading
   with a ``[fixed]`` table, so that the files keep their meaning when the named
   ``identified`` reading changes.
2. **Scores** (:func:`pair_scores`): each pair under ``mean_z``, ``pooled_z`` and
   ``worst_row`` on its map's two baseline rows (6 values: Reward, Collision, Step).

Usage::

    python -m coordlearn.experiment.robot_cells grids
    for f in data/sweep/cells-*-*.toml; do
        coordlearn sweep $f --out data/sweep/$(basename $f .toml) --jobs 2
    done
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coordlearn.experiment import multiverse as mv
from coordlearn.experiment.grid_readings import list_grid_text, toml_value
from coordlearn.experiment.manifest import verify
from coordlearn.experiment.plausible import pooled, readings_of, scored
from coordlearn.experiment.readings import LITERAL, Reading, resolve
from coordlearn.experiment.run_keys import reading_id
from coordlearn.paths import data_dir

#: The maps whose robot cells are a reconstruction.
MAPS = ("MIT", "PTG", "CIT", "SUNY")
#: Runs per pair in the screen: the screen only ranks the pairs, and five runs already put
#: the run-to-run spread of a cell's mean below the gaps between most pairs' scores; the best
#: pairs are re-run at the paper's 25 runs (and under a second seed) before anything is
#: chosen.
SCREEN_RUNS = 5
#: The paper's episode count and window.
EPISODES, WINDOW = 10_000, 2_000
#: The base readings of the screen: the first identification's reading, and the best reading
#: of the pooled baseline screen (by :func:`best_of_pool`).
BASES = ("identified", "best")
#: The best pairs per map and base that are re-run at the paper's 25 runs under seed 0
#: (``cells-rerun``) and under a second master seed (``cells-noise``).
TOP = 20
RUNS = 25
NOISE_SEED = 1
RERUN, NOISE = "cells-rerun", "cells-noise"
#: The least number of plausible pairs per map and base (a rule of this reproduction).
MIN_CELLS = 5
#: The rebuilt plausible set: each reading of the multiverse's plausible set
#: (``data/sweep/plausible``) with :data:`ASSIGNMENTS` draws of the four maps' robot cells
#: from their plausible pairs, on all 45 cells at the full protocol.
REBUILT = "plausible-cells"
ASSIGNMENTS = 5
SET_SEED = 0


class CellsError(ValueError):
    """A screen or re-run is missing or incomplete (one line, naming the command)."""


def mean_rank_order(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` (scores and ranks per reading, :func:`multiverse.scores`) with its mean
    rank over the three objectives (``mean_rank``), best first: the one rule by which this
    reproduction names a best reading (ties: the lower ``mean_z``, then the name or id)."""
    ranks = [f"rank_{o.key}" for o in mv.OBJECTIVES]
    out = table.assign(mean_rank=table[ranks].mean(axis=1))
    by = ["mean_rank", "mean_z"] + (["name"] if "name" in out else ["reading_id"])
    return out.sort_values(by, kind="mergesort").reset_index(drop=True)


def best_of_pool() -> tuple[Reading, pd.Series]:
    """The best reading of the pooled baseline screens (the 320 readings of
    :data:`coordlearn.experiment.plausible.SCREENS`) by the mean-rank rule, and its row."""
    readings, summary = pooled()
    table = mean_rank_order(scored(readings, summary))
    row = table.iloc[0]
    (reading,) = readings_of(readings, [str(row["reading_id"])])
    return reading, row


def base_reading(base: str) -> Reading:
    """A base of the screen by its name in :data:`BASES`."""
    if base == "identified":  # the screen ran around the first identification
        from coordlearn.experiment.readings import FIRST_IDENTIFIED

        return FIRST_IDENTIFIED
    if base == "best":
        return best_of_pool()[0]
    raise CellsError(f"unknown base {base!r}; choose from {', '.join(BASES)}")


def fixed_table(reading: Reading, skip: Sequence[str] = ()) -> list[str]:
    """The ``[fixed]`` lines that make the literal reading ``reading`` (its departures as
    ``group.name`` keys, robot and blocked cells as ``<field>.<MAP>``), leaving out the map
    fields of the domains in ``skip``."""
    lines = ["[fixed]"]
    literal = LITERAL.fields()
    for key, value in reading.fields().items():
        if key in ("robot_cells", "blocked_cells"):
            continue
        if value != literal[key]:
            invented = "  # an invented rule" if resolve(key).invented else ""
            lines.append(f'"{key}" = {toml_value(value)}{invented}')
    for dom, pair in sorted(reading.robot_cells.items()):
        if dom not in skip:
            lines.append(f'"robot_cells.{dom}" = {toml_value([list(c) for c in pair])}')
    for dom, cells in sorted(reading.blocked_cells.items()):
        if dom not in skip:
            lines.append(f'"blocked_cells.{dom}" = {toml_value([list(c) for c in cells])}')
    return lines


def screen_grid(base: str, domain: str, reading: Reading, note: str = "") -> str:
    """The grid file of the screen of ``domain``'s robot cells around ``reading``."""
    name = f"cells-{base}-{domain}"
    comment = [
        f"The exhaustive screen of {domain}'s robot cells around the {base} base reading{note}:",
        "every unordered pair of free cells (robot 1's and robot 2's start; each goal is the",
        f"other's start), IL and JSAL, {SCREEN_RUNS} runs x {EPISODES:,} episodes (the last "
        f"{WINDOW:,} averaged).",
        "Written by: python -m coordlearn.experiment.robot_cells grids",
        f"  coordlearn sweep data/sweep/{name}.toml --out data/sweep/{name} --jobs 2",
    ]
    lines = [f"# {line}".rstrip() for line in comment]
    lines += [
        f'domains = ["{domain}"]',
        'approaches = ["IL", "JSAL"]',
        f"runs = {SCREEN_RUNS}",
        f"episodes = {EPISODES}",
        f"window = {WINDOW}",
        "seed = 0",
        'base = "literal"',
        'mode = "grid"',
        "",
        *fixed_table(reading, skip=[domain]),
        "",
        "[factors]",
        f'"robot_cells.{domain}" = "pairs"',
    ]
    return "\n".join(lines) + "\n"


def screen_grids(bases: Sequence[str] = BASES) -> dict[str, str]:
    """Every screen grid file (``cells-<base>-<MAP>``: its text)."""
    out: dict[str, str] = {}
    for base in bases:
        reading = base_reading(base)
        note = ""
        if base == "best":
            _, row = best_of_pool()
            note = f" ({row['label']} of the pooled screen, mean rank {row['mean_rank']:.2f})"
        for domain in MAPS:
            out[f"cells-{base}-{domain}"] = screen_grid(base, domain, reading, note)
    return out


def sweep_folder(name: str) -> Path:
    """``data/sweep/<name>``."""
    return data_dir() / "sweep" / name


def complete_folder(name: str) -> Path:
    """The committed sweep ``data/sweep/<name>``, or CellsError naming the command."""
    folder = sweep_folder(name)
    if not (folder / "summary.csv").exists():
        raise CellsError(
            f"{folder} is not complete (no summary.csv); run: coordlearn sweep "
            f"data/sweep/{name}.toml --out data/sweep/{name} --jobs 2"
        )
    try:  # every file as its manifest names it
        verify(folder)
    except ValueError as exc:
        raise CellsError(str(exc)) from None
    return folder


def pair_scores(summary: pd.DataFrame, readings: pd.DataFrame, domain: str) -> pd.DataFrame:
    """Per reading of a screen (one robot-cell pair of ``domain``), its pair and its scores
    and ranks on ``domain``'s IL and JSAL rows, best first by the mean-rank rule."""
    table = mv.scores(mv.misfits(summary[summary["domain"] == domain]))
    cells = readings.set_index("reading_id")["robot_cells"].map(lambda text: _pair(text, domain))
    table = table.assign(pair=table["reading_id"].map(cells))
    return mean_rank_order(table)


def _pair(text: Any, domain: str) -> tuple[tuple[int, int], tuple[int, int]] | None:
    import json

    from coordlearn.env.domains import load_domain

    cells = json.loads(text) if isinstance(text, str) and text.strip() else {}
    pair = cells.get(domain)
    if pair is None:  # the map file's own pair
        dom = load_domain(domain)
        a, b = (tuple(int(x) for x in dom.coords[s]) for s in dom.starts)
        return ((a[0], a[1]), (b[0], b[1]))
    return ((int(pair[0][0]), int(pair[0][1])), (int(pair[1][0]), int(pair[1][1])))


def screen_name(base: str, domain: str) -> str:
    """The screen's folder (and grid file) name, ``cells-<base>-<MAP>``."""
    return f"cells-{base}-{domain}"


def screen(base: str, domain: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """A complete screen's scores per pair (best first, :func:`pair_scores`) and its
    ``readings.csv``."""
    readings, summary = _read(screen_name(base, domain))
    return pair_scores(summary, readings, domain), readings


def _read(name: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    # a complete sweep's readings.csv and summary.csv, the reading ids as text
    folder = complete_folder(name)
    readings = pd.read_csv(
        folder / "readings.csv", keep_default_na=False, dtype={"reading_id": str}
    )
    return readings, pd.read_csv(folder / "summary.csv", dtype={"reading_id": str})


def top_readings(top: int = TOP) -> list[tuple[str, str, Reading]]:
    """(base, map, reading) of the ``top`` best pairs per map and base of the screens, by
    the mean-rank rule."""
    out = []
    for base in BASES:
        for domain in MAPS:
            table, readings = screen(base, domain)
            ids = table["reading_id"].head(top).tolist()
            out += [(base, domain, r) for r in readings_of(readings, ids)]
    return out


def rerun_grid(seed: int) -> str:
    """The ``list`` grid of the best pairs at the paper's 25 runs, under master ``seed``
    (0: ``cells-rerun``; :data:`NOISE_SEED`: ``cells-noise``)."""
    chosen = top_readings()
    # (a base's own pair can be among the best of two maps: the same reading, run once)
    unique = list({reading_id(r): r for _, _, r in chosen}.values())
    name = RERUN if seed == 0 else NOISE
    comment = (
        f"The robot-cell study's re-run: the {TOP} best pairs of each map and base of the\n"
        f"screens (by mean rank over the three objectives), {len(unique)} readings, at the\n"
        f"paper's {RUNS} runs under master seed {seed}"
        + (" (the second seed: the scores' noise)" if seed else "")
        + ".\nWritten by: python -m coordlearn.experiment.robot_cells rerun\n"
        f"  coordlearn sweep data/sweep/{name}.toml --out data/sweep/{name} --jobs 2"
    )
    return list_grid_text(
        unique,
        base="literal",
        domains=MAPS,
        approaches=mv.BASELINES,
        runs=RUNS,
        episodes=EPISODES,
        window=WINDOW,
        seed=seed,
        comment=comment,
    )


def rerun_scores(seed: int = 0) -> pd.DataFrame:
    """Per re-run pair (base, map, reading id, pair): its scores on its own map's two
    baseline rows at 25 runs under master ``seed``."""
    readings, summary = _read(RERUN if seed == 0 else NOISE)
    rows = []
    for base, domain, reading in top_readings():
        rid = reading_id(reading)
        table = pair_scores(summary[summary["reading_id"] == rid], readings, domain)
        rows.append(table.assign(base=base, domain=domain))
    out = pd.concat(rows, ignore_index=True)
    return out[["base", "domain", "reading_id", "pair", *(o.key for o in mv.OBJECTIVES)]]


def _ranked(group: pd.DataFrame) -> pd.DataFrame:
    table = group.copy()
    for o in mv.OBJECTIVES:
        table[f"rank_{o.key}"] = table[o.key].rank(method="min").astype(int)
    return mean_rank_order(table)


def cell_noise() -> pd.DataFrame:
    """Per map and base, each objective's noise: the change of a re-run pair's score
    between the two master seeds that nine pairs in ten stay within (as
    :func:`multiverse.score_noise` for readings)."""
    first, second = rerun_scores(0), rerun_scores(NOISE_SEED)
    rows = []
    for (base, domain), g in first.groupby(["base", "domain"], sort=False):
        other = second[(second["base"] == base) & (second["domain"] == domain)]
        noise = mv.score_noise(g, other)
        rows.append({"base": base, "domain": domain, **noise})
    return pd.DataFrame(rows)


def plausible_cells(minimum: int = MIN_CELLS) -> pd.DataFrame:
    """Per map and base, the plausible pairs: every re-run pair within each objective's
    noise of the best (at 25 runs, seed 0), in the mean-rank order, filled up to
    ``minimum`` pairs with the next ones by worst rank over the objectives (a rule of this
    reproduction; ``strict`` marks the pairs within the noise)."""
    scores = rerun_scores(0)
    noise = cell_noise().set_index(["base", "domain"])
    parts = []
    for (base, domain), g in scores.groupby(["base", "domain"], sort=False):
        table = _ranked(g)
        within = np.ones(len(table), dtype=bool)
        for o in mv.OBJECTIVES:
            gap = table[o.key] - table[o.key].min()
            within &= (gap <= noise.loc[(base, domain), o.key]).to_numpy()
        worst = table[[f"rank_{o.key}" for o in mv.OBJECTIVES]].max(axis=1)
        table = table.assign(strict=within, worst_rank=worst)
        ordered = table.sort_values(["worst_rank", "mean_rank", "mean_z"], kind="mergesort")
        keep = list(table.index[within])
        for i in ordered.index:
            if len(keep) >= minimum:
                break
            if i not in keep:
                keep.append(i)
        parts.append(table.loc[sorted(keep)])
    return pd.concat(parts, ignore_index=True)


def plausible_pairs() -> dict[str, list[tuple[tuple[int, int], tuple[int, int]]]]:
    """Per map, its plausible pairs under either base (:func:`plausible_cells`): the
    identified base's in their order, then the best base's that are new."""
    cells = plausible_cells()
    out: dict[str, list[tuple[tuple[int, int], tuple[int, int]]]] = {}
    for domain in MAPS:
        for base in BASES:
            mine = cells[(cells["base"] == base) & (cells["domain"] == domain)]
            for pair in mine["pair"]:
                if pair not in out.setdefault(domain, []):
                    out[domain].append(pair)
    return out


def rebuilt_readings() -> list[Reading]:
    """The rebuilt plausible set: each reading of the multiverse's plausible set, once per
    draw ``j`` of :data:`ASSIGNMENTS`, with the four maps' robot cells drawn from their
    plausible pairs (:func:`plausible_pairs`): for reading ``i`` and map ``m`` a seeded
    permutation of the map's pairs, of which draw ``j`` takes the ``j``-th, so that a reading
    meets a different pair of every map in each draw."""
    pairs = plausible_pairs()
    readings, _ = _read("plausible")
    out = []
    for i, base in enumerate(readings_of(readings, readings["reading_id"].tolist())):
        perms = {
            m: np.random.default_rng([SET_SEED, i, k]).permutation(len(pairs[m]))
            for k, m in enumerate(MAPS)
        }
        for j in range(ASSIGNMENTS):
            cells = dict(base.robot_cells)
            for m in MAPS:
                cells[m] = pairs[m][int(perms[m][j % len(pairs[m])])]
            out.append(base.replace(name=f"plausible-{i + 1:02d}/cells-{j + 1}", robot_cells=cells))
    return out


def rebuilt_grid() -> str:
    """The ``list`` grid of the rebuilt plausible set on all 45 cells (seed 0)."""
    from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS
    from coordlearn.learners import approach_names

    readings = rebuilt_readings()
    pairs = plausible_pairs()
    comment = (
        f"The multiverse's plausible set rebuilt with the robot-cell study: each of the\n"
        f"plausible set's readings (data/sweep/plausible) {ASSIGNMENTS} times, with the robot\n"
        "cells of MIT, PTG, CIT and SUNY drawn from their plausible pairs ("
        + ", ".join(f"{m} {len(pairs[m])}" for m in MAPS)
        + f");\n{len(readings)} readings on all 45 cells at the paper's protocol.\n"
        "Written by: python -m coordlearn.experiment.robot_cells set\n"
        f"  coordlearn sweep data/sweep/{REBUILT}.toml --out data/sweep/{REBUILT} --jobs 2"
    )
    return list_grid_text(
        readings,
        base="literal",
        domains=SMALL_DOMAINS + LARGE_DOMAINS,
        approaches=approach_names(),
        runs=RUNS,
        episodes=EPISODES,
        window=WINDOW,
        seed=0,
        comment=comment,
        reuse=["plausible", RERUN, "tables-identified", "tables-literal"],
    )


def rebuilt_scores() -> pd.DataFrame:
    """Every reading of the rebuilt plausible set scored on the 18 IL and JSAL rows under
    the three objectives, best first by the mean-rank rule (with the reading's name)."""
    readings, summary = _read(REBUILT)
    table = mv.scores(mv.misfits(summary))
    table = table.merge(readings[["reading_id", "name"]], on="reading_id")
    return mean_rank_order(table)


def identified_choice() -> tuple[Reading, pd.Series]:
    """The second identification: the best reading of the rebuilt plausible set by the
    mean-rank rule over the three uncapped objectives (its robot cells from the study's
    plausible pairs), and its row of scores.  :data:`coordlearn.experiment.readings.IDENTIFIED`
    is this reading (``tests/test_readings.py`` checks it)."""
    readings, _ = _read(REBUILT)
    row = rebuilt_scores().iloc[0]
    (reading,) = readings_of(readings, [str(row["reading_id"])])
    return reading, row


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m coordlearn.experiment.robot_cells",
        description="write the grid files of the robot-cell study",
    )
    ap.add_argument("step", choices=("grids", "rerun", "set"))
    args = ap.parse_args(argv)
    try:
        if args.step == "grids":
            files = screen_grids()
        elif args.step == "rerun":
            files = {RERUN: rerun_grid(0), NOISE: rerun_grid(NOISE_SEED)}
        else:
            files = {REBUILT: rebuilt_grid()}
    except (CellsError, ValueError) as exc:
        print(f"coordlearn: error: {exc}", file=sys.stderr)
        return 2
    for name, text in files.items():
        path = sweep_folder(f"{name}.toml")
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
