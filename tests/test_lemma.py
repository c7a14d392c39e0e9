"""Lemma 1 of the paper (Chapter 4): the independent degree xi, on random instances."""

import math

import numpy as np
import pytest

from coordlearn.paper.lemma import (
    COUNTEREXAMPLE,
    DEGENERATE,
    NO_SOLUTION,
    Instance,
    check_instance,
    check_many,
    independent_degree,
    interval_solutions,
    random_instance,
    solutions,
    xi_of_weight,
)


def test_lemma_holds_on_1000_random_instances_satisfying_the_assumption():
    frame = check_many(1000, seed=0)
    assert len(frame) == 1000
    assert (frame["product"] >= 0).all()
    assert frame["in_interval"].all()  # xi in [min(mu, nu), max(mu, nu)]
    assert frame[
        "identity"
    ].all()  # (8): nu A + mu B + (1-nu) C + (1-mu) D = xi (A+B) + (1-xi)(C+D)
    assert frame["residual"].max() < 1e-10


def test_edge_cases_with_one_gap_zero_are_drawn_and_hold():
    frame = check_many(1000, seed=0)
    edge = frame[(frame["A"] == frame["C"]) | (frame["B"] == frame["D"])]
    assert len(edge) > 20
    assert edge["in_interval"].all() and edge["identity"].all()


def test_without_the_assumption_xi_leaves_the_interval_but_8_still_holds():
    frame = check_many(1000, seed=1, assumption=False)
    assert (frame["product"] < 0).all()
    assert not frame["in_interval"].any()
    assert frame["identity"].all()


def test_the_counterexample_really_violates_the_assumption():
    inst = COUNTEREXAMPLE
    assert (inst.A - inst.C) * (inst.B - inst.D) < 0
    xi = independent_degree(inst)
    assert xi == pytest.approx(1.4)
    assert not (min(inst.mu, inst.nu) <= xi <= max(inst.mu, inst.nu))
    assert not 0.0 <= xi <= 1.0
    assert inst.q_value() == pytest.approx(inst.decomposed(xi))  # xi still solves (8)
    assert check_instance(inst)["in_interval"] is False


def test_no_solution_when_the_denominator_vanishes_and_the_degrees_differ():
    inst = NO_SOLUTION
    assert inst.product < 0 and inst.denominator == 0 and inst.mu != inst.nu
    assert math.isnan(independent_degree(inst))
    gaps = {round(inst.q_value() - inst.decomposed(xi), 12) for xi in np.linspace(-2, 3, 11)}
    assert gaps == {round((inst.nu - inst.mu) * (inst.A - inst.C), 12)} and 0.0 not in gaps


def test_degenerate_instance_every_xi_solves_8():
    inst = DEGENERATE
    assert inst.product == 0 and inst.denominator == 0
    for xi in np.linspace(-2, 3, 11):
        assert inst.q_value() == pytest.approx(inst.decomposed(xi))


def test_xi_is_the_weighted_average_of_the_degrees():
    rng = np.random.default_rng(7)
    for _ in range(200):
        inst = random_instance(rng)
        w = (inst.A - inst.C) / inst.denominator
        assert independent_degree(inst) == pytest.approx(float(xi_of_weight(w, inst.mu, inst.nu)))


def test_random_instances_are_reproducible():
    a, b = check_many(50, seed=5), check_many(50, seed=5)
    assert a.equals(b)


def test_equal_degrees_give_xi_equal_to_them():
    inst = Instance(A=3.0, B=-1.0, C=1.0, D=-4.0, mu=0.3, nu=0.3)
    assert independent_degree(inst) == pytest.approx(0.3)


def test_solutions_counts_the_cases_of_the_precise_lemma():
    assert solutions(COUNTEREXAMPLE) == "one"
    assert solutions(NO_SOLUTION) == "none"
    assert solutions(DEGENERATE) == "every"


def test_interval_solutions_agrees_with_the_precise_lemma():
    assert interval_solutions(COUNTEREXAMPLE) == "none"  # its one xi, 1.4, lies outside
    assert interval_solutions(NO_SOLUTION) == "none"
    assert interval_solutions(DEGENERATE) == "all"
    inside = Instance(A=3.0, B=2.0, C=1.0, D=1.0, mu=0.8, nu=0.2)
    assert interval_solutions(inside) == "one"
    # In the degenerate case every xi of the interval solves (8), as Definition 2 asks.
    lo, hi = sorted((DEGENERATE.mu, DEGENERATE.nu))
    for xi in np.linspace(lo, hi, 7):
        assert DEGENERATE.q_value() == pytest.approx(DEGENERATE.decomposed(xi))
