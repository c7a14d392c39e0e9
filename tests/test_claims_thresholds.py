"""Every claim of Section V at its threshold (``coordlearn.paper.claims.CLAIMS``): just above,
at and just below each margin, from a constructed table on which every claim holds with room
to spare; the robust-share verdicts at 0.9 and 0.1 exactly; robust shares over a subset of
readings; and one threshold per claim, read alike by chapter 8 and by the multiverse.

The numbers below are chosen to be exact in binary where an equality is meant (0.25, 12.0,
2**-7), so that "at the threshold" is an equality of floats, and a separate test takes
decimals whose float difference misses the threshold by a rounding (IL 8.05 and JSAL 3.05
differ by 5.000000000000001): the claims count those as equalities too (``TOLERANCE``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd
import pytest

from coordlearn.env.domains import DOMAIN_NAMES, LARGE_DOMAINS, SMALL_DOMAINS
from coordlearn.experiment.readings import get_reading
from coordlearn.paper import robust_claims as rc
from coordlearn.paper import robustness
from coordlearn.paper.claims import (
    CLAIMS,
    ORDER,
    Evidence,
    Threshold,
    conflict_cells,
    costs,
    degrees,
    evaluate_claims,
    get_claim,
    rewards,
)

APPROACHES = ("IL", "CL1", "CL2", "IDL", "JSAL")
#: JSAL's Q values on the nine maps (16 N^2, the paper's Tables II and III): ascending.
JSAL_Q = dict(zip(DOMAIN_NAMES, (7056, 10000, 20736, 29584, 38416, 43264, 78400, 87616, 283024)))
#: JSAL's reward falling with the size (Spearman rho = -1), high on the small maps.
JSAL_REWARD = dict(zip(DOMAIN_NAMES, (16.0, 15.5, 15.0, 14.0, 13.0, 12.0, 11.0, 10.0, 4.0)))
#: "Just above" and "just below": a hundredth (the tables print two decimals) and 2**-20, a
#: millionth, well above the claims' tolerance of 1e-9.
NEAR_STEPS = (2.0**-7, 2.0**-20)


def base_table() -> pd.DataFrame:
    """A table shaped like Tables II and III on which all eleven table claims hold, each by a
    margin of at least 1 (or a share of 0.04, a rank correlation of 1)."""
    rows = []
    for d in DOMAIN_NAMES:
        small = d in SMALL_DOMAINS
        for a in APPROACHES:
            rows.append(
                {
                    "domain": d,
                    "approach": a,
                    "reward": {
                        "IL": 10.0 if small else 18.0,
                        "CL1": 11.0,
                        "CL2": 11.0,
                        "IDL": JSAL_REWARD[d] if small else 19.0,
                        "JSAL": JSAL_REWARD[d],
                    }[a],
                    "collision_fraction": {"IDL": 0.25}.get(a, 0.5),
                    "steps": {"IL": 10.0, "IDL": 12.0, "JSAL": 14.0}.get(a, 11.0),
                    # the widest other interval is IL's 1 (the others' differ)
                    "steps_ci95": {"JSAL": 2.0, "IL": 1.0, "CL1": 0.5, "CL2": 0.75}.get(a, 0.25),
                    "q_values": {"JSAL": JSAL_Q[d], "IDL": JSAL_Q[d] / 100}.get(a, 1000.0),
                    "states": 100.0,
                }
            )
    return pd.DataFrame(rows)


def base_degrees() -> pd.DataFrame:
    """Robot 1's independent degrees on the small maps: dependence 1 - xi = 0.75 on the cells
    both robots' shortest paths share and 0.5 elsewhere (0.5 and 0.25 on TR, whose mean is
    then the lowest)."""
    rows = []
    for d in SMALL_DOMAINS:
        n = get_reading("identified").domain(d).n_cells
        shared = set(conflict_cells(d, "identified").tolist())
        inside, outside = (0.5, 0.25) if d == "TR" else (0.75, 0.5)
        for c in range(n):
            dep = inside if c in shared else outside
            rows.append(
                {
                    "domain": d,
                    "approach": "IDL",
                    "robot": 1,
                    "cell": c,
                    "independent_degree": 1.0 - dep,
                }
            )
    return pd.DataFrame(rows)


def evidence(table: pd.DataFrame | None = None, degrees: pd.DataFrame | None = None) -> Evidence:
    return Evidence(
        base_table() if table is None else table,
        base_degrees() if degrees is None else degrees,
        "identified",
    )


def put(t: pd.DataFrame, d: str, a: str, col: str, value: float) -> None:
    t.loc[(t["domain"] == d) & (t["approach"] == a), col] = value


def put_dependence(xi: pd.DataFrame, d: str, inside: float, outside: float) -> None:
    shared = set(conflict_cells(d, "identified").tolist())
    g = (xi["domain"] == d) & (xi["robot"] == 1)
    on = xi["cell"].isin(shared)
    xi.loc[g & on, "independent_degree"] = 1.0 - inside
    xi.loc[g & ~on, "independent_degree"] = 1.0 - outside


# Per claim: evidence whose margin is exactly m (one map or pair moved to it, every other
# part of the claim left far on the holding side).


def _idl_beats_il(m: float) -> Evidence:
    t = base_table()
    put(t, "ISR", "IDL", "reward", 18.0 + m)  # ISR IL is 18
    return evidence(t)


def _idl_near_jsal(m: float) -> Evidence:
    t = base_table()
    put(t, "TTG", "IDL", "reward", 15.5 - m)  # TTG JSAL is 15.5: |gap| = m
    return evidence(t)


def _idl_beats_cl(m: float) -> Evidence:
    t = base_table()
    put(t, "TR", "CL2", "reward", 15.0 - m)  # TR IDL is 15
    return evidence(t)


def _idl_fewer_collisions(m: float) -> Evidence:
    t = base_table()
    put(t, "HG", "CL1", "collision_fraction", 0.25 + m)  # HG IDL collides in 0.25
    return evidence(t)


def _jsal_degrades_cmu(m: float) -> Evidence:
    t = base_table()
    put(t, "CMU", "JSAL", "reward", 18.0 - m)  # CMU IL is 18
    return evidence(t)


#: JSAL's reward ranks over the nine maps (sizes ranked 1..9): sum of squared rank
#: differences 118, 120 and 122, so Spearman's rho = 1 - 6 D / 720 = +1/60, 0, -1/60.
RHO_RANKS = {
    1 / 60: (1, 3, 7, 8, 9, 6, 5, 4, 2),
    0.0: (1, 3, 7, 9, 8, 6, 5, 4, 2),
    -1 / 60: (1, 3, 8, 9, 6, 7, 5, 4, 2),
}


def _jsal_worse_when_larger(m: float) -> Evidence:
    t = base_table()
    ranks = RHO_RANKS[min(RHO_RANKS, key=lambda r: abs(r - m))]
    for d, r in zip(DOMAIN_NAMES, ranks):
        put(t, d, "JSAL", "reward", float(r))
        if d in SMALL_DOMAINS:  # keep IDL at JSAL and above IL and CL there
            put(t, d, "IDL", "reward", float(r))
            put(t, d, "IL", "reward", float(r) - 1.0)
            for cl in ("CL1", "CL2"):
                put(t, d, cl, "reward", float(r) - 0.5)
    return evidence(t)


def _idl_q_share(m: float) -> Evidence:
    t = base_table()
    put(t, "PTG", "IDL", "q_values", m * JSAL_Q["PTG"])
    return evidence(t)


def _idl_q_below_cl(m: float) -> Evidence:
    t = base_table()
    put(t, "TTG", "CL1", "q_values", 100.0 + m)  # TTG IDL keeps 100
    return evidence(t)


def _step_order(m: float) -> Evidence:
    t = base_table()
    put(t, "HG", "JSAL", "steps", 12.0 + m)  # JSAL - IDL = m on HG
    return evidence(t)


def _jsal_unstable(m: float) -> Evidence:
    t = base_table()
    put(t, "TR", "JSAL", "steps_ci95", 1.0 + m)  # the widest other, IL's, is 1
    return evidence(t)


def _il_good_large(m: float) -> Evidence:
    t = base_table()
    put(t, "SUNY", "IL", "reward", m)
    put(t, "SUNY", "IDL", "reward", 19.0)
    return evidence(t)


def _dependence_at_doorways(m: float) -> Evidence:
    xi = base_degrees()
    put_dependence(xi, "TTG", 0.5 + m, 0.5)
    return evidence(degrees=xi)


def _dependence_lower_tr(m: float) -> Evidence:
    xi = base_degrees()
    # TR keeps 0.25 more dependence on its shared cells than elsewhere; its mean is moved to
    # min(HG's mean, TTG's mean) - m
    means = {
        d: float((1.0 - xi[xi["domain"] == d]["independent_degree"]).mean()) for d in SMALL_DOMAINS
    }
    tr = get_reading("identified").domain("TR")
    shared = len(conflict_cells("TR", "identified")) / tr.n_cells
    outside = min(means["HG"], means["TTG"]) - m - 0.25 * shared
    put_dependence(xi, "TR", outside + 0.25, outside)
    return evidence(degrees=xi)


AT_MARGIN: dict[str, Callable[[float], Evidence]] = {
    "idl_beats_il": _idl_beats_il,
    "idl_near_jsal": _idl_near_jsal,
    "idl_beats_cl": _idl_beats_cl,
    "idl_fewer_collisions": _idl_fewer_collisions,
    "jsal_degrades_cmu": _jsal_degrades_cmu,
    "jsal_worse_when_larger": _jsal_worse_when_larger,
    "idl_q_share": _idl_q_share,
    "idl_q_below_cl": _idl_q_below_cl,
    "step_order": _step_order,
    "jsal_unstable": _jsal_unstable,
    "il_good_large": _il_good_large,
    "dependence_at_doorways": _dependence_at_doorways,
    "dependence_lower_tr": _dependence_lower_tr,
}
#: Each claim's threshold as the paper's words give it (the criterion column of Table 8.B).
RULES = {
    "idl_beats_il": (">", 0.0),
    "idl_near_jsal": ("<=", 1.0),
    "idl_beats_cl": (">", 0.0),
    "idl_fewer_collisions": (">=", 0.0),
    "jsal_degrades_cmu": (">", 5.0),
    "jsal_worse_when_larger": ("<", 0.0),
    "idl_q_share": ("<", 0.05),
    "idl_q_below_cl": (">", 0.0),
    "step_order": (">", 0.0),
    "jsal_unstable": (">", 0.0),
    "il_good_large": (">", 15.0),
    "dependence_at_doorways": (">", 0.0),
    "dependence_lower_tr": (">", 0.0),
}
#: Whether a claim holds with its margin above, at and below its threshold, by rule.
EXPECTED = {
    ">": (True, False, False),
    ">=": (True, True, False),
    "<": (False, False, True),
    "<=": (False, True, True),
}


def test_every_claim_of_every_subject_has_one_place_in_the_order():
    by_subject = [c.key for m in (rewards, costs, degrees) for c in m.CLAIMS]
    assert len(by_subject) == len(set(by_subject)) == len(ORDER) == len(set(ORDER)) == 13
    assert set(by_subject) == set(ORDER)
    assert [c.key for c in CLAIMS] == list(ORDER)


def test_every_claim_has_a_boundary_case_and_the_papers_rule():
    assert set(AT_MARGIN) == set(RULES) == {c.key for c in CLAIMS}
    for c in CLAIMS:
        assert (c.threshold.rule, c.threshold.value) == RULES[c.key], c.key
        assert str(c.threshold.value).rstrip("0").rstrip(".") in c.criterion or c.key in (
            "idl_beats_il",
            "idl_beats_cl",
            "idl_fewer_collisions",
            "idl_q_below_cl",
            "step_order",
            "jsal_unstable",
            "dependence_at_doorways",
            "dependence_lower_tr",
            "idl_q_share",  # "5%"
        ), c.key


def test_the_base_evidence_satisfies_every_claim_with_room():
    e = evidence()
    for c in CLAIMS:
        assert c.holds(e), (c.key, c.margin(e), c.numbers(e))
        assert abs(c.margin(e) - c.threshold.value) >= 0.01, c.key


@pytest.mark.parametrize("step", NEAR_STEPS, ids=["0.0078", "1e-6"])
@pytest.mark.parametrize("key", list(AT_MARGIN))
def test_each_claim_just_above_at_and_just_below_its_threshold(key, step):
    claim = get_claim(key)
    value = claim.threshold.value
    if key == "jsal_worse_when_larger":
        step = 1 / 60  # Spearman's rho over nine maps moves in steps of 1/60
    cases = (value + step, value, value - step)
    for m, expected in zip(cases, EXPECTED[claim.threshold.rule]):
        e = AT_MARGIN[key](m)
        assert claim.margin(e) == pytest.approx(m, abs=1e-12), (key, m)
        ok, numbers = claim.check(e)
        assert ok == expected, (key, m, claim.threshold, numbers)
        # chapter 8's table and the multiverse's verdict table say the same
        row = evaluate_claims({"identified": e.table}, {"identified": e.degrees})
        assert (row.loc[row["claim"] == claim.text, "identified"].item() == "holds") == expected
        v = rc.verdicts({"r": e})
        assert v.loc[v["claim"] == key, "holds"].item() == expected
        # and every other claim still holds: the case moves this claim's margin only
        others = [c.key for c in CLAIMS if c.key != key and not c.holds(e)]
        assert not others, (key, m, others)


def test_the_explanations_use_the_same_thresholds():
    # at the threshold of a strict claim, its explanation names the map as failing
    why = get_claim("idl_q_share").explain(_idl_q_share(0.05))
    assert why.startswith("PTG: 5.0%")
    assert "stays below 5%" in get_claim("idl_q_share").explain(_idl_q_share(0.05 - 2**-20))
    assert "TTG: within 1 (+1.00)" in get_claim("idl_near_jsal").explain(_idl_near_jsal(1.0))
    assert "TTG: gap" in get_claim("idl_near_jsal").explain(_idl_near_jsal(1.0 + 2**-20))
    assert get_claim("il_good_large").explain(_il_good_large(15.0)).startswith("SUNY: IL reward")
    assert get_claim("il_good_large").explain(_il_good_large(15.0 + 2**-20)).startswith("IL above")
    assert "IDL ahead on all 8 maps" in get_claim("idl_beats_il").explain(_idl_beats_il(2**-7))
    assert "fails on 1 of 8" in get_claim("idl_beats_il").explain(_idl_beats_il(0.0))
    assert "joint Q values are not learnt" in get_claim("jsal_degrades_cmu").explain(
        _jsal_degrades_cmu(5.0 + 2**-20)
    )
    assert "JSAL learns CMU" in get_claim("jsal_degrades_cmu").explain(_jsal_degrades_cmu(5.0))
    assert get_claim("step_order").explain(_step_order(0.0)).startswith("HG: JSAL's 12.0")
    assert (
        get_claim("idl_fewer_collisions")
        .explain(_idl_fewer_collisions(0.0))
        .startswith("IDL collides least")
    )
    assert (
        get_claim("idl_fewer_collisions")
        .explain(_idl_fewer_collisions(-(2**-7)))
        .startswith("HG: CL1")
    )
    assert get_claim("idl_beats_cl").explain(_idl_beats_cl(0.0)).startswith("TR:")
    assert get_claim("idl_q_below_cl").explain(_idl_q_below_cl(0.0)).startswith("IDL adds")


def test_idl_beats_il_leaves_suny_out():
    """The paper: IDL does better everywhere "with the exception of domain SUNY where
    coordination is not necessary at all"; so IDL below IL on SUNY does not fail the claim,
    on any other map it does."""
    claim = get_claim("idl_beats_il")
    t = base_table()
    put(t, "SUNY", "IDL", "reward", 17.0)  # IL 18
    assert claim.holds(evidence(t)) and "SUNY" not in claim.numbers(evidence(t))
    for d in ("CMU", "HG"):
        t = base_table()
        put(t, d, "IDL", "reward", 9.0)
        assert not claim.holds(evidence(t)), d


def test_jsals_interval_must_beat_the_widest_other():
    t = base_table()
    put(t, "HG", "JSAL", "steps_ci95", 0.9)  # wider than CL1's 0.5 and IDL's 0.25, not IL's 1
    assert not get_claim("jsal_unstable").holds(evidence(t))
    assert "HG widest: IL (1.00)" in get_claim("jsal_unstable").numbers(evidence(t))


def test_decimal_equalities_count_as_equalities():
    """Six-digit decimals whose float difference misses the threshold by a rounding."""
    assert 8.05 - 3.05 > 5.0 and 2.14 - 1.14 > 1.0 and 16.01 - 1.01 > 15.0  # in floats
    t = base_table()
    put(t, "CMU", "IL", "reward", 8.05)
    put(t, "CMU", "JSAL", "reward", 3.05)  # IL - JSAL = 5 in decimals: not "> 5"
    assert not get_claim("jsal_degrades_cmu").holds(evidence(t))
    t = base_table()
    put(t, "HG", "JSAL", "reward", 2.14)
    put(t, "HG", "IDL", "reward", 1.14)  # a gap of 1 in decimals: "<= 1" holds
    put(t, "HG", "IL", "reward", 0.5)
    assert get_claim("idl_near_jsal").holds(evidence(t))


def test_missing_numbers_fail_every_claim():
    t = base_table()
    t["reward"] = np.nan
    t["steps_ci95"] = np.nan
    t["q_values"] = np.nan
    t["steps"] = np.nan
    t["collision_fraction"] = np.nan
    e = evidence(t, pd.DataFrame())
    for c in CLAIMS:
        assert not c.holds(e), c.key
    # without IDL's degrees Fig. 7's claims fail and say why
    for key in ("dependence_at_doorways", "dependence_lower_tr"):
        assert get_claim(key).check(evidence(degrees=pd.DataFrame())) == (False, "no IDL degrees")


def test_jsals_interval_when_the_others_are_missing():
    t = base_table()
    for a in ("IL", "CL1", "CL2", "IDL"):
        for d in SMALL_DOMAINS:
            put(t, d, a, "steps_ci95", np.nan)  # no interval: only JSAL's is there
    assert get_claim("jsal_unstable").holds(evidence(t))
    put(t, "HG", "JSAL", "steps_ci95", np.nan)
    assert not get_claim("jsal_unstable").holds(evidence(t))


def test_a_threshold_checks_its_rule():
    with pytest.raises(ValueError, match="rule must be one of"):
        Threshold(1.0, "=>")
    assert str(Threshold(0.05, "<")) == "< 0.05" and str(Threshold(1.0, "<=")) == "<= 1"
    t = Threshold(1.0, "<=")
    assert t.holds(1.0 + 1e-10) and not t.holds(1.0 + 1e-8) and not t.holds(float("nan"))
    assert Threshold(0.0, ">").holds(float("inf")) and not Threshold(0.0, ">").holds(1e-10)


# ------------------------------------------------------------------ the multiverse's copies


def test_the_specification_curves_use_the_claims_own_thresholds():
    """A headline claim's margin is its claim's (the same object), so the two can never
    disagree, not even at equality: before they were one copy each, and at a Q share of
    exactly 0.05 the curve said "holds" (<= 0.05) while chapter 8 said "fails" (< 0.05)."""
    for m in rc.MARGINS:
        assert m.source is get_claim(m.claim)
        assert m.rule == str(m.source.threshold)
    found = {
        "at": _idl_q_share(0.05),
        "below": _idl_q_share(0.05 - 2**-20),
        "gap-at": _idl_near_jsal(1.0),
        "cl-at": _idl_beats_cl(0.0),
    }
    table = rc.margins(found, {})
    verdicts = rc.verdicts(found).set_index(["reading_id", "claim"])["holds"]
    for _, row in table.iterrows():
        assert row["holds"] == verdicts[(row["reading_id"], row["claim"])], row.to_dict()
    share = table[(table["claim"] == "idl_q_share")].set_index("reading_id")["holds"]
    assert not share["at"] and share["below"]
    assert table.set_index(["reading_id", "claim"]).loc[("gap-at", "idl_near_jsal"), "holds"]


def sweep_verdicts(holding: dict[str, int], readings: int = 30) -> pd.DataFrame:
    """A verdict table of ``readings`` readings in which each claim named holds under that
    many of them (every other claim under all)."""
    rows = []
    for c in CLAIMS:
        k = holding.get(c.key, readings)
        rows += [
            {"reading_id": f"r{i:02d}", "claim": c.key, "holds": i < k, "numbers": ""}
            for i in range(readings)
        ]
    return pd.DataFrame(rows)


@pytest.mark.parametrize(
    "holds, readings, word",
    [
        (27, 30, "robust"),  # 0.9 exactly
        (28, 30, "robust"),
        (26, 30, "hinges on a guess"),
        (9, 10, "robust"),
        (3, 30, "fails throughout"),  # 0.1 exactly: 1 - 0.9 is 0.09999999999999998 in floats
        (1, 10, "fails throughout"),
        (4, 30, "hinges on a guess"),
        (2, 30, "fails throughout"),
        (0, 30, "fails throughout"),
        (30, 30, "robust"),
        (15, 30, "hinges on a guess"),
    ],
)
def test_the_robust_verdict_at_its_thresholds(holds, readings, word):
    assert robustness.robust_verdict(holds, readings) == word


def test_the_conclusion_at_exactly_27_and_3_of_30_readings():
    verdicts = sweep_verdicts({"idl_beats_il": 27, "step_order": 3, "idl_near_jsal": 26})
    readings = pd.DataFrame(
        {
            "reading_id": [f"r{i:02d}" for i in range(30)],
            "name": [f"r{i:02d}" for i in range(30)],
            "environment.step_cap": [250 if i < 15 else 1000 for i in range(30)],
        }
    )
    claims = robustness.SweepClaims(readings, pd.DataFrame(), {}, verdicts, pd.DataFrame())
    words = robustness.conclusion(claims).set_index("claim")
    assert words.loc["idl_beats_il", "verdict"] == "robust"
    assert words.loc["step_order", "verdict"] == "fails throughout"
    assert words.loc["idl_near_jsal", "verdict"] == "hinges on a guess"
    assert words.loc["step_order", "robust share"] == 0.1
    with pytest.raises(ValueError, match="at least one reading"):
        robustness.robust_verdict(0, 0)


def test_robust_shares_over_a_subset_of_readings():
    verdicts = sweep_verdicts({"idl_beats_il": 27, "step_order": 3}, readings=30)
    subset = [f"r{i:02d}" for i in range(20, 30)]  # the ten readings it fails under, and more
    shares = rc.robust_shares(verdicts, subset).set_index("claim")
    assert shares.loc["idl_beats_il", "readings"] == 10
    assert shares.loc["idl_beats_il", "holds"] == 7 and shares.loc["idl_beats_il", "share"] == 0.7
    assert shares.loc["step_order", "holds"] == 0
    assert shares.loc["il_good_large", "share"] == 1.0
    assert shares.index.tolist() == [c.key for c in CLAIMS]  # the claims' order
    everyone = rc.robust_shares(verdicts).set_index("claim")
    assert everyone.loc["idl_beats_il", "readings"] == 30
    assert everyone.loc["idl_beats_il", "holds"] == 27
    only_one = rc.robust_shares(verdicts, ["r00"]).set_index("claim")
    assert (only_one["readings"] == 1).all() and only_one.loc["step_order", "holds"] == 1


def test_the_margin_summary_states_each_claims_own_rule():
    found = {"a": _idl_q_share(0.04), "b": _idl_q_share(0.05)}
    claims = robustness.SweepClaims(
        pd.DataFrame(), pd.DataFrame(), found, rc.verdicts(found), rc.margins(found, {})
    )
    summary = robustness.margin_summary(claims).set_index("claim")
    assert summary["holds if"].to_dict() == {
        "idl_near_jsal": "<= 1",
        "idl_beats_cl": "> 0",
        "idl_q_share": "< 0.05",
    }
    assert summary.loc["idl_q_share", "share"] == 0.5  # 0.04 holds, 0.05 does not
    assert summary.loc["idl_q_share", "highest"] == pytest.approx(0.05)


def test_the_large_and_small_maps():
    # the constructed table covers exactly the paper's maps and approaches
    t = base_table()
    assert set(t["domain"]) == set(SMALL_DOMAINS + LARGE_DOMAINS)
    assert len(t) == 45
