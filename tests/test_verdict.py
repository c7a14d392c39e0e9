"""Chapter 8's verdict in one minute (coordlearn.paper.verdict), the per-table verdicts of
Table 8.B judged on each table's own maps (coordlearn.paper.report), and printed orderings
that never lie (coordlearn.paper.compare)."""

import re

import pandas as pd
import pytest

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper import plotting, report, robustness, verdict
from coordlearn.paper.claims import CLAIMS, Evidence, evaluate_claims, get_claim

PLAUSIBLE = robustness.sweep_dir("plausible")
needs_plausible = pytest.mark.skipif(
    not (PLAUSIBLE / "summary.csv").is_file(), reason="no committed plausible set"
)
#: A code identifier: lower-case words joined by underscores (idl_beats_il, swap_is_collision).
IDENTIFIER = re.compile(r"\b[a-z]+(?:_[a-z0-9]+)+\b")


def test_every_claim_has_its_sentence_and_measure():
    keys = [c.key for c in CLAIMS]
    assert list(verdict.SENTENCES) == keys
    assert list(verdict.MEASURES) == keys


def test_the_measures_on_the_paper_agree_with_the_criteria():
    # each measure is the number its claim's criterion compares: on the paper's own table
    # (where every table criterion holds) it lies on the holding side
    paper = Evidence(paper_tables(), pd.DataFrame(), "paper")
    m = {key: measure.value(paper) for key, measure in verdict.MEASURES.items()}
    assert m["idl_beats_il"] > 0 and m["idl_beats_cl"] > 0
    assert m["idl_near_jsal"] <= 1.0
    assert m["idl_fewer_collisions"] <= 0
    assert m["jsal_degrades_cmu"] > 5.0
    assert m["jsal_worse_when_larger"] < 0
    assert m["idl_q_share"] < 0.05 and m["idl_q_below_cl"] < 0
    assert m["step_order"] == m["jsal_unstable"] == len(SMALL_DOMAINS)
    assert m["il_good_large"] > 15
    assert pd.isna(m["dependence_at_doorways"]) and pd.isna(m["dependence_lower_tr"])


@needs_plausible
def test_the_verdict_table_speaks_plain_words():
    judged = robustness.sweep_claims("plausible")
    table = verdict.verdict_table(judged)
    assert len(table) == len(CLAIMS)
    # the same verdicts as chapter 10's conclusion
    words = robustness.conclusion(judged)["verdict"].tolist()
    assert table["kind"].tolist() == words
    n = verdict.counts(table)
    assert n["robust"] + n["hinges"] + n["fails"] == n["claims"] == len(CLAIMS)
    # code identifiers only in their own column
    for column in ("the paper says", "verdict", "why, in plain words"):
        found = [t for t in table[column] if IDENTIFIER.search(t)]
        assert not found, f"code identifiers in {column!r}: {found}"
    keys = table["claim in the code"].str.replace(r"</?code>|<wbr>", "", regex=True)
    assert keys.tolist() == [c.key for c in CLAIMS]
    held = table["verdict"].str.extract(r"\((\d+) of (\d+)\)").astype(int)
    assert (held[1] == len(judged.evidence)).all()
    assert (table["holds under"] == held[0].astype(str) + " of " + held[1].astype(str)).all()


def test_the_verdict_split_by_verdict_keeps_every_claim_once():
    keys = [c.key for c in CLAIMS]
    kinds = ["fails throughout", "robust", "hinges on a guess"] * 5
    table = pd.DataFrame(
        {
            "the paper says": [f"claim {i}" for i in range(len(keys))],
            "verdict": [f"{k} (1 of 3)" for k in kinds[: len(keys)]],
            "holds under": "1 of 3",
            "claim in the code": keys,
            "kind": kinds[: len(keys)],
        }
    )
    parts = verdict.by_verdict(table)
    # the robust first, then those that hinge on a guess, then those that fail
    assert [kind for kind, _ in parts] == list(verdict.KINDS)
    for kind, part in parts:
        assert "verdict" not in part and "kind" not in part
        mine = table[table["kind"] == kind]["claim in the code"].tolist()
        assert part["claim in the code"].tolist() == mine  # CLAIMS' order within a verdict
    shown = [k for _, part in parts for k in part["claim in the code"]]
    assert sorted(shown) == sorted(keys)
    n = verdict.counts(table)
    assert [len(p) for _, p in parts] == [n["robust"], n["hinges"], n["fails"]]
    # a verdict no claim has gets no table
    only = verdict.by_verdict(table[table["kind"] == "robust"])
    assert [kind for kind, _ in only] == ["robust"]


