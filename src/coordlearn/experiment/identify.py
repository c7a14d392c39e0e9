"""The identification study: which reading of the open semantics fits the paper's baselines?

IL and JSAL are standard algorithms, so their 18 rows of Tables II and III are evidence
about the environment the paper ran, not about the new method.  The study runs a grid of
physically motivated readings of the open points (the reproduction notes, ``book/notes.md``,
sections 1 and 5), each at the full protocol (25 runs x 10,000 episodes) on all nine maps, and
scores every reading against the IL and JSAL rows only.  CL's and IDL's rows are never read.

**Score.**  For each of the 18 rows and each of the columns Reward, Collision and Step,

    z = |ours - paper| / max(ci_paper, floor)

the difference in units of the paper's 95% half-width, with floors 0.1 (Reward), 0.01
(Collision) and 0.1 (Step) for rows whose intervals print as 0.00.  Only the paper's interval
is the unit, so that a reading whose own runs scatter widely is not rewarded for it.  A row
without a single successful episode (Step undefined) counts as z = 10, and every z is capped
at 10 so that one hopeless row cannot outweigh the rest.  The score is the mean
of the 54 capped z values (lower is better); ``fits`` counts the values with z <= 2.

**Stages.**  ``grid``: one point at a time is changed from a base reading (the notes'
best), plus the literal reading; then, from the best of those, each other change that also
beat the base is added, one at a time (one more step of coordinate descent).  ``cells``:
under the best reading, other start cells for the four maps whose robot cells are a
reconstruction (MIT, PTG, CIT, SUNY), among pairs of dead-end cells whose shortest path fits
the IL Step column, scored on that map's IL and JSAL rows only.

Results go to ``data/identification/``: ``runs.csv`` (every run), ``readings.csv`` (one row
per reading with its fields and score), ``rows.csv`` (per reading and row, ours beside the
paper's with the z values) and ``cells.csv`` (the robot-cell candidates).  Runs already in
``runs.csv`` are reused, so an interrupted study resumes where it stopped.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from coordlearn.env.config import DynamicsConfig
from coordlearn.env.domains import DOMAIN_NAMES
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.executors import run_tasks
from coordlearn.experiment.manifest import (
    MANIFEST_FILE,
    STUDY_ONLY_FILES,
    commit,
    verified,
    verify,
)
from coordlearn.experiment.metrics import summarise_frame
from coordlearn.experiment.readings import LITERAL, Reading, reading_from_row
from coordlearn.experiment.reporting import check_writable, csv_bytes, paper_tables
from coordlearn.experiment.run_keys import run_key
from coordlearn.experiment.run_rows import run_row
from coordlearn.experiment.task import RunSummary, make_tasks
from coordlearn.params import Parameters
from coordlearn.paths import identification_dir

BASELINES = ("IL", "JSAL")
RECONSTRUCTED_CELLS = ("MIT", "PTG", "CIT", "SUNY")
Z_CAP = 10.0
FLOORS = {"reward": 0.1, "collision_fraction": 0.01, "steps": 0.1}
CI = {"reward": "reward_ci95", "collision_fraction": "collision_ci95", "steps": "steps_ci95"}

#: The base of the one-at-a-time grid: the best reading of the notes' first search.
BASE = LITERAL.dynamics.replace(
    initial_q=5.0,
    swap_is_collision=False,
    collision_update="bootstrap_next",
    jsal_exploration="per_robot",
    step_metric="mean",
)


@dataclass(frozen=True)
class Candidate:
    """One reading of the grid."""

    name: str
    dynamics: DynamicsConfig
    robot_cells: dict[str, tuple[tuple[int, int], tuple[int, int]]] = field(default_factory=dict)

    def reading(self) -> Reading:
        return Reading(self.name, self.dynamics, dict(self.robot_cells))


def grid_candidates() -> list[Candidate]:
    """The literal reading, the base, and every one-at-a-time change from the base."""
    out = [Candidate("literal", LITERAL.dynamics), Candidate("base", BASE)]
    for q0 in (0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0):
        out.append(Candidate(f"initial_q={q0:g}", BASE.replace(initial_q=q0)))
    for mode in ("terminal", "bootstrap_start", "none"):
        out.append(Candidate(f"collision_update={mode}", BASE.replace(collision_update=mode)))
    out.append(Candidate("swap_is_collision", BASE.replace(swap_is_collision=True)))
    out.append(Candidate("arrived_stays", BASE.replace(arrived_leaves=False)))
    out.append(Candidate("collision_restarts", BASE.replace(collision_ends_episode=False)))
    for cap in (250, 500):
        out.append(Candidate(f"step_cap={cap}", BASE.replace(step_cap=cap)))
    out.append(Candidate("ties_first_NESW", BASE.replace(tie_break="first")))
    out.append(Candidate("ties_first_ESWN", BASE.replace(tie_break="first", action_order="ESWN")))
    out.append(Candidate("jsal_joint_exploration", BASE.replace(jsal_exploration="joint")))
    out.append(Candidate("jsal_arrived_fixed", BASE.replace(jsal_arrived="fixed")))
    out.append(Candidate("step_max", BASE.replace(step_metric="max")))
    for cost in (0.05, 0.2):
        out.append(
            Candidate(
                f"move_cost={cost:g},initial_q=0", BASE.replace(move_cost=cost, initial_q=0.0)
            )
        )
    out.append(Candidate("move_cost=0.05", BASE.replace(move_cost=0.05)))
    # Q(lambda) baselines, a checked negative of the notes (section 5)
    out.append(Candidate("q_lambda", BASE.replace(baseline_trace=True)))
    out.append(Candidate("q_lambda,initial_q=0", BASE.replace(baseline_trace=True, initial_q=0.0)))
    return out


def score_rows(ours: pd.DataFrame, paper: pd.DataFrame | None = None) -> pd.DataFrame:
    """Ours beside the paper's IL and JSAL rows, with a z value per column (see module doc)."""
    paper = paper_tables() if paper is None else paper
    paper = paper[paper["approach"].isin(BASELINES)]
    merged = paper.merge(ours, on=["domain", "approach"], how="left", suffixes=("_paper", ""))
    for col, floor in FLOORS.items():
        unit = np.maximum(merged[f"{CI[col]}_paper"], floor)
        z = (merged[col] - merged[f"{col}_paper"]).abs() / unit
        merged[f"z_{col}"] = z.fillna(Z_CAP).clip(upper=Z_CAP)
    return merged


