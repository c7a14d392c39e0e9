"""The book's robustness helpers on the committed screen and on a constructed one."""

from __future__ import annotations

import warnings

import pandas as pd
import pytest

from coordlearn.env.domains import SMALL_DOMAINS, load_domain
from coordlearn.experiment.manifest import write_manifest
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper import compare, robustness
from coordlearn.paper.claims import CLAIMS, evaluate_claims, get_claim
from test_claims_thresholds import base_table, evidence, put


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


def test_shares_by_level_in_the_order_the_readings_give_them():
    from coordlearn.paper import robust_claims as rc

    verdicts = pd.DataFrame(
        {
            "reading_id": ["a", "b", "c"] * 2,
            "claim": ["step_order"] * 3 + ["idl_beats_il"] * 3,
            "holds": [True, False, False, True, True, False],
        }
    )
    readings = pd.DataFrame(
        {"reading_id": ["a", "b", "c"], "x.cap": [9, 1, 1], "x.tie": ["r", "f", "r"]}
    )
    got = rc.shares_by_level(verdicts, readings, ["x.cap", "x.tie"])
    assert got.index.tolist() == list(range(8))
    assert got.values.tolist() == [
        ["step_order", "x.cap", "9", 1, 1.0],
        ["step_order", "x.cap", "1", 2, 0.0],
        ["idl_beats_il", "x.cap", "9", 1, 1.0],
        ["idl_beats_il", "x.cap", "1", 2, 0.5],
        ["step_order", "x.tie", "r", 2, 0.5],
        ["step_order", "x.tie", "f", 1, 0.0],
        ["idl_beats_il", "x.tie", "r", 2, 0.5],
        ["idl_beats_il", "x.tie", "f", 1, 1.0],
    ]
    with pytest.raises(
        KeyError, match="no margin for 'x'; the headline claims are idl_near_jsal, idl_beats_cl, "
    ):
        rc.get_margin("x")


def _margins(readings: pd.DataFrame, claims: dict[str, list[float]]) -> pd.DataFrame:
    from coordlearn.paper import robust_claims as rc

    rows = []
    for key, values in claims.items():
        m = rc.get_margin(key)
        for rid, name, v in zip(readings["reading_id"], readings["name"], values):
            rows.append(
                {"reading_id": rid, "name": name, "claim": key, "value": v, "holds": m.holds(v)}
            )
    return pd.DataFrame(rows)


def test_a_specification_curve_keeps_a_row_of_room_without_departures():
    from coordlearn.paper import robust_claims as rc

    readings = pd.DataFrame(
        {"reading_id": ["o", "c"], "name": ["base", "c"], "environment.step_cap": [1000, 1000]}
    )
    margin = rc.get_margin("idl_beats_cl")
    table = _margins(readings, {"idl_beats_cl": [1.0, 2.0]})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # (matplotlib warned of a singular, empty y range)
        fig = robustness.spec_curve(table, readings, margin, base="base", width=4.0)
    assert fig.get_size_inches().tolist() == pytest.approx([4.0, 2.4 + 0.19])
    assert fig.axes[1].get_ylim() == pytest.approx((0.5, -0.5))  # one empty row, top down
    readings["environment.step_cap"] = [1000, 500]
    fig = robustness.spec_curve(table, readings, margin, base="base", width=4.0)
    assert fig.get_size_inches().tolist() == pytest.approx([4.0, 2.4 + 0.19])
    assert [t.get_text() for t in fig.axes[1].get_yticklabels()] == ["step_cap"]


