"""The claims' explanations and numbers word for word (``Claim.explain``, ``Claim.numbers``,
:func:`claims.check_on_maps`), on the constructed table of ``test_claims_thresholds`` on which
every claim holds with room to spare, and on copies of it moved so that one or two maps fail:
which maps are named, the cause given for each, the numbers printed."""

from __future__ import annotations

import pandas as pd
import pytest

from coordlearn.env.domains import DOMAIN_NAMES, LARGE_DOMAINS, SMALL_DOMAINS, load_domain
from coordlearn.experiment.readings import get_reading
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper.claims import Evidence, check_on_maps, conflict_cells, get_claim
from test_claims_thresholds import (
    JSAL_Q,
    base_degrees,
    base_table,
    evidence,
    put,
    put_dependence,
)

# ....................................................................... the explanations' words

PAPER = paper_tables()


def explain(key: str, e: Evidence) -> str:
    return get_claim(key).explain(e)


def test_why_idl_beats_il_in_words_and_the_cause_of_each_failing_map():
    assert explain("idl_beats_il", evidence()) == "IDL ahead on all 8 maps (smallest margin 1.00)"
    t = base_table()
    put(t, "ISR", "IDL", "reward", 17.0)  # IL 18: a gap of 1, IDL collides less (0.25)
    put(t, "MIT", "IDL", "reward", 14.25)  # a gap of 3.75
    put(t, "MIT", "IDL", "collision_fraction", 0.5625)  # 30 * 0.0625 = 1.875 = 3.75 / 2
    assert explain("idl_beats_il", evidence(t)) == (
        "fails on 2 of 8 maps: ISR: not collisions (0.250 vs 0.500) but fewer arrivals; "
        "MIT: IDL collides more (0.562 vs 0.500)"
    )
    # a few more collisions that explain less than half of the gap are not the cause
    put(t, "ISR", "IDL", "collision_fraction", 0.5 + 2**-7)  # 30 / 128 < 1 / 2
    assert explain("idl_beats_il", evidence(t)).startswith(
        "fails on 2 of 8 maps: ISR: not collisions (0.508 vs 0.500) but fewer arrivals; "
    )


def test_why_idl_beats_cl_and_fewer_collisions_list_each_failing_map():
    t = base_table()
    for d in ("HG", "TR"):
        put(t, d, "CL2", "reward", 30.0)
        put(t, d, "CL1", "collision_fraction", 0.125)
    assert explain("idl_beats_cl", evidence(t)) == (
        "HG: IDL collides more (0.250 vs 0.500) but fewer arrivals; "
        * 0
        + "HG: not collisions (0.250 vs 0.500) but fewer arrivals; "
        "TR: not collisions (0.250 vs 0.500) but fewer arrivals"
    )
    assert explain("idl_fewer_collisions", evidence(t)) == (
        "HG: CL1 0.125 < IDL 0.250; TR: CL1 0.125 < IDL 0.250"
    )
    assert explain("idl_beats_cl", evidence()) == "IDL ahead of both CL rows on HG, TTG and TR"


def test_why_jsal_size_asks_whether_the_trend_rests_on_cmu():
    assert explain("jsal_worse_when_larger", evidence()) == (
        "without CMU, rho = -1.00: the trend does not rest on CMU alone"
    )
    t = base_table()
    # the eight maps but CMU: reward ranks 5 3 8 1 6 2 7 4 against the sizes' 1 to 8,
    # sum d^2 = 84 = 8 (8^2 - 1) / 6, so rho = 0; with CMU the lowest, rho = -0.3
    for d, r in zip(DOMAIN_NAMES[:8], (5, 3, 8, 1, 6, 2, 7, 4)):
        put(t, d, "JSAL", "reward", 10.0 + r)
    why = explain("jsal_worse_when_larger", evidence(t))
    assert why.startswith("without CMU, rho = ") and why[19:24] in ("+0.00", "-0.00")
    assert why.endswith(": the trend rests mostly on the largest map")
    assert get_claim("jsal_worse_when_larger").margin(evidence(t)) == pytest.approx(-0.3)