def reading_score(scored: pd.DataFrame) -> tuple[float, int]:
    """(mean capped z, number of z values <= 2) over the scored rows."""
    z = scored[[f"z_{c}" for c in FLOORS]].to_numpy()
    return float(z.mean()), int((z <= 2).sum())


class Study:
    """Runs candidates at the full protocol, reusing runs already stored in ``runs.csv``."""

    RUN_COLUMNS = [
        "key",
        "candidate",
        "domain",
        "approach",
        "run",
        "reward",
        "collision_fraction",
        "steps_max",
        "steps_mean",
        "arrived_fraction",
    ]

    def __init__(self, out: str | Path, params: Parameters, seed: int, jobs: int) -> None:
        self.out = check_writable(out)
        self.params, self.seed, self.jobs = params, seed, jobs
        # a resumed study trusts only runs its manifest proves (a folder of tables without
        # one is refused: certify it with the manifest's seal, or start anew)
        verify(self.out, rebuild=f"coordlearn identify --out {self.out} (into a new folder)")
        path = self.out / "runs.csv"
        self.runs = (
            read_study_table(self.out, "runs.csv", self.RUN_COLUMNS)
            if path.exists()
            else pd.DataFrame(columns=self.RUN_COLUMNS)
        )

    def evaluate(self, cand: Candidate, domains: tuple[str, ...] = DOMAIN_NAMES) -> pd.DataFrame:
        """The per-run table of ``cand`` on ``domains`` (IL and JSAL), running what is missing.

        The runs of a cell are stored under the sweeps' run key
        (:func:`~coordlearn.experiment.run_keys.run_key`), which names what determines their
        numbers, so that a run is reused exactly when it would come out the same."""
        reading = cand.reading()
        keys = {
            (d, a): run_key(reading, d, a, self.params, self.seed)
            for d in domains
            for a in BASELINES
        }
        stored = set(self.runs["key"])
        missing = [d for d in domains if any(keys[d, a] not in stored for a in BASELINES)]
        if missing:
            tasks = make_tasks(
                missing,
                BASELINES,
                reading,
                self.params,
                self.seed,
                samples=0,
                curve_bin=self.params.episodes,
            )
            with tqdm(
                total=len(tasks),
                desc=cand.name,
                unit="run",
                file=sys.stderr,
                dynamic_ncols=True,
                leave=False,
            ) as bar:

                def tick(_: RunSummary) -> None:
                    bar.update()

                results = run_tasks(tasks, self.jobs, tick)
            new = pd.DataFrame(
                [
                    {"key": keys[r.domain, r.approach], "candidate": cand.name, **run_row(r)}
                    for r in results
                    if keys[r.domain, r.approach] not in stored
                ],
                columns=self.RUN_COLUMNS,
            )
            runs = pd.concat([self.runs, new], ignore_index=True) if len(self.runs) else new
            save_study_table(self.out, "runs.csv", runs)
            # score from what is stored (6 significant digits), not from the unrounded runs
            # in memory: a resumed study then gives the same scores as one run in one go
            self.runs = read_study_table(self.out, "runs.csv", self.RUN_COLUMNS)
        return self.runs[self.runs["key"].isin(list(keys.values()))]

    def score(self, cand: Candidate, domains: tuple[str, ...] = DOMAIN_NAMES) -> pd.DataFrame:
        summary = summarise_frame(
            self.evaluate(cand, domains), steps=f"steps_{cand.dynamics.step_metric}"
        )
        paper = paper_tables()
        scored = score_rows(summary, paper[paper["domain"].isin(domains)])
        scored.insert(0, "candidate", cand.name)
        return scored