def test_the_specification_curves_panels_are_as_tall_as_their_departures():
    readings = pd.DataFrame(
        {
            "reading_id": ["o", "c", "d"],
            "name": ["base", "c", "d"],
            "environment.step_cap": [1000, 500, 1000],
            "baselines.tie_break": ["random", "random", "first"],
            "environment.action_noise": [0, 0, 0],
        }
    )
    table = _margins(readings, {"idl_near_jsal": [0.0, 1.0, 2.0], "idl_beats_cl": [1.0, 2.0, 3.0]})
    # idl_beats_cl without d: only step_cap departs there
    table = table[~((table["claim"] == "idl_beats_cl") & (table["reading_id"] == "d"))]
    from coordlearn.paper import robust_claims as rc

    fig = robustness.spec_curves(table, readings, "base", margins=rc.MARGINS[:2], width=5.0)
    heights = [2.4 + 0.35 + 0.19 * 2, 2.4 + 0.35 + 0.19 * 1]
    assert fig.get_size_inches().tolist() == pytest.approx([5.0, sum(heights)])
    got = [sub.bbox_relative.height for sub in fig.subfigs]
    assert got == pytest.approx([h / sum(heights) for h in heights])
    first, second = (sub.axes[1] for sub in fig.subfigs)
    assert [t.get_text() for t in first.get_yticklabels()] == ["step_cap", "tie_break"]
    assert [t.get_text() for t in second.get_yticklabels()] == ["step_cap"]


# ....................................................................... the claims' words
# Chapter 8's explanations on the constructed table of test_claims_thresholds.  They sit in
# this file, not in test_claims_words.py, for mutmut's sake: mutmut re-tests every mutant of
# the functions an edited test file covered, and test_claims_words.py covers all of
# compare.py (an hour on two cores), this file only a few robustness functions.

PAPER = paper_tables()


def explain(key: str, e) -> str:
    return get_claim(key).explain(e)


def test_side_by_side_goes_on_to_the_next_reading_after_a_missing_row():
    ours = paper_tables()
    partial = ours[~((ours["domain"] == "HG") & (ours["approach"] == "IDL"))]
    table = compare.side_by_side({"partial": partial, "ours": ours}, ("HG",), "reward")
    idl = table.set_index("approach").loc["IDL"]
    assert idl["partial"] == "n/a" and idl["ours"] == idl["paper"] != "n/a"


def test_why_idl_near_jsal_weighs_the_extra_collisions_against_the_gap():
    assert explain("idl_near_jsal", evidence()) == (
        "HG: within 1 (+0.00); TTG: within 1 (+0.00); TR: within 1 (+0.00)"
    )
    t = base_table()
    for d, reward in (("HG", 13.0), ("TTG", 12.5), ("TR", 12.0)):
        put(t, d, "IDL", "reward", reward)  # 3 below JSAL's 16, 15.5, 15
    # HG: 1/32 more collisions than JSAL, 30 * 1/32 = 0.94 < 0.7 * 3; TTG: fewer collisions;
    # TR: 0.0703125 more, 30 * 0.0703125 = 2.11 >= 2.1
    put(t, "HG", "IDL", "collision_fraction", 0.5 + 2**-5)
    put(t, "TR", "IDL", "collision_fraction", 0.5 + 2**-4 + 2**-7)
    assert explain("idl_near_jsal", evidence(t)) == (
        "HG: gap +3.00, extra collisions only +0.94: IDL's robots arrive less often; "
        "TTG: gap +3.00, extra collisions only -7.50: IDL's robots arrive less often; "
        "TR: gap +3.00, of which extra collisions +2.11"
    )


def test_why_idl_beats_cl_compares_with_the_better_cl_row():
    t = base_table()
    put(t, "HG", "CL1", "reward", 30.0)  # CL1, not CL2, is the better row on HG
    put(t, "HG", "CL1", "collision_fraction", 0.125)
    assert explain("idl_beats_cl", evidence(t)) == (
        "HG: not collisions (0.250 vs 0.125) but fewer arrivals"
    )


