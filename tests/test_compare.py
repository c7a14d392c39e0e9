"""The claims table: each criterion encodes what the paper says of its own Tables II and III."""

from __future__ import annotations

import pandas as pd

from coordlearn.paper.compare import CLAIMS, conflict_cells, evaluate_claims, side_by_side
from coordlearn.env.domains import load_domain
from coordlearn.experiment.reporting import paper_tables


def test_every_table_claim_holds_on_the_papers_own_numbers():
    table = evaluate_claims({}, {})
    table_claims = table[table["paper"] != "(figure, not public)"]
    assert len(table_claims) == sum(c.check is not None for c in CLAIMS) >= 10
    assert (table_claims["paper"] == "holds").all(), table_claims[["claim", "paper_numbers"]]


def test_a_claim_fails_when_the_numbers_contradict_it():
    paper = paper_tables().copy()
    paper.loc[(paper.domain == "CMU") & (paper.approach == "JSAL"), "reward"] = 17.5
    paper.loc[(paper.domain == "HG") & (paper.approach == "IDL"), "reward"] = -1.0
    table = evaluate_claims({"changed": paper}, {"changed": pd.DataFrame()}
                            ).set_index("claim")
    assert table.loc["JSAL degrades in CMU", "changed"] == "fails"
    assert table.loc["IDL outperforms IL", "changed"] == "fails"
    assert table.loc["IDL needs far fewer Q values than JSAL", "changed"] == "holds"


def test_conflict_cells_of_hg_are_the_doorway_row():
    hg = load_domain("HG")
    cells = {tuple(hg.coords[c]) for c in conflict_cells("HG")}
    assert (2, 2) in cells and cells <= {(2, 0), (2, 1), (2, 2), (2, 3), (2, 4), (1, 1), (3, 3),
                                         (1, 3), (3, 1)}


def test_side_by_side_puts_paper_and_ours_in_one_row():
    ours = paper_tables().assign(reward=lambda t: t.reward + 1.0)
    table = side_by_side({"ours": ours}, ("HG",), "reward")
    row = table[(table.domain == "HG") & (table.approach == "IL")].iloc[0]
    assert row["paper"] == "0.16 ± 0.19" and row["ours"] == "1.16 ± 0.19"
    assert len(table) == 5


def test_claims_report_explains_every_claim_under_every_reading():
    from coordlearn.paper.compare import WHY, claim_counts, claims_report

    assert set(WHY) == {c.text for c in CLAIMS}
    paper = paper_tables()
    table = claims_report({"ours": paper}, {"ours": pd.DataFrame()})
    assert table["ours_why"].str.len().gt(0).all()
    assert claim_counts(table, ("ours",))["ours"] == sum(c.check is not None for c in CLAIMS)
    changed = paper.copy()
    changed.loc[(changed.domain == "MIT") & (changed.approach == "IDL"), "reward"] = 10.0
    why = claims_report({"x": changed}, {"x": pd.DataFrame()}).set_index("claim")
    assert why.loc["IDL outperforms IL", "x"] == "fails"
    assert "MIT" in why.loc["IDL outperforms IL", "x_why"]


def test_headline_has_the_papers_rewards():
    from coordlearn.paper.compare import headline

    table = headline({"ours": paper_tables()}).set_index("domain")
    assert len(table) == 9
    assert table.loc["HG", "IL paper"] == 0.16 and table.loc["CMU", "JSAL paper"] == -9.96
    assert (table["IDL paper"] == table["IDL ours"]).all()


def test_identification_helpers():
    from coordlearn.paper.compare import (candidate_of, load_identification, near_best, row_z,
                                    unfit_rows)
    from coordlearn.experiment.readings import IDENTIFIED, LITERAL

    readings = load_identification("readings")
    assert candidate_of(readings, LITERAL.dynamics) == "literal"
    best = readings.sort_values("score")["candidate"].iloc[0]
    assert candidate_of(readings, IDENTIFIED.dynamics) == best
    near = near_best(readings, 0.0)
    assert list(near["candidate"]) == [best]
    rows = load_identification("rows")
    z = row_z(rows, {"literal": "literal", "identified": best})
    assert len(z) == 18 and {"literal reward", "identified steps"} <= set(z.columns)
    unfit = unfit_rows(rows, threshold=2.0)
    assert (unfit["best z"] > 2).all() and (unfit["candidates fitting"] == 0).all()