def _config_row(cand: Candidate) -> dict[str, object]:
    row: dict[str, object] = {"candidate": cand.name}
    row.update(asdict(cand.dynamics))
    row["robot_cells"] = json.dumps(cand.robot_cells, sort_keys=True) if cand.robot_cells else ""
    return row


def second_round(scores: pd.DataFrame, candidates: list[Candidate]) -> list[Candidate]:
    """Coordinate descent, one more step: from the best one-at-a-time reading, add each other
    single change that also beat the base, one at a time."""
    by_name = {c.name: c for c in candidates}
    base_score = float(scores.loc[scores["candidate"] == "base", "score"].iloc[0])
    ranked = scores[~scores["candidate"].isin(["literal", "base"])].sort_values("score")
    better = [n for n, sc in zip(ranked["candidate"], ranked["score"]) if sc < base_score]
    if not better:
        return []
    first = by_name[better[0]]
    out = []
    for name in better[1:]:
        diff = BASE.differences(by_name[name].dynamics)
        if set(diff) & set(BASE.differences(first.dynamics)):
            continue  # the same axis as the first change: not a combination
        out.append(
            Candidate(
                f"{first.name}+{name}",
                first.dynamics.replace(**{k: v for k, (_, v) in diff.items()}),
            )
        )
    return out


def best_dynamics(readings_csv: str | Path) -> DynamicsConfig:
    """The dynamics of the best-scoring reading in a ``readings.csv``."""
    table = pd.read_csv(readings_csv, keep_default_na=False)
    return reading_from_row(table.sort_values("score").iloc[0].to_dict()).dynamics


def dead_end_pairs(
    name: str, reading: Reading, limit: int = 12
) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """Pairs of dead-end cells whose shortest path is closest to the path length implied by
    the paper's IL Step column (Step ~ 0.9 + 1.35 x path on the maps with known robot cells)."""
    dom = reading.domain(name)
    paper = paper_tables()
    step_il = float(paper[(paper["domain"] == name) & (paper["approach"] == "IL")]["steps"].iloc[0])
    target = (step_il - 0.9) / 1.35
    degree = np.array([len({int(t) for t in dom.moves[s] if t != s}) for s in range(dom.n_cells)])
    ends = np.flatnonzero(degree == 1)
    dist = dom.distances
    pairs = [
        (abs(dist[a, b] - target), int(a), int(b))
        for i, a in enumerate(ends)
        for b in ends[i + 1 :]
    ]
    pairs.sort()

    def rc(s: int) -> tuple[int, int]:
        return int(dom.coords[s, 0]), int(dom.coords[s, 1])

    out = [(rc(a), rc(b)) for _, a, b in pairs[:limit]]
    current = (rc(dom.starts[0]), rc(dom.starts[1]))
    if current not in out and (current[1], current[0]) not in out:
        out.insert(0, current)
    return out


#: What the study's folder holds (``coordlearn identify`` refuses a folder holding others).
STUDY_FILES = ("runs.csv", "readings.csv", *STUDY_ONLY_FILES, MANIFEST_FILE)


