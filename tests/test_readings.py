"""The two readings: the identified one is what the committed identification study chose."""

from __future__ import annotations

import ast
from pathlib import Path

import pandas as pd

from coordlearn.env.dynamics import DynamicsConfig
from coordlearn.experiment.identify import best_dynamics, grid_candidates
from coordlearn.experiment.readings import IDENTIFIED, LITERAL, LITERAL_DYNAMICS
from coordlearn.paths import identification_dir

STUDY = identification_dir()


def test_literal_reading_takes_each_open_point_at_its_natural_value():
    d = LITERAL.dynamics
    assert (d.move_cost, d.initial_q, d.collision_update, d.tie_break) == (0.0, 0.0, "terminal", "random")
    assert d.swap_is_collision and d.arrived_leaves and d.collision_ends_episode
    assert not LITERAL.robot_cells and LITERAL.departures == ()


def test_identified_dynamics_are_the_best_scoring_reading_of_the_study():
    assert IDENTIFIED.dynamics == best_dynamics(STUDY / "readings.csv")


def test_identified_robot_cells_are_the_best_pairs_that_beat_the_map_files():
    cells = pd.read_csv(STUDY / "cells.csv")
    chosen = {}
    for domain, g in cells.groupby("domain"):
        best = g.sort_values("score").iloc[0]
        file_pair = g[g["map_file_pair"]].iloc[0]
        if best["score"] < file_pair["score"]:
            chosen[domain] = (ast.literal_eval(best["robot1"]), ast.literal_eval(best["robot2"]))
    assert IDENTIFIED.robot_cells == chosen


def test_every_departure_is_named():
    diff = LITERAL_DYNAMICS.differences(IDENTIFIED.dynamics)
    assert len(IDENTIFIED.departures) == len(diff) + len(IDENTIFIED.robot_cells)
    assert any("start cells" in d for d in IDENTIFIED.departures)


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
    first, second = (Candidate("a", LITERAL.dynamics),
                     Candidate("b", LITERAL.dynamics.replace(initial_q=1.0)))
    domains = ("HG", "TR")
    one_go = Study(tmp_path / "one", params, seed=0, jobs=1)
    expected = [one_go.score(c, domains) for c in (first, second)]
    Study(tmp_path / "resumed", params, seed=0, jobs=1).score(first, domains)  # interrupted
    resumed = Study(tmp_path / "resumed", params, seed=0, jobs=1)  # picks up runs.csv
    for cand, want in zip((first, second), expected):
        pd.testing.assert_frame_equal(resumed.score(cand, domains), want, check_exact=True)
    assert (tmp_path / "one" / "runs.csv").read_bytes() == (tmp_path / "resumed" / "runs.csv").read_bytes()