def test_why_jsal_degrades_on_cmu_or_not():
    t = base_table()
    put(t, "CMU", "JSAL", "steps", 77.5)
    put(t, "CMU", "IL", "steps", 33.0)
    assert explain("jsal_degrades_cmu", evidence(t)) == (
        "283,024 joint Q values are not learnt in 10,000 episodes: JSAL's Step 77.5 vs IL's 33.0"
    )
    put(t, "CMU", "IL", "reward", 9.0)
    put(t, "CMU", "JSAL", "reward", 8.0)
    assert explain("jsal_degrades_cmu", evidence(t)) == (
        "JSAL learns CMU (8.00) and it is IL that fails (9.00: robots that seldom arrive)"
    )
    put(t, "CMU", "IL", "reward", 10.0)  # not below 10: IL does not fail
    put(t, "CMU", "JSAL", "reward", 9.0)
    assert explain("jsal_degrades_cmu", evidence(t)) == (
        "JSAL learns CMU within 10,000 episodes (9.00)"
    )


def paper_value(d: str, a: str, col: str) -> float:
    return float(PAPER.loc[(PAPER.domain == d) & (PAPER.approach == a), col].iloc[0])


def test_why_the_step_order_holds_or_fails_and_jsals_step_against_the_papers():
    ratio = [14.0 / paper_value(d, "JSAL", "steps") for d in SMALL_DOMAINS]
    assert explain("step_order", evidence()) == (
        "the order holds on HG, TTG and TR; "
        f"our JSAL's Step is {min(ratio):.0%} to {max(ratio):.0%} of the paper's"
    )
    t = base_table()
    put(t, "HG", "IDL", "steps", 9.0)  # below IL's 10
    put(t, "TR", "JSAL", "steps", 12.0)  # equal to IDL's 12
    ratio = [s / paper_value(d, "JSAL", "steps") for d, s in zip(SMALL_DOMAINS, (14, 14, 12))]
    assert explain("step_order", evidence(t)) == (
        "HG: IL's 10.0 ≥ IDL's 9.0; TR: JSAL's 12.0 ≤ IDL's 12.0; "
        f"our JSAL's Step is {min(ratio):.0%} to {max(ratio):.0%} of the paper's"
    )


def test_why_il_does_well_on_the_large_maps_or_not():
    assert explain("il_good_large", evidence()) == "IL above 15 on all four maps"
    t = base_table()
    put(t, "MIT", "IL", "reward", 14.0)
    put(t, "MIT", "IL", "collision_fraction", 0.125)
    put(t, "CMU", "IL", "reward", 3.0)
    put(t, "CMU", "IL", "collision_fraction", 0.25)
    assert explain("il_good_large", evidence(t)) == (
        "MIT: IL reward 14.00 with collisions 0.125: not collisions but robots that seldom "
        "reach their goals; CMU: IL reward 3.00 with collisions 0.250: not collisions but "
        "robots that seldom reach their goals"
    )


# ....................................................................... a sweep's verdicts


