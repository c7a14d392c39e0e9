"""The multiverse's verdicts (coordlearn.paper.robust_claims): a sweep's readings judged like
chapter 8's two readings, counted per claim, per factor level and per single change."""

from __future__ import annotations

import pandas as pd
import pytest

from coordlearn.experiment.manifest import write_manifest
from coordlearn.experiment.readings import get_reading
from coordlearn.experiment.reporting import paper_tables
from coordlearn.experiment.run_keys import reading_id
from coordlearn.paper import compare
from coordlearn.paper import robust_claims as rc
from coordlearn.paper.claims import CLAIMS, evaluate_claims

NAMES = ("literal", "identified")


@pytest.fixture(scope="module")
def as_sweep(tmp_path_factory):
    """The committed results of the two named readings, written as one sweep's files."""
    folder = tmp_path_factory.mktemp("sweep")
    rows, sums, degs = [], [], []
    for name in NAMES:
        r = get_reading(name)
        rid = reading_id(r)
        rows.append({"reading_id": rid, "name": name, **r.fields()})
        sums.append(compare.load_summary(name).assign(reading_id=rid))
        xi = compare.load_degrees(name).drop(columns=["row", "col"])
        # as a sweep stores them: by the run key of each cell, which summary.csv names
        degs.append(xi.assign(run_key=rid + "-" + xi["domain"] + "-" + xi["approach"]))
    pd.DataFrame(rows).to_csv(folder / "readings.csv", index=False)
    summary = pd.concat(sums)
    summary = summary[["reading_id", *summary.columns[:-1]]]
    summary = summary.assign(
        run_key=summary["reading_id"] + "-" + summary["domain"] + "-" + summary["approach"]
    )
    summary.to_csv(folder / "summary.csv", index=False)
    degrees = pd.concat(degs)[["run_key", "robot", "cell", "independent_degree"]]
    degrees.to_csv(folder / "degrees.csv.gz", index=False)
    write_manifest(folder)  # a sweep's folder proves what it holds (readers verify it)
    return folder


def test_a_sweeps_readings_get_chapter_8s_verdicts(as_sweep):
    readings, summary, degrees = rc.load_sweep(as_sweep)
    found = rc.evidence(readings, summary, degrees)
    assert list(found) == [reading_id(get_reading(n)) for n in NAMES]
    table = rc.verdicts(found)
    chapter_8 = evaluate_claims(
        {n: compare.load_summary(n) for n in NAMES}, {n: compare.load_degrees(n) for n in NAMES}
    )
    for name in NAMES:
        mine = table[table["reading_id"] == reading_id(get_reading(name))]
        assert mine["holds"].tolist() == (chapter_8[name] == "holds").tolist()
        assert mine["numbers"].tolist() == chapter_8[f"{name}_numbers"].tolist()
    shares = rc.robust_shares(table)
    assert shares["claim"].tolist() == [c.key for c in CLAIMS]
    both = (chapter_8["literal"] == "holds").astype(int) + (chapter_8["identified"] == "holds")
    assert shares["holds"].tolist() == both.tolist()
    assert (shares["share"] == both / 2).all()


def test_a_reading_missing_a_cell_is_not_judged(as_sweep):
    readings, summary, degrees = rc.load_sweep(as_sweep)
    literal = reading_id(get_reading("literal"))
    cut = summary.drop(index=summary.index[(summary["reading_id"] == literal)][:1])
    assert rc.whole_readings(cut) == [reading_id(get_reading("identified"))]
    assert list(rc.evidence(readings, cut, degrees)) == rc.whole_readings(cut)


def test_table_ranges_count_the_paper_inside_our_range_or_its_interval(as_sweep):
    _, summary, _ = rc.load_sweep(as_sweep)
    ids = summary["reading_id"].unique().tolist()
    ranges = rc.table_ranges(summary, ids, columns=("reward",))
    assert len(ranges) == 45
    hg = ranges[(ranges["domain"] == "HG") & (ranges["approach"] == "IL")].iloc[0]
    ours = summary[(summary["domain"] == "HG") & (summary["approach"] == "IL")]["reward"]
    assert (hg["low"], hg["high"]) == (ours.min(), ours.max())
    paper = paper_tables()
    p = paper[(paper["domain"] == "HG") & (paper["approach"] == "IL")].iloc[0]
    inside = hg["low"] - p["reward_ci95"] <= p["reward"] <= hg["high"] + p["reward_ci95"]
    assert hg["inside"] == inside


VERDICTS = pd.DataFrame(
    {
        "reading_id": ["a", "b", "c", "d"] * 2,
        "claim": ["idl_beats_il"] * 4 + ["step_order"] * 4,
        "holds": [True, True, False, True, False, False, False, True],
        "numbers": [""] * 8,
    }
)
READINGS = pd.DataFrame(
    {
        "reading_id": ["a", "b", "c", "d"],
        "name": ["base", "step_cap=250", "step_cap=500", "tie_break=first"],
        "environment.step_cap": [1000, 250, 500, 1000],
    }
)


