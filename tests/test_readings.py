"""The named readings: the first identified one is what the capped identification study
chose, the identified one what the second identification (after the robot-cell study)
chose."""

from __future__ import annotations

import ast

import pandas as pd
import pytest

from coordlearn.env.config import DynamicsConfig
from coordlearn.experiment.identify import (
    best_dynamics,
    candidate_of,
    grid_candidates,
    load_identification,
    near_best,
    row_z,
    unfit_rows,
)
from coordlearn.experiment.readings import (
    FIRST_IDENTIFIED,
    IDENTIFIED,
    LITERAL,
    LITERAL_DYNAMICS,
    get_reading,
)
from coordlearn.paths import identification_dir

STUDY = identification_dir()


def test_literal_reading_takes_each_open_point_at_its_natural_value():
    d = LITERAL.dynamics
    assert (d.move_cost, d.initial_q, d.collision_update, d.tie_break) == (
        0.0,
        0.0,
        "terminal",
        "random",
    )
    assert d.swap_is_collision and d.arrived_leaves and d.collision_ends_episode
    assert not LITERAL.robot_cells and LITERAL.departures == ()


def test_first_identified_dynamics_are_the_best_scoring_reading_of_the_study():
    assert FIRST_IDENTIFIED.dynamics == best_dynamics(STUDY / "readings.csv")


def test_identified_is_the_second_identifications_choice():
    # data/identification/identified.csv (coordlearn identify --stage pool) and the rule it
    # applies to the committed rebuilt plausible set (robot_cells.identified_choice)
    from coordlearn.experiment.readings import reading_from_row
    from coordlearn.experiment.robot_cells import REBUILT, identified_choice
    from coordlearn.experiment.run_keys import reading_id

    row = pd.read_csv(STUDY / "identified.csv", keep_default_na=False).iloc[0]
    stored = reading_from_row(row.to_dict(), name="identified")
    assert reading_id(stored) == reading_id(IDENTIFIED) == row["reading_id"]
    chosen, scores = identified_choice()
    assert reading_id(chosen) == reading_id(IDENTIFIED)
    assert scores["mean_z"] == pytest.approx(float(row["mean_z"]), rel=1e-5)
    # its robot cells are plausible pairs of the exhaustive screen, from the rebuilt set
    from coordlearn.experiment.robot_cells import MAPS, plausible_pairs

    pairs = plausible_pairs()
    assert set(IDENTIFIED.robot_cells) == set(MAPS)
    assert all(IDENTIFIED.robot_cells[m] in pairs[m] for m in MAPS)
    assert REBUILT == "plausible-cells"
    assert get_reading("first-identified") is FIRST_IDENTIFIED


def test_identified_is_no_candidate_of_the_first_study_but_first_identified_is():
    readings = load_identification("readings")
    best = readings.sort_values("score")["candidate"].iloc[0]
    assert candidate_of(readings, FIRST_IDENTIFIED.dynamics) == best
    with pytest.raises(KeyError, match="no candidate"):
        candidate_of(readings, IDENTIFIED.dynamics)


def test_identified_robot_cells_are_the_best_pairs_that_beat_the_map_files():
    cells = pd.read_csv(STUDY / "cells.csv")
    chosen = {}
    for domain, g in cells.groupby("domain"):
        best = g.sort_values("score").iloc[0]
        file_pair = g[g["map_file_pair"]].iloc[0]
        if best["score"] < file_pair["score"]:
            chosen[domain] = (ast.literal_eval(best["robot1"]), ast.literal_eval(best["robot2"]))
    assert FIRST_IDENTIFIED.robot_cells == chosen


@pytest.mark.parametrize("reading", [FIRST_IDENTIFIED, IDENTIFIED], ids=lambda r: r.name)
def test_every_departure_is_named(reading):
    diff = LITERAL_DYNAMICS.differences(reading.dynamics)
    assert len(reading.departures) == len(diff) + len(reading.robot_cells)
    assert any("the robots start at" in d for d in reading.departures)


def test_the_study_scored_every_grid_candidate_at_the_full_protocol():
    readings = pd.read_csv(STUDY / "readings.csv")
    assert {c.name for c in grid_candidates()} <= set(readings["candidate"])
    runs = pd.read_csv(STUDY / "runs.csv")
    per_cell = runs.groupby(["key", "approach"]).size()
    assert (per_cell == 25).all()
    assert set(runs["approach"]) == {"IL", "JSAL"}  # CL's and IDL's rows are never used
    assert isinstance(IDENTIFIED.dynamics, DynamicsConfig)


