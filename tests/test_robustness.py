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
