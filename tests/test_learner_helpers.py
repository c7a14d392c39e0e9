"""The learners' small compiled helpers, one by one: Q(lambda)'s traces (``traces.py``), JSAL's
greedy choice and bootstrap maximum under ``jsal_arrived``, and IDL's diffusion (eq. (11)),
Algorithm 3's step (``adjust_degrees``) and its normalisation (eq. (13), ``normalise_xi``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coordlearn.env import rng
from coordlearn.env.config import DynamicsConfig, kernel_args
from coordlearn.env.domains import load_domain
from coordlearn.learners import traces
from coordlearn.learners.idl import adjust_degrees, diffusion_matrix, normalise_xi
from coordlearn.learners.jsal import jsal_greedy, jsal_max
from coordlearn.params import Parameters

# ------------------------------------------------------------------ traces.py


def test_a_visit_sets_a_replacing_trace_once():
    e, buf, nbuf = traces.allocate(2, 10)
    traces.visit(e, buf, nbuf, 0, 3)
    traces.visit(e, buf, nbuf, 0, 3)  # replacing: still 1, listed once
    traces.visit(e, buf, nbuf, 0, 7)
    traces.visit(e, buf, nbuf, 1, 3)  # the other learner's list is its own
    assert nbuf.tolist() == [2, 1] and buf[0, :2].tolist() == [3, 7] and buf[1, 0] == 3
    assert e[0, 3] == e[0, 7] == e[1, 3] == 1.0 and e.sum() == 3.0


def test_apply_moves_every_traced_entry_and_decays_the_traces():
    e, buf, nbuf = traces.allocate(1, 10)
    q = np.zeros(10)
    traces.visit(e, buf, nbuf, 0, 2)
    traces.apply(q, e, buf, nbuf, 0, 0.5, 0.76)  # Q += 0.5 * 1, then e = 0.76
    traces.visit(e, buf, nbuf, 0, 5)
    traces.apply(q, e, buf, nbuf, 0, 1.0, 0.76)  # Q[2] += 1 * 0.76, Q[5] += 1 * 1
    assert q[2] == pytest.approx(0.5 + 0.76) and q[5] == 1.0
    assert e[0, 2] == pytest.approx(0.76**2) and e[0, 5] == pytest.approx(0.76)
    assert q.sum() == pytest.approx(0.5 + 0.76 + 1.0)


def test_a_trace_below_the_floor_is_dropped_and_clear_cuts_all():
    e, buf, nbuf = traces.allocate(1, 4)
    q = np.zeros(4)
    traces.visit(e, buf, nbuf, 0, 1)
    traces.visit(e, buf, nbuf, 0, 2)
    decay = 0.76  # gamma * lambda: 0.76 ** 33 = 1.16e-4 is kept, 0.76 ** 34 = 8.8e-5 is not
    for _ in range(33):
        traces.apply(q, e, buf, nbuf, 0, 0.0, decay)
    assert nbuf[0] == 2 and e[0, 1] == pytest.approx(decay**33)
    assert e[0, 1] > traces.TRACE_FLOOR
    traces.apply(q, e, buf, nbuf, 0, 0.0, decay)
    assert nbuf[0] == 0 and (e == 0.0).all()
    traces.visit(e, buf, nbuf, 0, 3)
    traces.clear(e, buf, nbuf, 0)  # an exploratory action: every trace cut
    assert nbuf[0] == 0 and (e == 0.0).all()
    # the list never needs more than TRACE_LENGTH entries: one joins per step, and after
    # 34 steps of decay 0.76 the oldest is gone
    assert 34 < traces.TRACE_LENGTH and math.log(traces.TRACE_FLOOR) / math.log(decay) < 34


# ------------------------------------------------------------------ JSAL's helpers


def kernel(**changes):
    return kernel_args(Parameters(), DynamicsConfig(**changes))


ROW = np.array([float(v) for v in (3, 9, 2, 1, 7, 0, 0, 0, 8, 0, 0, 0, 5, 0, 0, 6)])
# a1 * 4 + a2: the maximum 9 is (0, 1); among a2 = 0 ((0,0) 3, (1,0) 7, (2,0) 8, (3,0) 5) it
# is 8 = (2, 0); among a1 = 0 ((0,0) 3, (0,1) 9, (0,2) 2, (0,3) 1) it is 9 = (0, 1)


@pytest.mark.parametrize("arrived", ["free", "fixed"])
def test_jsal_greedy_with_both_robots_ranges_over_all_16(arrived):
    k = kernel(jsal_arrived=arrived, tie_break="first")
    assert jsal_greedy(ROW, True, True, k, rng.stream(0)) == 1
    assert jsal_max(ROW, True, True, k) == 9.0


def test_jsal_greedy_holds_an_arrived_robots_part_at_the_first_action():
    fixed, free = kernel(jsal_arrived="fixed", tie_break="first"), kernel(tie_break="first")
    stream = rng.stream(0)
    # robot 2 arrived: only (a1, 0) compete, the best is (2, 0) = 8
    assert jsal_greedy(ROW, True, False, fixed, stream) == 8
    assert jsal_max(ROW, True, False, fixed) == 8.0
    # robot 1 arrived: only (0, a2) compete, the best is (0, 1) = 1
    assert jsal_greedy(ROW, False, True, fixed, stream) == 1
    assert jsal_max(ROW, False, True, fixed) == 9.0
    row = ROW.copy()
    row[1] = -1.0  # now (0, 0) = 3 is the best with a1 = 0
    assert jsal_greedy(row, False, True, fixed, stream) == 0
    assert jsal_max(row, False, True, fixed) == 3.0
    # free: the arrived part is ignored, the greedy choice ranges over all 16
    assert jsal_greedy(ROW, True, False, free, stream) == 1


def test_jsal_greedy_breaks_ties_among_the_allowed_entries_only():
    fixed = kernel(jsal_arrived="fixed", tie_break="random")
    row = np.zeros(16)
    row[[4, 12]] = 1.0  # (1, 0) and (3, 0) tie
    row[5] = 2.0  # (1, 1) is larger but not allowed when robot 2 has arrived
    stream = rng.stream(1)
    picks = {jsal_greedy(row, True, False, fixed, stream) for _ in range(200)}
    assert picks == {4, 12}


# ------------------------------------------------------------------ IDL's helpers


def test_the_diffusion_of_equation_11_on_hg():
    hg = load_domain("HG")
    f = diffusion_matrix(hg)
    n = hg.n_cells
    assert f.shape == (n, n)
    np.testing.assert_array_equal(f, f.T)
    np.testing.assert_allclose(np.diag(f), 1.0 / math.sqrt(2.0 * math.pi))
    assert (f > 0).all() and f.max() == pytest.approx(0.3989422804014327)
    a, b = hg.cell(0, 0), hg.cell(2, 3)  # squared distance 2^2 + 3^2 = 13
    assert f[a, b] == pytest.approx(math.exp(-6.5) / math.sqrt(2.0 * math.pi))
    # it falls with the distance: a neighbour gets e^-0.5 of the peak, a diagonal e^-1
    assert f[hg.cell(0, 0), hg.cell(1, 0)] / f[a, a] == pytest.approx(math.exp(-0.5))
    assert f[hg.cell(0, 0), hg.cell(1, 1)] / f[a, a] == pytest.approx(math.exp(-1.0))


def test_normalise_xi_is_one_minus_psi_over_its_maximum():
    psi = np.array([1.0, 2.0, 4.0, 0.0])
    xi = np.ones(4)
    normalise_xi(psi, xi)
    np.testing.assert_array_equal(xi, [0.75, 0.5, 0.0, 1.0])
    untouched = np.array([0.3, 0.7])
    normalise_xi(np.zeros(2), untouched)  # no collision yet: xi stays as it was
    np.testing.assert_array_equal(untouched, [0.3, 0.7])


def test_adjust_degrees_decays_every_trace_and_credits_the_trajectory():
    f = np.array([[1.0, 0.5, 0.25], [0.5, 1.0, 0.5], [0.25, 0.5, 1.0]])
    trace = np.array([2.0, 0.0, 1.0])
    psi = np.array([0.0, 1.0, 0.0])
    xi = np.ones(3)
    in_traj = np.array([False, True, False])
    # a collision in cell 0: traces 0.5 * (2, 0, 1) + (0, 1, 0) = (1, 1, 0.5);
    # psi += trace * f[0] = (1 * 1, 1 + 1 * 0.5, 0.5 * 0.25) = (1, 1.5, 0.125)
    adjust_degrees(0, in_traj, trace, psi, xi, f, 0.5, False)
    np.testing.assert_array_equal(trace, [1.0, 1.0, 0.5])
    np.testing.assert_array_equal(psi, [1.0, 1.5, 0.125])
    np.testing.assert_array_equal(xi, 1.0)  # not normalised now
    adjust_degrees(2, np.zeros(3, np.bool_), trace, psi, xi, f, 1.0, True)
    # traces unchanged (decay 1, no trajectory); psi += (0.25, 0.5, 0.5)
    np.testing.assert_array_equal(psi, [1.25, 2.0, 0.625])
    np.testing.assert_array_equal(xi, [1 - 1.25 / 2.0, 0.0, 1 - 0.625 / 2.0])


# ------------------------------------------------------------------ CL's optimistic estimate


def test_the_optimistic_estimate_reads_the_partners_other_cells_only():
    """est(a_i) = the largest created joint entry with robot i at s_i and the partner in
    another cell of C (the CL module's step 4): a joint state with both robots in s_i (created
    by a collision that bootstraps from the cell moved into) is not a place the unobserved
    partner can be, and entries not created yet are not read."""
    from coordlearn.learners.cl import optimistic_row

    n = 4
    joint = np.zeros((n, n, 16))
    created = np.zeros((n, n, 16), dtype=np.bool_)
    members = np.array([0, 1, 2, 0])  # C = {0, 1, 2}, the first 3 entries
    est = np.zeros(4)
    joint[1, 2] = np.arange(16.0)  # robot 1 in 1, robot 2 in 2: a1 * 4 + a2
    created[1, 2] = True
    joint[1, 1] = 100.0  # both in cell 1: must not count
    created[1, 1] = True
    joint[1, 0] = 50.0  # not created: must not count
    assert optimistic_row(0, 1, members, 3, joint, created, est)
    np.testing.assert_array_equal(est, [3.0, 7.0, 11.0, 15.0])  # max over a2 of a1 * 4 + a2
    # robot 2 in cell 2: its own part is a2, the entries (1, 2, a1 * 4 + a2), max over a1
    assert optimistic_row(1, 2, members, 3, joint, created, est)
    np.testing.assert_array_equal(est, [12.0, 13.0, 14.0, 15.0])
    # nothing created with robot 1 in cell 0: no estimate (the robot falls back to Q_i)
    assert not optimistic_row(0, 0, members, 3, joint, created, est)