def test_a_sweeps_files_keep_their_ids_and_names_as_text(tmp_path):
    from coordlearn.experiment.readings import get_reading
    from coordlearn.paper import robust_claims as rc

    ids = ["007", "12"]  # ids that would read as numbers
    fields = get_reading("identified").fields()
    pd.DataFrame([{"reading_id": i, "name": n, **fields} for i, n in zip(ids, ["NA", "b"])]).to_csv(
        tmp_path / "readings.csv", index=False
    )
    summary = pd.concat([base_table().assign(reading_id=i) for i in reversed(ids)])
    summary.to_csv(tmp_path / "summary.csv", index=False)
    write_manifest(tmp_path)
    readings, summary, degrees = rc.load_sweep(tmp_path)
    assert readings["reading_id"].tolist() == ids and readings["name"].tolist() == ["NA", "b"]
    assert degrees.empty and list(degrees.columns)[:2] == ["reading_id", "domain"]
    assert rc.whole_readings(summary) == ["12", "007"]  # in the file's order
    found = rc.evidence(readings, summary, pd.DataFrame())
    assert list(found) == ["12", "007"]
    e = found["007"]
    assert e.reading == "007" and e.setting is not None and e.setting.name == "NA"
    assert e.table.index.tolist() == list(range(45)) and "index" not in e.table
    assert "reading_id" not in e.table and e.degrees.empty
    xi = base_degrees_for("007")
    with_xi = rc.evidence(readings, summary, xi)["007"]
    assert with_xi.degrees.index.tolist() == list(range(len(xi) // 2))
    assert "index" not in with_xi.degrees and "reading_id" not in with_xi.degrees
    assert rc.evidence(readings, summary, xi)["12"].degrees.empty
    # every claim's verdict under both readings, with the numbers behind it
    v = rc.verdicts(found)
    assert v.columns.tolist() == ["reading_id", "claim", "holds", "numbers"]
    assert len(v) == 26 and v["holds"].dtype == bool
    empty = rc.verdicts({})
    assert empty.columns.tolist() == ["reading_id", "claim", "holds", "numbers"] and empty.empty
    shares = rc.robust_shares(v)
    assert shares["holds"].dtype == int and shares["readings"].tolist() == [2] * 13
    # the margins are named by the reading's name, or by its id where it has none
    m = rc.margins(found, {"12": "twelve"})
    assert m["name"].tolist() == ["twelve"] * 3 + ["007"] * 3


def base_degrees_for(rid: str) -> pd.DataFrame:
    """Robot 1's degrees on HG as a sweep stores them: for reading ``rid`` and for another."""
    from test_claims_thresholds import base_degrees

    xi = base_degrees()
    hg = xi[xi["domain"] == "HG"]
    return pd.concat([hg.assign(reading_id=rid), hg.assign(reading_id="other")])


def test_why_idl_collides_less_and_needs_fewer_q_values_names_the_cl_row():
    t = base_table()
    put(t, "HG", "CL2", "collision_fraction", 0.125)  # CL2, not CL1, collides least on HG
    assert explain("idl_fewer_collisions", evidence(t)) == "HG: CL2 0.125 < IDL 0.250"
    for d in ("TTG", "TR"):
        put(t, d, "CL2", "q_values", 500.0)  # CL1 keeps 1000
        put(t, d, "IDL", "q_values", 800.0)
    cells = {d: load_domain(d).n_cells for d in ("TTG", "TR")}
    assert explain("idl_q_below_cl", evidence(t)) == (
        "IDL adds a Q_c row at every first perception: "
        f"TTG: {100 - cells['TTG']:.1f} joint states per robot; "
        f"TR: {100 - cells['TR']:.1f} joint states per robot"
    )


def test_evaluate_claims_on_the_papers_table_and_a_reading_without_degrees(monkeypatch):
    with pytest.raises(KeyError, match=r"^\"no claim 'x'; the claims are idl_beats_il, "):
        get_claim("x")
    table = evaluate_claims({"x": base_table()}, {}).set_index("criterion")
    figure = [c.criterion for c in CLAIMS if c.needs_degrees]
    assert table.loc[figure, "paper"].tolist() == ["(figure, not public)"] * 2
    assert table.loc[figure, "paper_numbers"].tolist() == ["", ""]
    assert table.loc[figure, "x"].tolist() == ["fails"] * 2
    assert table.loc[figure, "x_numbers"].tolist() == ["no IDL degrees"] * 2
    # a paper's table on which one claim fails
    paper = base_table()
    put(paper, "CMU", "JSAL", "reward", 17.5)  # IL's 18 minus 0.5: no degradation
    monkeypatch.setattr("coordlearn.paper.claims.paper_tables", lambda: paper)
    table = evaluate_claims({}, {}).set_index("claim")
    cmu = get_claim("jsal_degrades_cmu").text
    assert table.loc[cmu, "paper"] == "fails"
    assert table.loc[cmu, "paper_numbers"] == "JSAL 17.50 vs IL 18.00"
    assert (table["paper"] == "holds").sum() == 10