def test_shares_per_level_and_the_changes_that_flip_a_claim():
    by_level = rc.shares_by_level(VERDICTS, READINGS, ["environment.step_cap"])
    il = by_level[by_level["claim"] == "idl_beats_il"].set_index("level")
    assert il.loc["1000", "readings"] == 2 and il.loc["1000", "share"] == 1.0
    assert il.loc["500", "share"] == 0.0 and il.loc["250", "share"] == 1.0
    f = rc.flips(VERDICTS, READINGS, "base").set_index("claim")
    assert f.loc["idl_beats_il", "at base"] == "holds"
    assert f.loc["idl_beats_il", "changes that flip it"] == "step_cap=500"
    assert f.loc["step_order", "changes that flip it"] == "tie_break=first"
    assert (f["of"] == 3).all()
    with pytest.raises(KeyError, match="no reading named 'other'"):
        rc.flips(VERDICTS, READINGS, "other")


def test_margins_agree_with_their_claims_verdicts(as_sweep):
    readings, summary, degrees = rc.load_sweep(as_sweep)
    found = rc.evidence(readings, summary, degrees)
    m = rc.margins(found, dict(zip(readings["reading_id"], readings["name"])))
    v = rc.verdicts(found).set_index(["reading_id", "claim"])["holds"]
    for _, row in m.iterrows():
        assert row["holds"] == v[(row["reading_id"], row["claim"])]
    with pytest.raises(KeyError, match="no margin"):
        rc.get_margin("il_good_large")


def test_departures_name_the_changed_fields_and_robot_cells():
    from coordlearn.paper import robustness

    readings = READINGS.assign(
        robot_cells=["", "", '{"SUNY": [[1, 2], [7, 2]]}', ""],
        **{"baselines.tie_break": ["random", "random", "random", "first"]},
    )
    changed = robustness.departures(readings, "base")
    assert changed == {
        "a": [],
        "b": ["environment.step_cap"],
        "c": ["environment.step_cap", "robot_cells.SUNY"],
        "d": ["baselines.tie_break"],
    }
    with pytest.raises(KeyError, match="no reading named 'x'"):
        robustness.departures(readings, "x")


def test_a_specification_curve_sorts_the_readings_and_marks_the_threshold(as_sweep):
    from coordlearn.paper import robustness

    readings, summary, degrees = rc.load_sweep(as_sweep)
    found = rc.evidence(readings, summary, degrees)
    m = rc.margins(found, dict(zip(readings["reading_id"], readings["name"])))
    margin = rc.get_margin("idl_near_jsal")
    fig = robustness.spec_curve(m, readings, margin, base="identified")
    top, bottom = fig.axes
    values = top.collections[0].get_offsets()[:, 1]
    assert list(values) == sorted(m.loc[m["claim"] == "idl_near_jsal", "value"])
    assert [line.get_ydata()[0] for line in top.get_lines()] == [margin.threshold]
    # the literal reading departs from the identified one in several open points
    assert len(bottom.get_yticks()) == len(
        robustness.departures(readings, "identified")[
            readings.loc[readings["name"] == "literal", "reading_id"].iloc[0]
        ]
    )


def test_hinges_names_the_factor_whose_values_move_a_claim_most():
    from coordlearn.paper import robustness

    ids = [f"r{i}" for i in range(6)]
    readings = pd.DataFrame(
        {
            "reading_id": ids,
            "name": ids,
            "environment.step_cap": [250, 250, 250, 1000, 1000, 1000],
            "baselines.tie_break": ["first", "random"] * 3,
            "robot_cells": ['{"SUNY": [[1, 2], [7, 2]]}', "", "", "", "", ""],
        }
    )
    split = robustness.factor_columns(readings)
    assert split["robot_cells.SUNY"].tolist() == ["[[1, 2], [7, 2]]"] + ["map"] * 5
    assert robustness._settle("SUNY cells").startswith("the robots' start cells on SUNY")
    assert robustness._settle("MIT blocked cells") == "which free cells the paper's MIT map lacks"
    assert robustness._settle("action_noise").endswith("(an invented rule)")
    assert robustness._settle("step_cap") == "the paper's rule for step_cap"
    # idl_beats_il holds exactly when step_cap is 1000; step_order never holds
    holds = {"idl_beats_il": [False] * 3 + [True] * 3, "step_order": [False] * 6}
    rows = [
        {"reading_id": rid, "claim": c.key, "holds": holds.get(c.key, [True] * 6)[i], "numbers": ""}
        for c in CLAIMS
        for i, rid in enumerate(ids)
    ]
    verdicts = pd.DataFrame(rows)
    claims = robustness.SweepClaims(readings, pd.DataFrame(), {}, verdicts, pd.DataFrame())
    h = robustness.hinges(claims, min_readings=1).set_index("claim")
    assert h.loc["idl_beats_il", "share"] == 0.5
    assert h.loc["idl_beats_il", "hinges most on"] == "step_cap"
    assert h.loc["idl_beats_il", "lowest"] == "0.00 (250)"
    assert h.loc["idl_beats_il", "highest"] == "1.00 (1000)"
    assert h.loc["step_order", "hinges most on"] == "nothing"
    words = robustness.conclusion(claims).set_index("claim")
    assert words.loc["idl_beats_il", "verdict"] == "hinges on a guess"
    assert words.loc["idl_beats_il", "what would settle it"] == "the paper's rule for step_cap"
    assert words.loc["step_order", "verdict"] == "fails throughout"
    assert words.loc["il_good_large", "verdict"] == "robust"


