"""The multiverse's objectives: no hopeless row can hide, the plausible set, the checks."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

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


SPEARMAN = pd.DataFrame(
    {
        "reading_id": [f"r{i}" for i in range(5)],
        "mean_z": [1.0, 2.0, 3.0, 4.0, 5.0],
        "pooled_z": [2.0, 1.0, 3.0, 5.0, 4.0],
        "worst_row": [5.0, 4.0, 3.0, 2.0, 1.0],
    }
)
for _key in ("mean_z", "pooled_z", "worst_row"):
    SPEARMAN[f"rank_{_key}"] = SPEARMAN[_key].rank(method="min").astype(int)


def test_rank_agreement_over_the_readings_in_either_top_by_hand():
    keys = ["mean_z", "pooled_z", "worst_row"]
    two = mv.rank_agreement(SPEARMAN, top=2)
    assert two.index.tolist() == keys and two.columns.tolist() == keys
    assert np.diag(two.to_numpy()).tolist() == [1.0, 1.0, 1.0]
    # mean_z and pooled_z: both tops are r0, r1; two readings give no correlation
    assert math.isnan(two.loc["mean_z", "pooled_z"])
    # mean_z's top r0, r1 and worst_row's r3, r4: 1, 2, 4, 5 against 5, 4, 2, 1
    assert two.loc["mean_z", "worst_row"] == pytest.approx(-1.0)
    # pooled_z's r1, r0 and worst_row's r4, r3: ranks 2, 1, 4, 3 and 4, 3, 2, 1, so
    # d = -2, -2, 2, 2 and rho = 1 - 6 * 16 / (4 * 15) = -0.6
    assert two.loc["pooled_z", "worst_row"] == pytest.approx(-0.6)
    assert two.loc["worst_row", "pooled_z"] == pytest.approx(-0.6)
    # the top three of mean_z and pooled_z are r0, r1, r2: 1, 2, 3 against 2, 1, 3, rho 0.5
    assert mv.rank_agreement(SPEARMAN, top=3).loc["mean_z", "pooled_z"] == pytest.approx(0.5)


def test_rank_agreement_takes_the_top_20_by_default():
    rng = np.random.default_rng(3)
    n = 30
    table = pd.DataFrame({"reading_id": [f"r{i}" for i in range(n)]})
    for key in ("mean_z", "pooled_z", "worst_row"):
        table[key] = rng.permutation(n).astype(float) + 1.0
        table[f"rank_{key}"] = table[key].astype(int)
    got = mv.rank_agreement(table)
    grows = []
    for a, b in (("mean_z", "pooled_z"), ("mean_z", "worst_row"), ("pooled_z", "worst_row")):
        best = table[(table[f"rank_{a}"] <= 20) | (table[f"rank_{b}"] <= 20)]
        expected = stats.spearmanr(best[a], best[b]).statistic
        assert got.loc[a, b] == pytest.approx(expected)
        other = table[(table[f"rank_{a}"] <= 21) | (table[f"rank_{b}"] <= 21)]
        grows.append(len(other) > len(best))
    assert any(grows)  # a top of 21 would take other readings


MAX_Z = mv.Objective("max_z", "the largest misfit", lambda m: float(m["z"].max()))


def test_cross_validation_reports_both_halves_and_takes_any_objective():
    small_good = reading("small_good", 0.0)
    small_good.loc[small_good["domain"].isin(mv.LARGE_DOMAINS), "reward"] += 5.0
    misfit = mv.misfits(pd.concat([small_good, reading("even", 1.0), reading("far", 9.0)]))
    cv = mv.cross_validate(misfit)
    assert cv.columns.tolist() == [
        "objective",
        "chosen on",
        "judged on",
        "reading_id",
        "score there",
        "rank there",
        "best there",
        "readings",
    ]
    assert cv["judged on"].tolist() == ["large"] * 3 + ["small"] * 3
    assert (cv["readings"] == 3).all()
    row = cv.set_index(["objective", "chosen on"]).loc[("mean_z", "small")]
    large = mv.scores(misfit, mv.LARGE_DOMAINS).set_index("reading_id")
    assert row["score there"] == large.loc["small_good", "mean_z"] > 1.0
    assert row["best there"] == pytest.approx(1.0)  # even, one interval off everywhere
    assert row["rank there"] == 2
    small = cv.set_index(["objective", "chosen on"]).loc[("mean_z", "large")]
    assert small["reading_id"] == "even" and small["score there"] == pytest.approx(1.0)
    assert small["best there"] == 0.0 and small["rank there"] == 2
    # an objective of one's own: the largest misfit
    own = mv.cross_validate(misfit, (MAX_Z,))
    assert own["objective"].tolist() == ["max_z", "max_z"]
    assert own["reading_id"].tolist() == ["small_good", "even"]
    assert own["best there"].tolist() == pytest.approx([1.0, 0.0])


def test_noise_and_plausible_set_under_an_objective_of_ones_own():
    first = mv.scores(
        mv.misfits(pd.concat([reading("a", 0.0), reading("b", 0.5)])), objectives=(MAX_Z,)
    )
    second = mv.scores(mv.misfits(reading("a", 0.25)), objectives=(MAX_Z,))
    assert mv.score_noise(first, second, (MAX_Z,)) == pytest.approx({"max_z": 0.25})
    changes = mv.score_changes(first, second, (MAX_Z,))
    assert changes["max_z_change"].tolist() == pytest.approx([0.25])
    with pytest.raises(ValueError, match=r"^no reading was scored under both seeds$"):
        mv.score_changes(first, second.assign(reading_id="x"))


def test_the_plausible_set_is_sorted_by_the_first_objective():
    table = pd.DataFrame(
        {"reading_id": ["x", "y", "z"], "mean_z": [2.0, 1.0, 9.0], "pooled_z": [1.0, 2.0, 1.0]}
    )
    two = mv.OBJECTIVES[:2]
    kept = mv.plausible(table, {"mean_z": 1.0, "pooled_z": 1.0}, two)
    assert kept["reading_id"].tolist() == ["y", "x"]
    assert kept.columns.tolist() == ["reading_id", "mean_z", "pooled_z"]
    assert kept.index.tolist() == [0, 1]
    # exactly the noise away from the best is still within it
    at = mv.plausible(table, {"mean_z": 8.0, "pooled_z": 0.0}, two)
    assert at["reading_id"].tolist() == ["x", "z"]
    assert mv.plausible(table, {"mean_z": 7.9, "pooled_z": 0.0}, two)["reading_id"].tolist() == [
        "x"
    ]


def test_misfits_rows_columns_and_a_missing_interval_of_ours():
    # one reading two intervals off: one row per baseline row and column, numbered 0..n-1,
    # with our half-width as given and the paper's; a missing half-width of ours counts as 0
    # in the pooled z (our runs had no spread to add), so there pooled_z equals z
    ours = reading("r", 2.0, ci=1.0)
    ours.loc[0, "reward_ci95"] = math.nan
    m = mv.misfits(ours)
    assert m.columns.tolist() == [
        "reading_id",
        "domain",
        "approach",
        "column",
        "ours",
        "paper",
        "ours_ci95",
        "paper_ci95",
        "z",
        "pooled_z",
    ]
    assert m.index.tolist() == list(range(len(BASE) * len(mv.COLUMNS)))
    first = m.iloc[0]
    assert (first["domain"], first["approach"], first["column"]) == (
        BASE.loc[0, "domain"],
        BASE.loc[0, "approach"],
        "reward",
    )
    assert math.isnan(first["ours_ci95"])
    assert first["paper_ci95"] == BASE.loc[0, "reward_ci95"]
    assert first["z"] == pytest.approx(2.0) and first["pooled_z"] == pytest.approx(2.0)
    # elsewhere our half-width is one paper interval: sqrt(1 + 1) in the pooled z
    assert m.iloc[1]["pooled_z"] == pytest.approx(2.0 / math.sqrt(2))


def test_an_undefined_value_is_z_missing_in_both_zs():
    m = mv.misfits(reading("r", 0.0, ("TR", "JSAL"), ci=1.0))
    hit = m[(m["domain"] == "TR") & (m["approach"] == "JSAL") & (m["column"] == "steps")]
    assert hit["z"].tolist() == [mv.Z_MISSING] and hit["pooled_z"].tolist() == [mv.Z_MISSING]
    assert m["pooled_z"].dtype == float


def test_scores_skip_an_incomplete_reading_and_go_on():
    # the incomplete reading comes first: the ones after it are still scored, in the
    # order of the sweep, not of their ids
    partial = reading("partial").iloc[1:]
    m = mv.misfits(pd.concat([partial, reading("z", 1.0), reading("a", 2.0)]))
    table = mv.scores(m)
    assert table["reading_id"].tolist() == ["z", "a"]
    assert table["rank_mean_z"].dtype == np.int64
    assert table["rank_mean_z"].tolist() == [1, 2]


def test_scores_of_no_reading_keep_their_columns():
    # (no baseline row on the maps asked for: nothing to score)
    table = mv.scores(mv.misfits(reading("r")), domains=("no such map",))
    keys = [o.key for o in mv.OBJECTIVES]
    assert table.columns.tolist() == ["reading_id", *keys, *(f"rank_{k}" for k in keys)]
    assert table.empty