def _summary(idl_small: float, idl_large: float) -> pd.DataFrame:
    """The paper's tables with IDL's reward set above (or below) IL's on one kind of map."""
    t = paper_tables().copy()
    for maps, gap in ((SMALL_DOMAINS, idl_small), (LARGE_DOMAINS, idl_large)):
        for d in maps:
            il = t.loc[(t["domain"] == d) & (t["approach"] == "IL"), "reward"].iloc[0]
            t.loc[(t["domain"] == d) & (t["approach"] == "IDL"), "reward"] = il + gap
    return t


def test_a_table_is_judged_by_the_claims_about_its_own_maps():
    # IDL above IL on the small maps only: "IDL outperforms IL" fails over all maps, but holds
    # for Table II (its maps) and fails for Table III
    summary = _summary(idl_small=+1.0, idl_large=-1.0)
    claims = evaluate_claims({"x": summary}, {})
    text = get_claim("idl_beats_il").text
    assert claims.set_index("claim").loc[text, "x"] == "fails"
    table = report.claim_verdicts(claims, "x", summary).set_index("artefact")
    assert text not in table.loc["Table II", "failing"]
    assert f"{text} (on {', '.join(LARGE_DOMAINS)})" in table.loc["Table III", "failing"]
    # without the summary, the claim over all maps counts against both tables
    whole = report.claim_verdicts(claims, "x").set_index("artefact")
    assert text in whole.loc["Table II", "failing"] and text in whole.loc["Table III", "failing"]


#: "a < b < c" or "a > b" with numbers, as the browser test reads them.
ORDERING = re.compile(r"-?\d+(?:\.\d+)?(?:\s*[<>=]\s*-?\d+(?:\.\d+)?)+")


def _false_orderings(text: str) -> list[str]:
    wrong = []
    for chain in ORDERING.finditer(text):
        parts = re.split(r"\s*([<>=])\s*", chain.group(0))
        values, signs = [float(v) for v in parts[::2]], parts[1::2]
        ok = {"<": float.__lt__, ">": float.__gt__, "=": float.__eq__}
        if not all(ok[s](a, b) for a, s, b in zip(values, signs, values[1:])):
            wrong.append(chain.group(0))
    return wrong


def test_printed_orderings_hold_whatever_the_numbers():
    # Step: IL 49.0, IDL 11.5, JSAL 12.3 on HG used to print "49.0 < 11.5 < 12.3"
    t = paper_tables().copy()
    for d, (il, idl, js) in zip(SMALL_DOMAINS, [(49.0, 11.5, 12.3), (5, 5, 9), (1, 2, 3)]):
        for a, v in (("IL", il), ("IDL", idl), ("JSAL", js)):
            t.loc[(t["domain"] == d) & (t["approach"] == a), "steps"] = v
    ok, numbers = get_claim("step_order").check(Evidence(t, pd.DataFrame(), "x"))
    assert not ok
    assert not _false_orderings(numbers), numbers
    assert "49.0 > 11.5 < 12.3" in numbers and "5.0 = 5.0 < 9.0" in numbers
    why = get_claim("step_order").explain(Evidence(t, pd.DataFrame(), "x"))
    assert not _false_orderings(why), why


def test_the_readings_have_colours_of_their_own():
    from coordlearn.learners import approach_names, get_spec

    readings = [plotting.reading_color(r) for r in ("identified", "literal", "best", "other")]
    approaches = {get_spec(a).color.lower() for a in approach_names()}
    assert len(set(readings)) == 4 and not set(readings) & approaches
    assert plotting.reading_color("some other reading") == plotting.reading_color("other")
    from coordlearn.paper.figures import SCORE_COLORS

    assert SCORE_COLORS["identified"] == plotting.reading_color("identified")