def test_a_resumed_study_scores_exactly_as_one_run_in_one_go(tmp_path):
    from coordlearn.experiment.identify import Candidate, Study
    from coordlearn.params import Parameters

    params = Parameters(runs=3, episodes=300, averaged_episodes=100)
    first, second = (
        Candidate("a", LITERAL.dynamics),
        Candidate("b", LITERAL.dynamics.replace(initial_q=1.0)),
    )
    domains = ("HG", "TR")
    one_go = Study(tmp_path / "one", params, seed=0, jobs=1)
    expected = [one_go.score(c, domains) for c in (first, second)]
    Study(tmp_path / "resumed", params, seed=0, jobs=1).score(first, domains)  # interrupted
    resumed = Study(tmp_path / "resumed", params, seed=0, jobs=1)  # picks up runs.csv
    for cand, want in zip((first, second), expected):
        pd.testing.assert_frame_equal(resumed.score(cand, domains), want, check_exact=True)
    assert (tmp_path / "one" / "runs.csv").read_bytes() == (
        tmp_path / "resumed" / "runs.csv"
    ).read_bytes()


def test_the_committed_study_runs_again_from_its_stored_runs_alone(tmp_path, monkeypatch):
    # every run of every candidate (the grid, the second round, the robot-cell stage) is
    # stored under the run key that `coordlearn identify` computes today, so running the
    # study again on its own folder computes nothing and writes the same tables
    import shutil

    from coordlearn.experiment import identify

    def no_runs(*_args, **_kwargs):
        raise AssertionError("the study ran a run that its folder should hold")

    folder = tmp_path / "identification"
    shutil.copytree(STUDY, folder)
    monkeypatch.setattr(identify, "run_tasks", no_runs)
    identify.run_study(folder, runs=25, episodes=10_000, seed=0, stage="all")
    for name in ("runs.csv", "readings.csv", "rows.csv", "cells.csv", "identified.csv"):
        assert (folder / name).read_bytes() == (STUDY / name).read_bytes(), name


def test_the_study_tables_are_read_back():
    readings = load_identification("readings")
    assert candidate_of(readings, LITERAL.dynamics) == "literal"
    best = readings.sort_values("score")["candidate"].iloc[0]
    assert candidate_of(readings, FIRST_IDENTIFIED.dynamics) == best
    near = near_best(readings, 0.0)
    assert list(near["candidate"]) == [best]
    rows = load_identification("rows")
    z = row_z(rows, {"literal": "literal", "identified": best})
    assert len(z) == 18 and {"literal reward", "identified steps"} <= set(z.columns)
    unfit = unfit_rows(rows, threshold=2.0)
    assert (unfit["best z"] > 2).all() and (unfit["candidates fitting"] == 0).all()


def test_the_committed_rows_are_the_summaries_of_the_committed_runs():
    # rows.csv holds each candidate's summary of its runs in runs.csv (summarise_frame)
    from coordlearn.experiment.identify import CI, FLOORS
    from coordlearn.experiment.metrics import summarise_frame

    runs, rows = load_identification("runs"), load_identification("rows")
    readings = load_identification("readings").set_index("candidate")
    for cand in ("literal", "base"):
        mine = runs[runs["candidate"] == cand]
        ours = summarise_frame(mine, steps=f"steps_{readings.loc[cand, 'step_metric']}")
        ours = ours.set_index(["domain", "approach"])
        committed = rows[rows["candidate"] == cand].set_index(["domain", "approach"])
        for col in (*FLOORS, *CI.values()):
            assert ours.loc[committed.index, col].to_numpy() == pytest.approx(
                committed[col].to_numpy(), rel=1e-5, nan_ok=True
            ), (cand, col)


def test_a_reading_may_block_a_map_cell_and_says_so():
    from coordlearn.experiment.readings import reading_from_row
    from coordlearn.experiment.run_keys import reading_id

    fewer = FIRST_IDENTIFIED.replace(blocked_cells={"mit": [[6, 0]]})
    assert fewer.blocked_cells == {"MIT": ((6, 0),)}
    assert fewer.domain("MIT").n_cells == 49 and fewer.domain("HG").n_cells == 21
    assert fewer.departures[-1] == (
        "MIT: (6, 0) (row, col) blocked, 49 free cells instead of the map file's 50"
    )
    assert fewer.fields()["blocked_cells"] == '{"MIT": [[6, 0]]}'
    back = reading_from_row(fewer.fields())
    assert back.blocked_cells == fewer.blocked_cells and back.fields() == fewer.fields()
    # blocking none is the map file's own: the same reading, the same id as before the field
    assert FIRST_IDENTIFIED.replace(blocked_cells={"MIT": []}).fields() == FIRST_IDENTIFIED.fields()
    assert reading_id(FIRST_IDENTIFIED) == "d6d90a796304" and reading_id(LITERAL) == "44136fa355b3"
    with pytest.raises(ValueError, match="robot's start or goal"):
        FIRST_IDENTIFIED.replace(blocked_cells={"MIT": [[0, 2]]})
