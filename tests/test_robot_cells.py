"""The robot-cell study (coordlearn.experiment.robot_cells): the screens' grid files, the
mean-rank rule, and the plausible cells."""

from __future__ import annotations

import pandas as pd
import pytest

from coordlearn.env.domains import load_domain
from coordlearn.experiment import robot_cells as rc
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.readings import FIRST_IDENTIFIED, LITERAL
from coordlearn.experiment.run_keys import reading_id


def ranked(**scores: list[float]) -> pd.DataFrame:
    t = pd.DataFrame({"reading_id": list("abcde")[: len(next(iter(scores.values())))], **scores})
    for key in scores:
        t[f"rank_{key}"] = t[key].rank(method="min").astype(int)
    return t


def test_the_mean_rank_rule_orders_by_the_mean_of_the_three_ranks():
    t = ranked(
        mean_z=[1.0, 2.0, 3.0, 4.0],  # ranks 1 2 3 4
        pooled_z=[4.0, 1.0, 2.0, 3.0],  # ranks 4 1 2 3
        worst_row=[4.0, 2.0, 1.0, 3.0],  # ranks 4 2 1 3
    )
    out = rc.mean_rank_order(t)
    # means: a 3, b 5/3, c 2, d 10/3; b best although a is best under mean_z
    assert out["reading_id"].tolist() == ["b", "c", "a", "d"]
    assert out["mean_rank"].round(4).tolist() == [1.6667, 2.0, 3.0, 3.3333]


def test_a_tie_of_mean_ranks_goes_to_the_lower_mean_z():
    t = pd.DataFrame(
        {
            "reading_id": ["a", "b"],
            "mean_z": [2.0, 1.0],
            "rank_mean_z": [1, 1],  # (a tie of ranks as a coarse objective could give)
            "rank_pooled_z": [1, 2],
            "rank_worst_row": [2, 1],
        }
    )
    assert rc.mean_rank_order(t)["reading_id"].tolist() == ["b", "a"]  # both 4/3


def test_a_screen_grid_is_every_pair_around_its_base_written_from_the_literal_reading(tmp_path):
    text = rc.screen_grid("identified", "MIT", rc.base_reading("identified"))
    path = tmp_path / "cells.toml"
    path.write_text(text)
    grid = load_grid(path)
    assert grid.base == "literal" and grid.domains == ("MIT",) and grid.runs == rc.SCREEN_RUNS
    assert (grid.episodes, grid.window) == (rc.EPISODES, rc.WINDOW)
    # the base is the first identified reading (the screen's), whatever IDENTIFIED is now
    assert reading_id(grid.base_reading) == reading_id(FIRST_IDENTIFIED)
    n = load_domain("MIT").n_cells
    readings = grid.readings()
    assert len(readings) == n * (n - 1) // 2
    # every reading is the base with MIT's cells changed, and nothing else
    for r in readings[:: max(1, len(readings) // 50)]:
        again = FIRST_IDENTIFIED.replace(
            robot_cells={**FIRST_IDENTIFIED.robot_cells, **r.robot_cells}
        )
        assert reading_id(r) == reading_id(again)
    assert '"robot_cells.MIT" = "pairs"' in text and '"robot_cells.PTG"' in text


def test_the_fixed_table_marks_invented_rules_and_skips_the_screened_map(tmp_path):
    reading = LITERAL.replace(
        action_noise=0.1, step_cap=250, robot_cells={"SUNY": [[7, 5], [13, 5]]}
    )
    lines = rc.fixed_table(reading, skip=["SUNY"])
    assert lines[0] == "[fixed]"
    assert '"environment.action_noise" = 0.1  # an invented rule' in lines
    assert '"environment.step_cap" = 250' in lines
    assert not any("SUNY" in line for line in lines)
    assert any("SUNY" in line for line in rc.fixed_table(reading))


def test_the_plausible_cells_are_within_the_noise_and_filled_to_the_minimum(monkeypatch):
    # five re-run pairs of one map and base; noise 0.5 / 0.5 / 2 around the best (p1)
    first = pd.DataFrame(
        {
            "base": "identified",
            "domain": "MIT",
            "reading_id": [f"p{i}" for i in range(1, 6)],
            "pair": [((0, i), (1, i)) for i in range(1, 6)],
            "mean_z": [1.0, 1.4, 1.6, 3.0, 5.0],
            "pooled_z": [1.0, 1.2, 1.1, 3.0, 5.0],
            "worst_row": [2.0, 3.0, 3.5, 9.0, 1.0],
        }
    )
    noise = pd.DataFrame(
        {
            "base": ["identified"],
            "domain": ["MIT"],
            "mean_z": [0.5],
            "pooled_z": [0.5],
            "worst_row": [2.0],
        }
    )
    monkeypatch.setattr(rc, "rerun_scores", lambda seed=0: first)
    monkeypatch.setattr(rc, "cell_noise", lambda: noise)
    strict = rc.plausible_cells(minimum=1)
    # p2 (0.4, 0.2, 1.0 from the best) and p3 (0.6 > 0.5 on mean_z: out); p5's worst_row
    # 1.0 is the best there, which moves the others' worst_row gaps (p1 1.0, p2 2.0)
    assert set(strict["reading_id"]) == {"p1", "p2"} and strict["strict"].all()
    filled = rc.plausible_cells(minimum=4)
    assert len(filled) == 4 and set(filled["reading_id"]) >= {"p1", "p2"}
    assert filled["strict"].sum() == 2


def test_a_missing_screen_names_the_command(tmp_path, monkeypatch):
    monkeypatch.setenv("COORDLEARN_DATA", str(tmp_path))
    with pytest.raises(rc.CellsError, match="coordlearn sweep data/sweep/cells-best-SUNY.toml"):
        rc.screen("best", "SUNY")
