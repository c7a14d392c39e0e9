"""The claims table: each criterion encodes what the paper says of its own Tables II and III."""

from __future__ import annotations

import pandas as pd
import pytest

from coordlearn.env.domains import load_domain
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper.claims import (
    CLAIMS,
    claim_counts,
    claims_report,
    conflict_cells,
    evaluate_claims,
    get_claim,
)
from coordlearn.paper.compare import side_by_side


def test_every_table_claim_holds_on_the_papers_own_numbers():
    table = evaluate_claims({}, {})
    table_claims = table[table["paper"] != "(figure, not public)"]
    assert len(table_claims) == sum(not c.needs_degrees for c in CLAIMS) >= 10
    assert (table_claims["paper"] == "holds").all(), table_claims[["claim", "paper_numbers"]]


def test_a_claim_fails_when_the_numbers_contradict_it():
    paper = paper_tables().copy()
    paper.loc[(paper.domain == "CMU") & (paper.approach == "JSAL"), "reward"] = 17.5
    paper.loc[(paper.domain == "HG") & (paper.approach == "IDL"), "reward"] = -1.0
    table = evaluate_claims({"changed": paper}, {"changed": pd.DataFrame()}).set_index("claim")[
        "changed"
    ]
    assert table[get_claim("jsal_degrades_cmu").text] == "fails"
    assert table[get_claim("idl_beats_il").text] == "fails"
    assert table[get_claim("idl_q_share").text] == "holds"


def test_claims_have_unique_keys_and_are_found_by_key():
    keys = [c.key for c in CLAIMS]
    assert len(set(keys)) == len(keys) == len({c.text for c in CLAIMS})
    assert all(get_claim(k).key == k for k in keys)
    with pytest.raises(KeyError):
        get_claim("IDL outperforms IL")  # claims are found by key, not by their prose


def test_conflict_cells_of_hg_are_the_doorway_row():
    hg = load_domain("HG")
    cells = {tuple(hg.coords[c]) for c in conflict_cells("HG")}
    assert (2, 2) in cells and cells <= {
        (2, 0),
        (2, 1),
        (2, 2),
        (2, 3),
        (2, 4),
        (1, 1),
        (3, 3),
        (1, 3),
        (3, 1),
    }


def test_side_by_side_puts_paper_and_ours_in_one_row():
    ours = paper_tables().assign(reward=lambda t: t.reward + 1.0)
    table = side_by_side({"ours": ours}, ("HG",), "reward")
    row = table[(table.domain == "HG") & (table.approach == "IL")].iloc[0]
    assert row["paper"] == "0.16 ± 0.19" and row["ours"] == "1.16 ± 0.19"
    assert len(table) == 5


def test_claims_report_explains_every_claim_under_every_reading():
    paper = paper_tables()
    table = claims_report({"ours": paper}, {"ours": pd.DataFrame()})
    assert list(table["claim"]) == [c.text for c in CLAIMS]
    assert table["ours_why"].str.len().gt(0).all()
    assert claim_counts(table, ("ours",))["ours"] == sum(not c.needs_degrees for c in CLAIMS)
    changed = paper.copy()
    changed.loc[(changed.domain == "MIT") & (changed.approach == "IDL"), "reward"] = 10.0
    why = claims_report({"x": changed}, {"x": pd.DataFrame()}).set_index("claim")
    idl_beats_il = get_claim("idl_beats_il").text
    assert why.loc[idl_beats_il, "x"] == "fails"
    assert "MIT" in why.loc[idl_beats_il, "x_why"]


def test_the_committed_readings_are_judged_and_explained():
    from coordlearn.paper.compare import load_degrees, load_summary

    names = ("literal", "identified")
    table = claims_report({n: load_summary(n) for n in names}, {n: load_degrees(n) for n in names})
    assert list(table.columns) == [
        "claim",
        "where",
        "criterion",
        "paper",
        "paper_numbers",
        "literal",
        "literal_numbers",
        "identified",
        "identified_numbers",
        "literal_why",
        "identified_why",
    ]
    assert set(table[["literal", "identified"]].to_numpy().ravel()) <= {"holds", "fails"}
    assert not table[["literal_why", "identified_why"]].isin(["", "no IDL degrees"]).any().any()


def test_headline_has_the_papers_rewards():
    from coordlearn.paper.compare import headline

    table = headline({"ours": paper_tables()}).set_index("domain")
    assert len(table) == 9
    assert table.loc["HG", "IL paper"] == 0.16 and table.loc["CMU", "JSAL paper"] == -9.96
    assert (table["IDL paper"] == table["IDL ours"]).all()


def test_counts_print_whole_numbers_as_integers():
    table = side_by_side({}, ("MIT",), "states")
    il = table[table["approach"] == "IL"]["paper"].iloc[0]
    assert il == "49"


