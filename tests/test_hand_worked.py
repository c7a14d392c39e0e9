"""Hand-worked cases: Algorithm 3 (IDL's independent degrees) and a JSAL joint-state update on
a four-cell corridor, computed by hand in the comments, checked against the compiled learners
and against the oracles (``tests/oracle_learners.py``).

The corridor (one row, cells 0 to 3 at columns 0 to 3)::

    +-+-+-+-+
    |1 . . 2|     robot 1 starts in cell 0 and must reach cell 3,
    +-+-+-+-+     robot 2 starts in cell 3 and must reach cell 0.

With epsilon = 0, first-index ties in the paper's action order East, South, West, North, and
all Q values starting at the same value, every choice can be followed by hand: South and
North bump into the corridor's walls, and only East and West move.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import oracle_learners as ol
from coordlearn.env.domains import parse_map
from coordlearn.experiment.readings import LITERAL
from coordlearn.learners.idl import IDL, adjust_degrees, diffusion_matrix
from coordlearn.learners.jsal import JSAL
from coordlearn.params import Parameters

CORRIDOR = parse_map(
    "name: C4\ntitle: a corridor of four cells\nfigure: none\ncells: 4\ngoals: marked\n"
    "source: test\nconfidence: test\n\n+-+-+-+-+\n|1 b a 2|\n+-+-+-+-+\n",
    "corridor.txt",
).with_starts((0, 3), goals=(3, 0))
# epsilon = 0 and first ties: the runs below are fixed by hand (IDL still draws its tau and
# the unused epsilon uniforms, but xi = 1 never passes Algorithm 2's line 5: tau < 1)
PARAMS = Parameters(epsilon=0.0, episodes=3, averaged_episodes=1)
DYNAMICS = LITERAL.dynamics.replace(
    tie_break="first",
    action_order="ESWN",  # the paper's order: E = 0, S = 1, W = 2, N = 3
    initial_q=0.0,
    swap_is_collision=True,
    collision_update="terminal",
)

C = 1.0 / math.sqrt(2.0 * math.pi)  # 0.3989423, the diffusion's peak f(s*, s*) (eq. (11))
DECAY = 0.95**0.8  # gamma ** lambda of eq. (12), as printed: 0.9597959


def test_the_corridor():
    assert CORRIDOR.n_cells == 4 and CORRIDOR.coords.tolist() == [[0, 0], [0, 1], [0, 2], [0, 3]]
    assert (CORRIDOR.starts, CORRIDOR.goals) == ((0, 3), (3, 0))
    # the diffusion of eq. (11) with Algorithm 3's squared distance, here (k - u)^2
    f = diffusion_matrix(CORRIDOR)
    np.testing.assert_allclose(f[2], C * np.exp(-0.5 * np.array([4.0, 1.0, 0.0, 1.0])))


def test_one_idl_episode_and_algorithm_3_by_hand():
    """Episode 1 of IDL on the corridor, step by step (Algorithm 2 with xi = 1 everywhere:
    line 5 never coordinates, so both robots act on Q_i):

    t = 0: robot 1 in 0, Q_1(0) = (0, 0, 0, 0): first tie E, moves to 1, reward 0;
           Q_1(0, E) += 0.05 (0 + 0.95 max Q_1(1) - 0) = 0.
           robot 2 in 3: E bumps the east wall, stays in 3, reward -1;
           Q_2(3, E) += 0.05 (-1 + 0.95 max Q_2(3) - 0) = 0.05 (-1 + 0) = -0.05.
    t = 1: robot 1: E to 2, Q_1(1, E) = 0.  Robot 2: Q_2(3) = (-0.05, 0, 0, 0): S bumps,
           reward -1, Q_2(3, S) = 0.05 (-1 + 0.95 * 0) = -0.05.
    t = 2: robot 1: E to 3; robot 2: Q_2(3) = (-0.05, -0.05, 0, 0): W to 2.  They swap
           cells: a collision (swap_is_collision), -10 each, the episode ends, and the
           terminal update gives Q_1(2, E) = Q_2(3, W) = 0.05 (-10) = -0.5.

    Algorithm 3 at the collision, robot 1: trajectory_list = {0, 1, 2}, conflict cell
    s_i(t) = 2 (the cell it acted from).  Lines 5-6: the traces were 0, so
    epsilon = gamma^lambda * 0 + 1 = 1 on cells 0, 1, 2 and 0 on cell 3.  Line 7:
    psi_k = 0 + epsilon_k * exp(-(k - 2)^2 / 2) / sqrt(2 pi):
        psi = (e^-2 C, e^-0.5 C, C, 0) = (0.0539910, 0.2419707, 0.3989423, 0).
    Lines 8-10: max_temp = C (cell 2), xi_k = 1 - psi_k / C:
        xi = (1 - e^-2, 1 - e^-0.5, 0, 1) = (0.8646647, 0.3934693, 0, 1).
    Robot 2: trajectory_list = {3}, conflict cell 3: trace (0, 0, 0, 1), psi = (0, 0, 0, C),
    xi = (1, 1, 1, 0).
    """
    run = IDL().run(CORRIDOR, one_episode(), DYNAMICS, seed=0)
    assert run.log.steps.tolist() == [3] and run.log.collided.tolist() == [True]
    assert run.log.returns.tolist() == [[-10.0, -12.0]]  # 0 + 0 - 10; -1 - 1 - 10
    assert run.log.arrival_step.tolist() == [[-1, -1]]
    t = run.tables
    e, s, w = 0, 1, 2  # the action columns (ESWN)
    assert t.q[0, 2, e] == -0.5 and t.q[0, 0, e] == 0.0 and t.q[0, 1, e] == 0.0
    assert t.q[1, 3, e] == -0.05 and t.q[1, 3, s] == -0.05 and t.q[1, 3, w] == -0.5
    assert (t.q != 0).sum() == 4  # and nothing else moved
    np.testing.assert_array_equal(t.trace, [[1, 1, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(t.psi[0], [0.0539910, 0.2419707, 0.3989423, 0.0], atol=5e-8)
    np.testing.assert_allclose(t.psi[0], [math.exp(-2) * C, math.exp(-0.5) * C, C, 0.0])
    np.testing.assert_allclose(t.xi[0], [0.8646647, 0.3934693, 0.0, 1.0], atol=5e-8)
    np.testing.assert_allclose(t.xi[0], [1 - math.exp(-2), 1 - math.exp(-0.5), 0.0, 1.0])
    np.testing.assert_array_equal(t.psi[1], [0.0, 0.0, 0.0, C])
    np.testing.assert_array_equal(t.xi[1], [1.0, 1.0, 1.0, 0.0])
    assert not t.present.any()  # xi was 1 until the collision: no joint state perceived
    ref = ol.idl(CORRIDOR, one_episode(), DYNAMICS, 1, 0)
    np.testing.assert_allclose(ref.psi, t.psi, rtol=1e-14)
    np.testing.assert_allclose(ref.xi, t.xi, rtol=1e-14, atol=1e-15)


def one_episode() -> Parameters:
    """Table I's parameters with epsilon = 0 for a run of one episode (``Parameters`` asks
    for more episodes than its averaging window, which only the protocol needs)."""
    p = Parameters(epsilon=0.0, episodes=2, averaged_episodes=1)
    object.__setattr__(p, "episodes", 1)
    return p


def test_a_second_collision_by_hand():
    """Algorithm 3 again, from the state episode 1 left (robot 1's traces (1, 1, 1, 0) and psi
    above), after a collision in cell 3 with trajectory_list = {2, 3}.

    Lines 5-6 (eq. (12)): every trace decays by gamma^lambda = 0.95^0.8 = 0.9597959, and the
    cells on the trajectory gain 1:
        epsilon = (0.9597959, 0.9597959, 0.9597959 + 1, 0 + 1) = (0.9597959, 0.9597959,
                  1.9597959, 1).
    Line 7: the diffusion from cell 3 is C exp(-(k - 3)^2 / 2) = C (e^-4.5, e^-2, e^-0.5, 1)
    = (0.0044319, 0.0539910, 0.2419707, 0.3989423), and psi gains epsilon times it:
        cell 0: 0.0539910 + 0.9597959 * 0.0044319 = 0.0539910 + 0.0042537 = 0.0582446
        cell 1: 0.2419707 + 0.9597959 * 0.0539910 = 0.2419707 + 0.0518203 = 0.2937910
        cell 2: 0.3989423 + 1.9597959 * 0.2419707 = 0.3989423 + 0.4742132 = 0.8731555
        cell 3: 0         + 1         * 0.3989423                         = 0.3989423
    Lines 8-10: max_temp = 0.8731555 (cell 2, where both collisions' credit adds up), so
        xi = (1 - 0.0582446 / 0.8731555, ...) = (0.9332941, 0.6635295, 0, 0.5431028).
    Equation (14) itself writes psi(t+1) = psi(t) + epsilon(t) f with the trace *before* this
    event (the first collision would then credit nothing); Algorithm 3, line 7, uses the new
    trace, and so do the learner and the oracle.
    """
    trace = np.array([1.0, 1.0, 1.0, 0.0])
    psi = C * np.array([math.exp(-2), math.exp(-0.5), 1.0, 0.0])
    xi = 1.0 - psi / C
    in_traj = np.array([False, False, True, True])
    expected_trace = [0.9597959, 0.9597959, 1.9597959, 1.0]
    expected_psi = [0.0582446, 0.2937910, 0.8731555, 0.3989423]
    expected_xi = [0.9332941, 0.6635295, 0.0, 0.5431028]

    t, p, x = trace.copy(), psi.copy(), xi.copy()
    adjust_degrees(3, in_traj, t, p, x, diffusion_matrix(CORRIDOR), DECAY, True)
    np.testing.assert_allclose(t, expected_trace, atol=5e-8)
    np.testing.assert_allclose(p, expected_psi, atol=5e-8)
    np.testing.assert_allclose(x, expected_xi, atol=5e-8)
    assert x[2] == 0.0 and np.argmin(x) == 2

    t2, p2, x2 = list(trace), list(psi), list(xi)
    ol.algorithm3(CORRIDOR, 3, {2, 3}, t2, p2, x2, DECAY, True)
    np.testing.assert_allclose(t2, t, rtol=1e-14)
    np.testing.assert_allclose(p2, p, rtol=1e-14)
    np.testing.assert_allclose(x2, x, rtol=1e-14, atol=1e-15)

    # without normalising now (IDLOptions.normalise = "episode"), xi keeps its old values
    t, p, x = trace.copy(), psi.copy(), xi.copy()
    adjust_degrees(3, in_traj, t, p, x, diffusion_matrix(CORRIDOR), DECAY, False)
    np.testing.assert_allclose(p, expected_psi, atol=5e-8)
    np.testing.assert_array_equal(x, xi)


def test_jsal_joint_state_updates_by_hand():
    """JSAL on the corridor, every Q value starting at 1, alpha = 0.05, gamma = 0.95.  The
    joint state is (s_1, s_2), the joint action a_1 * 4 + a_2 (E = 0, S = 1, W = 2, N = 3),
    and the learner earns the sum of both robots' rewards.

    Episode 1, joint state (0, 3), all 16 values 1: first tie, joint action 0 = (E, E).
      Robot 1 moves to 1 (reward 0), robot 2 bumps the east wall (-1): reward -1, next
      joint state (1, 3), whose maximum is still 1:
        Q((0,3), 0) = 1 + 0.05 (-1 + 0.95 * 1 - 1) = 1 + 0.05 (-1.05) = 0.9475.
      (1, 3): (E, E) again, robot 1 to 2, robot 2 bumps: Q((1,3), 0) = 0.9475 the same way.
      (2, 3): (E, E): robot 1 moves into cell 3, where robot 2 stays after its bump: a
      collision, -10 each, reward -20, terminal:
        Q((2,3), 0) = 1 + 0.05 (-20 - 1) = -0.05.
      Returns: robot 1 0 + 0 - 10 = -10, robot 2 -1 - 1 - 10 = -12; 3 steps.
    Episode 2: in each of the three joint states entry 0 is now below 1, the first maximal
      is 1 = (E, S): robot 2 bumps the south wall instead, and the same three updates give
      Q((0,3), 1) = Q((1,3), 1) = 0.9475 and Q((2,3), 1) = -0.05.
    Episode 3: entries 0 and 1 are below 1, so 2 = (E, W): robot 1 to 1, robot 2 to 2, no
      bump: reward 0, next (1, 2) with maximum 1:
        Q((0,3), 2) = 1 + 0.05 (0 + 0.95 - 1) = 0.9975.
      (1, 2): all 1, (E, E): robot 1 to 2, robot 2 to 3 (they move together, no swap),
      reward 0, next (2, 3) with maximum 1 (entries 2 to 15): Q((1,2), 0) = 0.9975.
      (2, 3): entry 2 = (E, W): they swap cells, a collision: Q((2,3), 2) = -0.05.
    """
    p = PARAMS.replace(episodes=3)
    cfg = DYNAMICS.replace(initial_q=1.0)
    result = JSAL().run(CORRIDOR, p, cfg, seed=0)
    q = result.tables.q
    n = CORRIDOR.n_cells

    def js(s1, s2):
        return s1 * n + s2

    expected = np.ones((n * n, 16))
    expected[js(0, 3), [0, 1]] = 0.9475
    expected[js(1, 3), [0, 1]] = 0.9475
    expected[js(2, 3), [0, 1, 2]] = -0.05
    expected[js(0, 3), 2] = 0.9975
    expected[js(1, 2), 0] = 0.9975
    np.testing.assert_allclose(q, expected, rtol=0, atol=1e-12)
    assert result.log.returns.tolist() == [[-10.0, -12.0], [-10.0, -12.0], [-10.0, -10.0]]
    assert result.log.steps.tolist() == [3, 3, 3] and result.log.collided.all()
    ref = ol.jsal(CORRIDOR, p, cfg, 3, 0)
    np.testing.assert_allclose(np.array(ref.q), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("conflict_cell", ["current", "next"])
def test_the_conflict_cell_option_moves_the_diffusions_centre(conflict_cell):
    """With ``conflict_cell = next`` the diffusion of episode 1's swap centres on the cell
    robot 1 moved into, 3, instead of the cell it acted from, 2: psi on its trajectory
    (0, 1, 2), whose traces are 1, is C (e^-4.5, e^-2, e^-0.5) instead of C (e^-2, e^-0.5,
    1); cell 3, not on it, has no trace and no psi either way."""
    from coordlearn.learners.idl import IDLOptions

    options = IDLOptions(conflict_cell=conflict_cell)
    run = IDL(options).run(CORRIDOR, one_episode(), DYNAMICS, seed=0)
    centre = 2 if conflict_cell == "current" else 3
    expected = [C * math.exp(-0.5 * (k - centre) ** 2) for k in range(3)] + [0.0]
    np.testing.assert_allclose(run.tables.psi[0], expected)
    np.testing.assert_allclose(
        ol.idl(CORRIDOR, one_episode(), DYNAMICS, 1, 0, options).psi[0], expected
    )