def save_study_table(folder: Path, name: str, frame: pd.DataFrame) -> None:
    """Write one table of the study into ``folder`` with the folder's manifest, in one
    atomic step (:func:`~coordlearn.experiment.manifest.commit`): the other tables stay as
    they were, and an interrupted write leaves the old set."""
    commit(folder, {name: csv_bytes(frame, name)})


def read_study_table(
    folder: Path, name: str, columns: Sequence[str] = (), **read: Any
) -> pd.DataFrame:
    """The study's table ``name`` in ``folder`` (read with ``read``, pandas' keywords), with
    the columns it must have; SweepError naming the file (one line) when it is missing,
    empty, unreadable or lacks a column.  The caller has checked the manifest."""
    path = folder / name
    again = f"run: coordlearn identify --out {folder}"
    try:
        table = pd.read_csv(path, **read)
    except FileNotFoundError:
        raise SweepError(f"{path}: no such file; {again}") from None
    except pd.errors.EmptyDataError:
        raise SweepError(f"{path}: empty; {again}") from None
    except (ValueError, UnicodeDecodeError, OSError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SweepError(f"{path}: {first}; {again}") from None
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise SweepError(f"{path}: no column {', '.join(missing)}; {again}")
    return table


def run_study(
    out: str | Path = "data/identification",
    *,
    runs: int = 25,
    episodes: int = 10_000,
    seed: int = 0,
    jobs: int = 1,
    stage: str = "all",
) -> pd.DataFrame:
    """Run the grid (and the robot-cell stage); write the CSVs; return the readings table."""
    params = Parameters().replace(runs=runs, episodes=episodes)
    study = Study(out, params, seed, jobs)
    paper_rows = []
    readings = []
    candidates = grid_candidates()
    if stage in ("all", "grid"):
        for cand in tqdm(
            candidates, desc="readings", unit="reading", file=sys.stderr, dynamic_ncols=True
        ):
            scored = study.score(cand)
            score, fits = reading_score(scored)
            readings.append({**_config_row(cand), "score": score, "fits": fits})
            paper_rows.append(scored)
        for cand in second_round(pd.DataFrame(readings), candidates):
            scored = study.score(cand)
            score, fits = reading_score(scored)
            readings.append({**_config_row(cand), "score": score, "fits": fits})
            paper_rows.append(scored)
        table = pd.DataFrame(readings)
        save_study_table(study.out, "readings.csv", table)
        save_study_table(study.out, "rows.csv", pd.concat(paper_rows, ignore_index=True))
    if stage in ("all", "cells"):
        table = read_study_table(study.out, "readings.csv", ("candidate", "score"))
        if table.empty:
            raise SweepError(
                f"{study.out / 'readings.csv'}: no candidates; run: coordlearn identify "
                f"--stage grid --out {study.out}"
            )
        best = best_dynamics(study.out / "readings.csv")
        base_reading = Reading("best", best)
        cell_rows = []
        for name in RECONSTRUCTED_CELLS:
            for pair in dead_end_pairs(name, base_reading):
                cand = Candidate(f"{name}:{pair[0]}-{pair[1]}", best, {name: pair})
                scored = study.score(cand, (name,))
                score, fits = reading_score(scored)
                dom = base_reading.domain(name)
                a, b = dom.cell(*pair[0]), dom.cell(*pair[1])
                cell_rows.append(
                    {
                        "domain": name,
                        "robot1": f"{pair[0]}",
                        "robot2": f"{pair[1]}",
                        "shortest_path": int(dom.distances[a, b]),
                        "map_file_pair": pair
                        == (tuple(dom.coords[dom.starts[0]]), tuple(dom.coords[dom.starts[1]])),
                        "score": score,
                        "fits": fits,
                        **{
                            f"{ap}_{c}": float(scored.loc[scored["approach"] == ap, c].iloc[0])
                            for ap in BASELINES
                            for c in FLOORS
                        },
                    }
                )
        save_study_table(study.out, "cells.csv", pd.DataFrame(cell_rows))
    path = study.out / "readings.csv"
    return pd.read_csv(path) if path.exists() else pd.DataFrame()


# ----------------------------------------------------------------------- reading the study's tables

#: The z columns of ``rows.csv``, one per scored column of Tables II and III.
Z_COLUMNS = ("z_reward", "z_collision_fraction", "z_steps")


def load_identification(table: str, folder: str | Path | None = None) -> pd.DataFrame:
    """``readings``, ``rows``, ``cells`` or ``runs`` of the identification study (by default
    the committed one)."""
    where = verified(Path(folder or identification_dir()))  # as its manifest proves it
    return read_study_table(where, f"{table}.csv", keep_default_na=False, na_values=[""])


def candidate_of(readings: pd.DataFrame, dynamics: DynamicsConfig) -> str:
    """The name of the study's candidate whose fields equal ``dynamics``."""
    for _, row in readings.iterrows():
        if reading_from_row(row.to_dict()).dynamics == dynamics:
            return str(row["candidate"])
    raise KeyError("no candidate of the study has these dynamics")


def near_best(readings: pd.DataFrame, margin: float) -> pd.DataFrame:
    """The candidates whose score is within ``margin`` of the best, best first."""
    ranked = readings.sort_values("score")
    best = float(ranked["score"].iloc[0])
    return ranked[ranked["score"] <= best + margin]


def row_z(rows: pd.DataFrame, candidates: dict[str, str]) -> pd.DataFrame:
    """Per IL/JSAL row: the z of each column under each named candidate (label -> candidate)."""
    out: pd.DataFrame | None = None
    for label, cand in candidates.items():
        part = rows[rows["candidate"] == cand][["domain", "approach", *Z_COLUMNS]]
        part = part.rename(
            columns={c: f"{label} {c[2:].replace('_fraction', '')}" for c in Z_COLUMNS}
        )
        out = part if out is None else out.merge(part, on=["domain", "approach"])
    if out is None:
        raise ValueError("row_z needs at least one candidate")
    return out.reset_index(drop=True)


def unfit_rows(rows: pd.DataFrame, threshold: float = 2.0) -> pd.DataFrame:
    """Per row and column: the best z over all candidates, the candidate reaching it and how
    many candidates fit (z <= 2); only the cells whose best z stays above ``threshold``."""
    long = rows.melt(
        id_vars=["candidate", "domain", "approach"],
        value_vars=list(Z_COLUMNS),
        var_name="column",
        value_name="z",
    )
    out = []
    for (d, a, c), g in long.groupby(["domain", "approach", "column"], sort=False):
        i = g["z"].idxmin()
        out.append(
            {
                "domain": d,
                "approach": a,
                "column": c[2:].replace("_fraction", ""),
                "best z": float(g.loc[i, "z"]),
                "best candidate": g.loc[i, "candidate"],
                "candidates fitting": int((g["z"] <= 2).sum()),
            }
        )
    table = pd.DataFrame(out)
    return (
        table[table["best z"] > threshold]
        .sort_values("best z", ascending=False)
        .reset_index(drop=True)
    )


#: The second identification's file: the reading that ``IDENTIFIED`` names, with its scores.
IDENTIFIED_FILE = "identified.csv"


def write_identified(out: str | Path) -> pd.DataFrame:
    """The second identification (after the robot-cell study): the best reading of the
    rebuilt plausible set on the 18 IL and JSAL rows by the mean-rank rule over the three
    uncapped objectives (:func:`coordlearn.experiment.robot_cells.identified_choice`),
    written to ``out/identified.csv`` as one row of its fields and scores."""
    from coordlearn.experiment.robot_cells import identified_choice

    reading, row = identified_choice()
    scores = {k: row[k] for k in row.index if k not in ("name", "reading_id")}
    table = pd.DataFrame([{"reading_id": row["reading_id"], **reading.fields(), **scores}])
    folder = check_writable(out)
    verify(folder)  # the other tables are kept as they are: they must be whole
    save_study_table(folder, IDENTIFIED_FILE, table)
    return table


def main(args) -> int:
    """``coordlearn identify``: run the study and print the readings, best first."""
    if args.stage == "pool":
        table = write_identified(args.out)
        print(table.T.to_string(header=False))
        print(f"wrote {Path(args.out) / IDENTIFIED_FILE}", file=sys.stderr)
        return 0
    table = run_study(
        args.out,
        runs=args.runs,
        episodes=args.episodes,
        seed=args.seed,
        jobs=args.jobs,
        stage=args.stage,
    )
    if len(table):
        cols = ["candidate", "score", "fits"]
        print(table.sort_values("score")[cols].to_string(index=False))
    print(f"wrote {Path(args.out)}", file=sys.stderr)
    return 0


__all__ = [
    "BASE",
    "STUDY_FILES",
    "Candidate",
    "Z_COLUMNS",
    "candidate_of",
    "grid_candidates",
    "load_identification",
    "near_best",
    "reading_score",
    "row_z",
    "run_study",
    "score_rows",
    "second_round",
    "unfit_rows",
]