def test_why_jsal_unstable_and_the_joint_states_of_idl():
    js = [
        float(PAPER.loc[(PAPER.domain == d) & (PAPER.approach == "JSAL"), "steps_ci95"].iloc[0])
        for d in SMALL_DOMAINS
    ]
    assert explain("jsal_unstable", evidence()) == (
        "our JSAL runs agree with one another: "
        f"HG: JSAL's Step interval 2.00 (paper {js[0]:.2f}); "
        f"TTG: JSAL's Step interval 2.00 (paper {js[1]:.2f}); "
        f"TR: JSAL's Step interval 2.00 (paper {js[2]:.2f})"
    )
    t = base_table()
    put(t, "TTG", "IDL", "q_values", 2000.0)  # above CL's 1000
    put(t, "TTG", "IDL", "states", 130.0)
    cells = load_domain("TTG").n_cells
    assert explain("idl_q_below_cl", evidence(t)) == (
        f"IDL adds a Q_c row at every first perception: TTG: {130.0 - cells:.1f} joint states"
        " per robot"
    )
    assert explain("idl_q_below_cl", evidence()) == (
        "IDL's Q table is the smaller one on HG, TTG and TR"
    )
    t = base_table()
    put(t, "PTG", "IDL", "q_values", JSAL_Q["PTG"] / 10)  # 10%
    put(t, "CMU", "IDL", "q_values", JSAL_Q["CMU"] / 5)  # 20%
    added = [
        float(PAPER.loc[(PAPER.domain == d) & (PAPER.approach == "IDL"), "states"].iloc[0])
        - float(PAPER.loc[(PAPER.domain == d) & (PAPER.approach == "IL"), "states"].iloc[0])
        for d in DOMAIN_NAMES
    ]
    ptg, cmu = (100.0 - load_domain(d).n_cells for d in ("PTG", "CMU"))
    assert explain("idl_q_share", evidence(t)) == (
        f"PTG: 10.0%, IDL holds {ptg:.1f} joint states per robot; "
        f"CMU: 20.0%, IDL holds {cmu:.1f} joint states per robot"
        f" (the paper: {min(added):.2f} to {max(added):.2f})"
    )


def noisy_degrees() -> pd.DataFrame:
    """The base degrees with rows no claim reads: robot 2's, CL1's and a large map's, all
    with dependence 1 (a claim that read them would show a peak of 1.00)."""
    xi = base_degrees()
    others = [
        xi.assign(robot=2),
        xi.assign(approach="CL1"),
        xi[xi["domain"] == "HG"].assign(domain="ISR"),
    ]
    return pd.concat([xi, *(o.assign(independent_degree=0.0) for o in others)])


def test_why_the_dependence_claims_hold_in_words():
    xi = noisy_degrees()
    shared = {d: len(conflict_cells(d, "identified")) for d in SMALL_DOMAINS}
    n = {d: get_reading("identified").domain(d).n_cells for d in SMALL_DOMAINS}
    assert explain("dependence_at_doorways", evidence(degrees=xi)) == (
        f"HG: {shared['HG']} shared cells, peak 0.75 on them; "
        f"TTG: {shared['TTG']} shared cells, peak 0.75 on them; "
        f"TR: {shared['TR']} shared cells, peak 0.50 on them"
    )
    # the dependence is 0.75 on the shared cells and 0.5 (not above 0.5) elsewhere; on TR
    # 0.5 and 0.25: no cell above 0.5
    assert explain("dependence_lower_tr", evidence(degrees=xi)) == (
        f"HG: {shared['HG'] / n['HG']:.0%} of cells above 0.5; "
        f"TTG: {shared['TTG'] / n['TTG']:.0%} of cells above 0.5; TR: 0% of cells above 0.5"
    )
    put_dependence(xi, "TTG", 0.25, 0.5)
    assert f"TTG: {shared['TTG']} shared cells, peak 0.50 off them" in explain(
        "dependence_at_doorways", evidence(degrees=xi)
    )
    for key in ("dependence_at_doorways", "dependence_lower_tr"):
        assert explain(key, evidence(degrees=pd.DataFrame())) == "no IDL degrees"
    # the margins read the same rows only
    assert get_claim("dependence_at_doorways").margin(evidence(degrees=noisy_degrees())) == 0.25
    assert get_claim("dependence_lower_tr").margin(evidence(degrees=noisy_degrees())) == (
        pytest.approx(get_claim("dependence_lower_tr").margin(evidence()))
    )


def test_a_spanning_claim_checked_on_some_maps_only():
    t = base_table()
    put(t, "MIT", "IDL", "reward", 17.0)  # below IL's 18 on MIT only
    e = evidence(t)
    assert check_on_maps("idl_beats_il", e, SMALL_DOMAINS) == (
        True,
        "HG 16.00 vs 10.00; TTG 15.50 vs 10.00; TR 15.00 vs 10.00",
    )
    ok, numbers = check_on_maps("idl_beats_il", e, LARGE_DOMAINS)
    assert not ok and numbers.startswith("ISR 19.00 vs 18.00; MIT 17.00 vs 18.00")
    assert "SUNY" not in numbers
    # a claim that does not span both tables is checked as it is
    assert check_on_maps("idl_near_jsal", e, LARGE_DOMAINS) == get_claim("idl_near_jsal").check(e)
    ok, numbers = check_on_maps("idl_q_share", e, ("HG", "CMU"))
    assert ok and numbers.startswith("largest share 1.0% (")
