"""The numbers behind every claim's verdict, word for word, on the constructed table of
``test_claims_thresholds`` (whose values are worked out by hand in the comments): chapter 8
prints these strings beside each verdict, so a wrong map, approach or column in them is a
wrong table in the book even where the verdict is right."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from coordlearn.experiment.readings import get_reading
from coordlearn.paper.claims import CLAIMS, COLLISION_COST, Evidence, cell_value, conflict_cells
from coordlearn.paper.claims import get_claim as claim
from test_claims_thresholds import JSAL_Q, base_table, evidence, put


def _mean_dependence(d: str, inside: float, outside: float) -> float:
    # robot 1's mean 1 - xi over the map: `inside` on the k shared cells, `outside` elsewhere
    n = get_reading("identified").domain(d).n_cells
    k = len(conflict_cells(d, "identified"))
    return (inside * k + outside * (n - k)) / n


def test_the_shared_cells_the_dependence_means_rest_on():
    # HG's doorway, TTG's tunnel and TR's crossing under the identified reading: 5, 5, 8
    counts = {d: len(conflict_cells(d, "identified")) for d in ("HG", "TTG", "TR")}
    assert counts == {"HG": 5, "TTG": 5, "TR": 8}


def test_every_claims_numbers_on_the_base_table():
    e = evidence()
    # IDL's Q values are JSAL's 16 N^2 over 100: 70.56, 100, 207.36 on HG, TTG, TR
    q = {d: f"{JSAL_Q[d] / 100:.0f}" for d in ("HG", "TTG", "TR")}
    mean = {
        "HG": _mean_dependence("HG", 0.75, 0.5),
        "TTG": _mean_dependence("TTG", 0.75, 0.5),
        "TR": _mean_dependence("TR", 0.5, 0.25),
    }
    expected = {
        "idl_beats_il": "HG 16.00 vs 10.00; TTG 15.50 vs 10.00; TR 15.00 vs 10.00; "
        "ISR 19.00 vs 18.00; MIT 19.00 vs 18.00; PTG 19.00 vs 18.00; CIT 19.00 vs 18.00; "
        "CMU 19.00 vs 18.00",
        "idl_near_jsal": "HG gap +0.00; TTG gap +0.00; TR gap +0.00",
        "idl_beats_cl": "HG 16.00 vs best CL 11.00; TTG 15.50 vs best CL 11.00; "
        "TR 15.00 vs best CL 11.00",
        "idl_fewer_collisions": "HG 0.25 vs 0.50; TTG 0.25 vs 0.50; TR 0.25 vs 0.50",
        "jsal_degrades_cmu": "JSAL 4.00 vs IL 18.00",
        "jsal_worse_when_larger": "Spearman rho(Q values, reward) = -1.00 over the nine maps",
        "idl_q_share": "largest share 1.0% (HG)",
        "idl_q_below_cl": f"HG {q['HG']} vs 1000; TTG {q['TTG']} vs 1000; TR {q['TR']} vs 1000",
        "step_order": "; ".join(
            f"{d} IL, IDL, JSAL: 10.0 < 12.0 < 14.0" for d in ("HG", "TTG", "TR")
        ),
        "jsal_unstable": "HG widest: JSAL (2.00); TTG widest: JSAL (2.00); TR widest: JSAL (2.00)",
        "il_good_large": "MIT 18.00; CIT 18.00; SUNY 18.00; CMU 18.00",
        "dependence_at_doorways": "HG 0.75 vs 0.50; TTG 0.75 vs 0.50; TR 0.50 vs 0.25",
        "dependence_lower_tr": "; ".join(f"{d} {mean[d]:.3f}" for d in ("HG", "TTG", "TR")),
    }
    assert q == {"HG": "71", "TTG": "100", "TR": "207"}
    assert f"{mean['HG']:.3f} {mean['TTG']:.3f} {mean['TR']:.3f}" == "0.560 0.550 0.306"
    assert {c.key: c.numbers(e) for c in CLAIMS} == expected


def test_the_step_order_prints_the_signs_that_hold_once_rounded():
    # Step is printed to one decimal, and the sign between two numbers is the one between
    # the printed numbers: 10.04 and 10.01 print as 10.0 = 10.0, 10.34 as 10.3 = 10.3
    t = base_table()
    for d, (il, idl, js) in {"HG": (10.04, 10.01, 9.0), "TR": (10.4, 10.3, 10.34)}.items():
        put(t, d, "IL", "steps", il)
        put(t, d, "IDL", "steps", idl)
        put(t, d, "JSAL", "steps", js)
    assert claim("step_order").numbers(evidence(t)) == (
        "HG IL, IDL, JSAL: 10.0 = 10.0 > 9.0; TTG IL, IDL, JSAL: 10.0 < 12.0 < 14.0; "
        "TR IL, IDL, JSAL: 10.4 > 10.3 = 10.3"
    )


def test_the_q_value_numbers_name_each_maps_idl_and_smaller_cl():
    t = base_table()
    put(t, "HG", "CL1", "q_values", 900.0)  # the smaller CL on HG is CL1, on TR CL2
    put(t, "TR", "CL2", "q_values", 800.0)
    put(t, "TTG", "IDL", "q_values", 123.4)
    assert claim("idl_q_below_cl").numbers(evidence(t)) == (
        "HG 71 vs 900; TTG 123 vs 1000; TR 207 vs 800"
    )


def test_the_dependence_numbers_keep_inside_and_outside_apart():
    xi = evidence().degrees.copy()
    g = (xi["domain"] == "TTG") & (xi["robot"] == 1)
    shared = set(conflict_cells("TTG", "identified").tolist())
    xi.loc[g & xi["cell"].isin(shared), "independent_degree"] = 1.0 - 0.875
    xi.loc[g & ~xi["cell"].isin(shared), "independent_degree"] = 1.0 - 0.125
    e = evidence(degrees=xi)
    assert claim("dependence_at_doorways").numbers(e) == (
        "HG 0.75 vs 0.50; TTG 0.88 vs 0.12; TR 0.50 vs 0.25"
    )
    ttg = _mean_dependence("TTG", 0.875, 0.125)
    assert claim("dependence_lower_tr").numbers(e).split("; ")[1] == f"TTG {ttg:.3f}"
    # without IDL degrees, both say so instead of printing numbers
    bare = evidence(degrees=pd.DataFrame())
    for key in ("dependence_at_doorways", "dependence_lower_tr"):
        assert claim(key).numbers(bare) == "no IDL degrees"
        assert math.isnan(claim(key).margin(bare))


def test_the_share_of_cells_above_one_half_explains_the_tr_claim():
    # TR's dependence is 0.5 on its 8 shared cells and 0.25 elsewhere: no cell above 0.5;
    # HG's and TTG's 0.75 on the shared cells: 5 of 21 and 5 of 25 cells
    why = claim("dependence_lower_tr").explain(evidence())
    assert (
        why == "HG: 24% of cells above 0.5; TTG: 20% of cells above 0.5; TR: 0% of cells above 0.5"
    )


def test_the_near_jsal_explanation_counts_collisions_at_seven_tenths_of_the_gap():
    # TTG: JSAL 15.5 - IDL 13.4 = a gap of 2.1, IDL's collisions 0.299 - 0.25 = 0.049 more,
    # which cost 30 x 0.049 = 1.47 = 0.7 x 2.1 in floats too: at the rule's edge, counted
    t = base_table()
    put(t, "TTG", "IDL", "reward", 13.4)
    put(t, "TTG", "IDL", "collision_fraction", 0.299)
    put(t, "TTG", "JSAL", "collision_fraction", 0.25)
    gap, dc = 15.5 - 13.4, 0.299 - 0.25
    assert COLLISION_COST * dc == 0.7 * gap  # the case is at the edge in floats
    why = claim("idl_near_jsal").explain(evidence(t)).split("; ")[1]
    assert why == "TTG: gap +2.10, of which extra collisions +1.47"


def test_cell_value_reads_the_first_row_and_nan_where_there_is_none():
    t = pd.DataFrame(
        {"domain": ["HG", "HG", "TR"], "approach": ["IL", "IL", "IL"], "reward": [1.0, 2.0, 3.0]}
    )
    assert cell_value(t, "HG", "IL", "reward") == 1.0
    assert cell_value(t, "TR", "IL", "reward") == 3.0
    assert math.isnan(cell_value(t, "TR", "IDL", "reward"))
    e = Evidence(t, pd.DataFrame(), "x")
    assert e.value("HG", "IL", "reward") == 1.0
    assert math.isnan(e.value("CMU", "IL", "reward"))
    with pytest.raises(KeyError):
        e.value("HG", "IL", "steps")


def test_the_shared_cells_follow_the_evidences_own_reading():
    # a reading of a sweep may move the robots: its shared cells are its own, not those of
    # the reading it is named after (the literal and identified readings place MIT's,
    # PTG's, CIT's and SUNY's robots differently)
    literal = get_reading("literal")
    e = Evidence(base_table(), pd.DataFrame(), "identified", literal)
    moved = [
        d
        for d in ("MIT", "PTG", "CIT", "SUNY")
        if conflict_cells(d, literal).tolist() != conflict_cells(d, "identified").tolist()
    ]
    assert moved
    for d in moved + ["HG", "TTG", "TR"]:
        assert e.shared_cells(d).tolist() == conflict_cells(d, literal).tolist()