def test_the_q_lambda_check_reads_the_study():
    from coordlearn.experiment import identify
    from coordlearn.paper.report import QLambdaCheck, q_lambda_check

    readings = identify.load_identification("readings")
    score = readings.set_index("candidate")["score"]
    check = q_lambda_check(readings)
    assert check.optimistic == (score["q_lambda"], score["base"])
    assert check.zero == (score["q_lambda,initial_q=0"], score["initial_q=0"])
    assert check.best[1] == score.min()
    assert QLambdaCheck.word((1.0, 2.0)) == "better"
    assert QLambdaCheck.word((2.0, 1.0)) == "worse"


def test_reconstructions_list_every_map_with_its_cell_count():
    from coordlearn.env.domains import DOMAIN_NAMES
    from coordlearn.paper.report import reconstructions

    table = reconstructions()
    maps = table[table["what"].str.endswith(" map")]
    assert len(maps) == len(DOMAIN_NAMES)
    assert maps["cells"].str.contains("50 (paper 49)", regex=False).sum() == 1  # MIT
    assert table["what"].str.startswith("Fig. 1").any()
    assert table["what"].str.startswith("CL").any()


def test_verdicts_cover_every_figure_and_table():
    from coordlearn.paper import figures, report
    from coordlearn.paper.compare import load_degrees, load_summary

    summaries = {"identified": load_summary("identified")}
    claims = evaluate_claims(summaries, {"identified": load_degrees("identified")})
    _, moves = figures.fig6("identified")
    table = report.verdicts(claims, summaries["identified"], moves)
    names = set(table["paper's"])
    assert {f"Fig. {i}" for i in range(1, 8)} | {"Table I", "Table II", "Table III"} == names
    assert set(table["verdict"]) <= {
        "reproduced",
        "partly",
        "not reproduced",
        "reconstructed",
        "redrawn",
    }


def test_the_shared_tables_of_chapters_6_and_7():
    from coordlearn.experiment.readings import IDENTIFIED
    from coordlearn.paper import tables
    from coordlearn.paper.compare import load_summary

    summaries = {"identified": load_summary("identified")}
    counts = tables.counts_table(summaries, ("HG",))
    assert counts.iloc[0, 2] == "21 / 21"  # IL's States: paper / identified
    agree = tables.agreement(summaries, ("HG", "TTG", "TR"))
    assert set(agree["reward"]) <= {f"{k} of 3" for k in range(4)}
    assert "PTG" in tables.departures(IDENTIFIED, maps_only=True)
    assert "PTG" not in tables.departures(IDENTIFIED, ("HG",))


def test_side_by_side_of_each_measure_and_of_a_reading_without_the_row():
    ours = paper_tables().copy()
    hg = ours["domain"] == "HG"
    ours.loc[hg & (ours["approach"] == "CL1"), "collision_fraction"] = 0.5
    ours.loc[hg & (ours["approach"] == "CL1"), "collision_ci95"] = float("nan")
    # a reading that lacks HG's IDL row but has HG's other rows and other maps' IDL rows
    partial = ours[~(hg & (ours["approach"] == "IDL"))]
    table = side_by_side({"ours": ours, "partial": partial}, ("HG",), "collision_fraction")
    assert table.columns.tolist() == ["domain", "approach", "paper", "ours", "partial"]
    assert table["approach"].tolist() == ["IL", "CL1", "CL2", "IDL", "JSAL"]
    row = table.set_index("approach")
    assert row.loc["IL"].tolist() == ["HG", "0.65 ± 0.01", "0.65 ± 0.01", "0.65 ± 0.01"]
    assert row.loc["CL1", "ours"] == "0.50"  # no interval: the value alone
    assert row.loc["IDL", "partial"] == "n/a" and row.loc["JSAL", "partial"] != "n/a"
    steps = side_by_side({}, ("HG", "TTG"), "steps").set_index(["domain", "approach"])
    assert steps.loc[("HG", "IL"), "paper"] == "12.50 ± 0.17" and len(steps) == 10
    counts = side_by_side({}, ("HG",), "states").set_index("approach")["paper"]
    assert counts.to_dict() == {
        "IL": "21",
        "CL1": "22.50",
        "CL2": "52.50",
        "IDL": counts["IDL"],
        "JSAL": "441",
    }
    missing = paper_tables().assign(reward=float("nan"), states=float("nan"))
    assert side_by_side({"m": missing}, ("HG",), "reward")["m"].tolist() == ["n/a"] * 5
    assert side_by_side({"m": missing}, ("HG",), "states")["m"].tolist() == ["n/a"] * 5


def test_a_threshold_names_the_rules_it_knows():
    from coordlearn.paper.claims import Threshold

    with pytest.raises(ValueError, match=r"^rule must be one of >, >=, <, <=, got '=='$"):
        Threshold(1.0, "==")
