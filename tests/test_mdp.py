"""The single-agent MDP of Chapter 2: the reconstructed Fig. 1 model, value iteration and
Q-learning."""

import numpy as np
import pytest

from coordlearn.paper.mdp import (
    MDP,
    bellman_backup,
    company_mdp,
    greedy_policy,
    q_learning,
    value_iteration,
    value_iteration_table,
)


@pytest.fixture(scope="module")
def mdp():
    return company_mdp()


@pytest.fixture(scope="module")
def q_star(mdp):
    return value_iteration(mdp)[0]


def test_company_mdp_is_a_valid_mdp(mdp):
    assert mdp.P.shape == (4, 2, 4) and mdp.R.shape == (4, 2)
    np.testing.assert_allclose(mdp.P.sum(axis=2), 1.0, rtol=0, atol=1e-15)
    assert np.all(mdp.P >= 0)
    # Every probability of the classic example is 0, 1/2 or 1.
    assert set(np.unique(mdp.P)) <= {0.0, 0.5, 1.0}
    assert mdp.gamma == 0.9


def test_company_mdp_rewards_are_ten_in_the_rich_states(mdp):
    for i, name in enumerate(mdp.states):
        expected = 10.0 if name.startswith("R") else 0.0
        assert np.all(mdp.R[i] == expected)


def test_mdp_rejects_rows_that_are_not_distributions():
    P = np.full((2, 1, 2), 0.6)
    with pytest.raises(ValueError, match="probability distribution"):
        MDP(("a", "b"), ("x",), P, np.zeros((2, 1)), 0.9)


def test_value_iteration_satisfies_the_bellman_optimality_equation(mdp, q_star):
    residual = np.max(np.abs(bellman_backup(mdp, q_star) - q_star))
    assert residual < 1e-10


def test_value_iteration_matches_a_direct_linear_solve(mdp, q_star):
    # For the optimal (greedy) policy, V* solves the linear system V = R_pi + gamma P_pi V.
    pi = greedy_policy(q_star)
    idx = np.arange(mdp.n_states)
    P_pi, R_pi = mdp.P[idx, pi], mdp.R[idx, pi]
    V = np.linalg.solve(np.eye(mdp.n_states) - mdp.gamma * P_pi, R_pi)
    np.testing.assert_allclose(V, q_star.max(axis=1), rtol=0, atol=1e-9)


def test_first_sweeps_of_value_iteration(mdp):
    V = value_iteration_table(mdp, 2)
    np.testing.assert_allclose(V[0], [0, 0, 10, 10])
    np.testing.assert_allclose(V[1], [0, 4.5, 14.5, 19])


def test_optimal_policy_advertises_only_when_poor_and_unknown(mdp, q_star):
    policy = [mdp.actions[a] for a in greedy_policy(q_star)]
    assert policy == ["A", "S", "S", "S"]


def test_q_learning_with_a_fixed_seed_gets_close_to_q_star(mdp, q_star):
    # Tolerance: 0.5 in every entry (the entries of Q* lie between 28 and 55).  The book's
    # Table 2.E shows the same run.
    run = q_learning(mdp, 1_000_000, seed=0, alpha_power=0.7)
    assert np.max(np.abs(run.Q - q_star)) < 0.5
    assert np.array_equal(greedy_policy(run.Q), greedy_policy(q_star))


def test_q_learning_is_deterministic_given_the_seed(mdp, q_star):
    a = q_learning(mdp, 20_000, seed=3, Q_star=q_star)
    b = q_learning(mdp, 20_000, seed=3, Q_star=q_star)
    assert np.array_equal(a.Q, b.Q) and np.array_equal(a.errors, b.errors)
    c = q_learning(mdp, 20_000, seed=4, Q_star=q_star)
    assert not np.array_equal(a.Q, c.Q)


def test_q_learning_records_errors_and_counts_updates(mdp, q_star):
    run = q_learning(mdp, 5_000, seed=1, Q_star=q_star, record_every=1_000)
    assert run.steps.tolist() == [1_000, 2_000, 3_000, 4_000, 5_000]
    assert run.errors.shape == (5,)
    assert run.visits.sum() == 5_000


def test_q_learning_error_falls_with_a_decaying_learning_rate(mdp, q_star):
    run = q_learning(mdp, 200_000, seed=0, alpha_power=0.7, Q_star=q_star, record_every=10_000)
    assert run.errors[-1] < run.errors[0] / 5


@pytest.mark.parametrize(
    "kwargs", [dict(n_steps=0), dict(alpha=0.0), dict(alpha_power=0.5), dict(record_every=0)]
)
def test_q_learning_rejects_bad_arguments(mdp, kwargs):
    args = dict(n_steps=10)
    args.update(kwargs)
    with pytest.raises(ValueError):
        q_learning(mdp, **args)
