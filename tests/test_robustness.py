"""The book's robustness helpers on the committed screen and on a constructed one."""

from __future__ import annotations

import pandas as pd
import pytest

from coordlearn.paper import robustness


def test_factor_effects_take_the_best_and_worst_change_per_open_point():
    table = pd.DataFrame({"name": ["base", "a=1", "a=2", "b=x"], "mean_z": [5.0, 4.0, 7.5, 5.0]})
    effects = robustness.factor_effects(table, "base").set_index("open point")
    assert effects.loc[
        "a", ["best value", "best change", "worst value", "worst change"]
    ].tolist() == ["1", -1.0, "2", 2.5]
    assert effects.loc["b", "best change"] == 0.0
    assert effects.index.tolist() == ["a", "b"]  # best change first


def test_the_committed_identified_screen():
    screen = robustness.screen_scores("screen-identified")
    # 37 one-at-a-time readings of the open points and robot cells, 3 of MIT's 49-cell maps
    assert len(screen) == 40 and screen["name"].is_unique
    assert screen["name"].str.startswith("blocked_cells.MIT=").sum() == 3
    assert "first-identified" in set(screen["name"])
    assert screen["mean_z"].is_monotonic_increasing
    worst = robustness.worst_rows("screen-identified", "first-identified", n=2)
    assert worst["z"].is_monotonic_decreasing and len(worst) == 2
    # the Step metric changes no run: the two readings differ in the Step rows only
    both = [
        robustness.worst_rows("screen-identified", name, n=54)
        for name in ("first-identified", "step_metric=max")
    ]
    merged = both[0].merge(both[1], on=["domain", "approach", "column"], suffixes=("", "_max"))
    moved = merged[merged["ours"] != merged["ours_max"]]
    assert set(moved["column"]) == {"steps"} and len(moved) > 0
    with pytest.raises(KeyError, match="no reading named 'no such reading'"):
        robustness.worst_rows("screen-identified", "no such reading")


def test_a_base_reading_with_blocked_cells_names_the_ones_a_reading_lacks(monkeypatch):
    from coordlearn.experiment.readings import READINGS, reading_from_row

    fields = {**READINGS["literal"].fields(), "blocked_cells": '{"MIT": [[1, 1]]}'}
    monkeypatch.setitem(robustness.READINGS, "blocked", reading_from_row(fields, name="blocked"))
    readings = pd.DataFrame(
        [
            {**READINGS["literal"].fields(), "reading_id": "f", "name": "f"},
            {**fields, "reading_id": "g", "name": "g", "robot_cells": ""},
        ]
    )
    assert robustness.changes_from(readings, "f", base="blocked") == ["MIT blocked cells = none"]
    assert robustness.changes_from(readings, "g", base="blocked") == []


def test_the_noise_table_with_the_re_run_readings_changes():
    scores = pd.DataFrame({"mean_z": [1.0, 1.4], "pooled_z": [2.0, 2.0], "worst_row": [5.0, 9.0]})
    changes = pd.DataFrame(
        {"mean_z_change": [0.1, 0.3], "pooled_z_change": [0.5, 0.0], "worst_row_change": [2, 1]}
    )
    noise = {"mean_z": 0.5, "pooled_z": 0.05, "worst_row": 1.0}
    t = robustness.noise_table(noise, scores, changes)
    assert t.columns.tolist() == ["objective", "noise", "largest change", "best", "within"]
    assert t["largest change"].tolist() == [0.3, 0.5, 2.0]
    assert t["within"].tolist() == [2, 2, 1]
    assert "largest change" not in robustness.noise_table(noise, scores)


def test_the_conclusion_of_a_claim_that_hinges_on_no_single_factor():
    ids = [f"r{i}" for i in range(4)]
    readings = pd.DataFrame({"reading_id": ids, "name": ids, "environment.step_cap": [1, 1, 2, 2]})
    rows = [
        {"reading_id": rid, "claim": c.key, "holds": c.key != "step_order" or i < 2, "numbers": ""}
        for c in robustness.robust_claims.CLAIMS
        for i, rid in enumerate(ids)
    ]
    claims = robustness.SweepClaims(readings, pd.DataFrame(), {}, pd.DataFrame(rows), None)
    # two readings per value, fewer than the three hinges() needs: no factor is named
    words = robustness.conclusion(claims).set_index("claim")
    assert words.loc["step_order", "verdict"] == "hinges on a guess"
    assert words.loc["step_order", "what would settle it"] == (
        "the paper's rules for several open points together"
    )


def test_the_score_curves_marks_are_drawn_apart_from_the_other_readings():
    from matplotlib.colors import to_hex

    from coordlearn.paper import plotting

    table = pd.DataFrame(
        {"name": ["a", "b"], "mean_z": [2.0, 1.0], "pooled_z": [1.0, 2.0], "worst_row": [1.0, 3.0]}
    )
    fig = robustness.score_curve(table, {"a": "#123456"})
    every, mark = fig.axes[0].get_lines()
    assert every.get_marker() == "." and every.get_linestyle() == "None"
    assert to_hex(every.get_color()) == to_hex(plotting.reading_color("other"))
    assert mark.get_marker() == "o" and mark.get_linestyle() == "None"
    (legend,) = fig.legends
    assert legend.legend_handles[0].get_marker() == "o"
