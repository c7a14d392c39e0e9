"""The multiverse's objectives: no hopeless row can hide, the plausible set, the checks."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from coordlearn.experiment import multiverse as mv
from coordlearn.experiment.reporting import paper_tables

PAPER = paper_tables()
BASE = PAPER[PAPER["approach"].isin(mv.BASELINES)].reset_index(drop=True)


def reading(
    rid: str, shift: float = 0.0, steps_nan: tuple[str, str] | None = None, ci: float = 0.0
) -> pd.DataFrame:
    """The paper's baseline rows moved by ``shift`` of each (floored) interval."""
    t = BASE.drop(columns=["table"]).copy()
    for col in mv.COLUMNS:
        unit = np.maximum(t[mv.CI[col]], mv.FLOORS[col])
        t[col] = t[col] + shift * unit
        t[mv.CI[col]] = ci * unit
    if steps_nan is not None:
        hit = (t["domain"] == steps_nan[0]) & (t["approach"] == steps_nan[1])
        t.loc[hit, "steps"] = math.nan
    t.insert(0, "reading_id", rid)
    return t


def test_a_perfect_reading_scores_zero_and_shifts_score_their_size():
    m = mv.misfits(pd.concat([reading("exact"), reading("one", 1.0), reading("three", 3.0)]))
    table = mv.scores(m).set_index("reading_id")
    assert table.loc["exact", "mean_z"] == 0.0
    assert table.loc["one", "mean_z"] == pytest.approx(1.0)
    assert table.loc["three", "worst_row"] == pytest.approx(3.0)
    assert table["rank_mean_z"].tolist() == [1, 2, 3]


def test_a_hopeless_row_cannot_hide():
    # fine everywhere but one row without a single successful episode: worse than a reading
    # that is 2 intervals off everywhere, under every objective
    m = mv.misfits(pd.concat([reading("one_bad_row", 0.0, ("HG", "IL")), reading("two", 2.0)]))
    table = mv.scores(m).set_index("reading_id")
    assert table.loc["one_bad_row", "worst_row"] == pytest.approx(mv.Z_MISSING / 3)
    assert table.loc["one_bad_row", "mean_z"] == pytest.approx(mv.Z_MISSING / 54)
    assert table.loc["one_bad_row", "worst_row"] > table.loc["two", "worst_row"]


def test_pooled_z_forgives_a_wide_interval_of_ours():
    m = mv.misfits(pd.concat([reading("tight", 2.0, ci=0.0), reading("wide", 2.0, ci=2.0)]))
    table = mv.scores(m).set_index("reading_id")
    assert table.loc["tight", "pooled_z"] == pytest.approx(2.0)
    assert table.loc["wide", "pooled_z"] == pytest.approx(2.0 / math.sqrt(5))
    assert table.loc["tight", "mean_z"] == table.loc["wide", "mean_z"]


def test_plausible_set_and_noise():
    first = mv.scores(
        mv.misfits(pd.concat([reading("a", 0.0), reading("b", 0.5), reading("c", 3.0)]))
    )
    second = mv.scores(mv.misfits(pd.concat([reading("a", 0.3), reading("b", 0.4)])))
    noise = mv.score_noise(first, second, quantile=1.0)
    assert noise["mean_z"] == pytest.approx(0.3)  # a: 0.3, b: 0.1
    # the default covers nine changes in ten (linear interpolation between 0.1 and 0.3)
    assert mv.score_noise(first, second)["mean_z"] == pytest.approx(0.1 + 0.9 * 0.2)
    changes = mv.score_changes(first, second).set_index("reading_id")
    assert changes["mean_z_change"].to_dict() == pytest.approx({"a": 0.3, "b": 0.1})
    assert mv.plausible(first, {"mean_z": 0.6, "pooled_z": 0.6, "worst_row": 0.6})[
        "reading_id"
    ].tolist() == ["a", "b"]
    assert mv.plausible(first, noise)["reading_id"].tolist() == ["a"]
    with pytest.raises(ValueError, match="no reading was scored under both seeds"):
        mv.score_noise(first, second.assign(reading_id="x"))


def test_cross_validation_and_rank_agreement():
    small_good = reading("small_good", 0.0)
    large = small_good["domain"].isin(mv.LARGE_DOMAINS)
    small_good.loc[large, "reward"] += 5.0  # fits the small maps, not the large ones
    frame = pd.concat([small_good, reading("even", 1.0)])
    cv = mv.cross_validate(mv.misfits(frame)).set_index(["objective", "chosen on"])
    assert cv.loc[("mean_z", "small"), "reading_id"] == "small_good"
    assert cv.loc[("mean_z", "small"), "rank there"] == 2  # the choice does not carry over
    assert cv.loc[("mean_z", "large"), "reading_id"] == "even"
    agree = mv.rank_agreement(
        mv.scores(mv.misfits(pd.concat([reading(f"r{i}", i / 4) for i in range(8)]))), top=5
    )
    np.testing.assert_allclose(agree.to_numpy(), 1.0)  # shifts order them alike under all


def test_a_reading_missing_a_cell_is_not_scored():
    partial = reading("partial").iloc[1:]
    table = mv.scores(mv.misfits(pd.concat([reading("whole"), partial])))
    assert table["reading_id"].tolist() == ["whole"]