def test_departures_from_a_named_reading_outside_the_sweep(as_sweep):
    from coordlearn.paper import robustness

    readings, _, _ = rc.load_sweep(as_sweep)
    only_literal = readings[readings["name"] == "literal"]
    inside = robustness.departures(readings, "identified")
    outside = robustness.departures(only_literal, "identified")
    rid = only_literal["reading_id"].iloc[0]
    assert outside[rid] == inside[rid] and len(outside[rid]) > 3


def test_the_noise_table_counts_the_readings_within_the_noise_of_the_best():
    from coordlearn.paper import robustness

    scores = pd.DataFrame(
        {"mean_z": [1.0, 1.4, 3.0], "pooled_z": [2.0, 2.0, 2.1], "worst_row": [5.0, 9.0, 6.0]}
    )
    noise = {"mean_z": 0.5, "pooled_z": 0.05, "worst_row": 1.0}
    t = robustness.noise_table(noise, scores).set_index("objective")
    assert t["within"].to_dict() == {"mean_z": 2, "pooled_z": 2, "worst_row": 2}
    assert t.loc["worst_row", "best"] == 5.0 and t.loc["mean_z", "noise"] == 0.5


def test_flips_when_the_base_reading_fails_and_several_changes_flip_it():
    verdicts = VERDICTS.assign(holds=[False, True, True, False, False, False, False, True])
    f = rc.flips(verdicts, READINGS, "base").set_index("claim")
    assert f.columns.tolist() == ["at base", "flipped by", "of", "changes that flip it"]
    assert f.loc["idl_beats_il"].tolist() == ["fails", 2, 3, "step_cap=250; step_cap=500"]
    assert f.loc["step_order"].tolist() == ["fails", 1, 3, "tie_break=first"]
    assert f.index.tolist() == ["idl_beats_il", "step_order"]  # claims without rows left out


def test_the_setting_of_a_sweeps_reading():
    r = get_reading("identified")
    readings = pd.DataFrame([{"reading_id": "x1", "name": "mine", **r.fields()}])
    got = rc.setting(readings, "x1")
    assert got.name == "mine" and got.fields() == r.fields()
    assert reading_id(got) == reading_id(r)


def test_table_ranges_in_the_summarys_order_skip_rows_the_paper_lacks(monkeypatch):
    paper = paper_tables()
    ours = paper.drop(columns="table").assign(reading_id="r")
    extra = ours.iloc[:1].assign(domain="NOWHERE")
    ranges = rc.table_ranges(pd.concat([extra, ours]), ["r"], ("reward", "collision_fraction"))
    assert ranges.columns.tolist() == [
        "domain",
        "approach",
        "column",
        "paper",
        "low",
        "high",
        "inside",
    ]
    assert len(ranges) == 90 and ranges["inside"].all()
    assert ranges[["domain", "approach", "column"]].iloc[:3].values.tolist() == [
        ["HG", "IL", "reward"],
        ["HG", "IL", "collision_fraction"],
        ["HG", "CL1", "reward"],
    ]
    # collisions within the paper's half-width (0.01 on HG IL) are inside; beyond, not
    near = ours.copy()
    hg_il = (near["domain"] == "HG") & (near["approach"] == "IL")
    near.loc[hg_il, "collision_fraction"] += 0.009
    near.loc[hg_il, "reward"] -= 0.18  # within 0.19
    r = rc.table_ranges(near, ["r"], ("collision_fraction", "reward", "states"))
    got = r[(r["domain"] == "HG") & (r["approach"] == "IL")].set_index("column")
    assert got["inside"].to_dict() == {"collision_fraction": True, "reward": True, "states": True}
    near.loc[hg_il, "collision_fraction"] += 0.002
    near.loc[hg_il, "reward"] -= 0.02
    near.loc[hg_il, "states"] += 0.5  # no interval: any move is outside
    r = rc.table_ranges(near, ["r"], ("collision_fraction", "reward", "states"))
    got = r[(r["domain"] == "HG") & (r["approach"] == "IL")].set_index("column")
    assert got["inside"].to_dict() == {
        "collision_fraction": False,
        "reward": False,
        "states": False,
    }
    # a value the paper does not give (not a number) is no row; the next ones still are
    holes = paper.copy()
    holes.loc[0, "reward"] = float("nan")
    monkeypatch.setattr(rc, "paper_tables", lambda: holes)
    r = rc.table_ranges(ours, ["r"], ("reward", "steps"))
    assert len(r) == 89 and r.iloc[0][["approach", "column"]].tolist() == ["IL", "steps"]
