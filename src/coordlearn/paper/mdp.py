"""Single-agent MDPs (Section II-A of the paper): value iteration and tabular Q-learning.

The paper illustrates an MDP with Fig. 1, "an example of MDP regarding running a company":
four states (famous or unknown, rich or poor), two actions (save money, S, or advertise, A)
and a reward of +10 in the rich states.  The figure itself is not public.  The example is the
classic one from Andrew Moore's tutorial slides on Markov decision processes (CMU), where the
company is a start-up; :func:`company_mdp` rebuilds it from that example as it is reproduced in
teaching material, with every transition probability 1 or 1/2 and gamma = 0.9.  It is a
*reconstruction*: the paper's own figure may differ in its probabilities.

Conventions: an MDP is a pair of arrays, ``P[s, a, s']`` (each row ``P[s, a]`` sums to 1) and
``R[s, a]``, the immediate reward of equations (1) and (2).  In the company example the reward
belongs to the state (+10 in either rich state, whatever the action).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class MDP:
    """A finite MDP M = (S, A, P, R) with discount factor gamma.

    Attributes:
        states: short names of the states, in index order.
        actions: short names of the actions, in index order.
        P: ``(|S|, |A|, |S|)`` transition probabilities P(s, a, s').
        R: ``(|S|, |A|)`` immediate rewards R(s, a).
        gamma: the discount factor in [0, 1).
        state_labels: longer names for tables and drawings.
        action_labels: longer names of the actions.
    """

    states: tuple[str, ...]
    actions: tuple[str, ...]
    P: np.ndarray
    R: np.ndarray
    gamma: float
    state_labels: tuple[str, ...] = ()
    action_labels: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n, m = len(self.states), len(self.actions)
        if self.P.shape != (n, m, n):
            raise ValueError(f"P must have shape {(n, m, n)}, got {self.P.shape}")
        if self.R.shape != (n, m):
            raise ValueError(f"R must have shape {(n, m)}, got {self.R.shape}")
        if np.any(self.P < 0) or not np.allclose(self.P.sum(axis=2), 1.0, atol=1e-12):
            raise ValueError("every row P[s, a, :] must be a probability distribution")
        if not 0.0 <= self.gamma < 1.0:
            raise ValueError(f"gamma must lie in [0, 1), got {self.gamma}")

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_actions(self) -> int:
        return len(self.actions)


#: The company example: state names (P/R = poor/rich, U/F = unknown/famous).
COMPANY_STATES = ("PU", "PF", "RU", "RF")
COMPANY_STATE_LABELS = ("poor & unknown", "poor & famous", "rich & unknown", "rich & famous")
COMPANY_ACTIONS = ("S", "A")
COMPANY_ACTION_LABELS = ("save money", "advertise")

#: The reconstructed transitions of the company example: (state, action) -> {next state: p}.
COMPANY_TRANSITIONS: dict[tuple[str, str], dict[str, float]] = {
    ("PU", "S"): {"PU": 1.0},
    ("PU", "A"): {"PU": 0.5, "PF": 0.5},
    ("PF", "S"): {"PU": 0.5, "RF": 0.5},
    ("PF", "A"): {"PF": 1.0},
    ("RU", "S"): {"PU": 0.5, "RU": 0.5},
    ("RU", "A"): {"PU": 0.5, "PF": 0.5},
    ("RF", "S"): {"RU": 0.5, "RF": 0.5},
    ("RF", "A"): {"PF": 1.0},
}
#: Reward of each state (the same for both actions): +10 when rich.
COMPANY_STATE_REWARDS = {"PU": 0.0, "PF": 0.0, "RU": 10.0, "RF": 10.0}


def company_mdp(gamma: float = 0.9) -> MDP:
    """The reconstructed Fig. 1 MDP ("running a company"); see the module docstring."""
    n, m = len(COMPANY_STATES), len(COMPANY_ACTIONS)
    P = np.zeros((n, m, n))
    R = np.zeros((n, m))
    for (s, a), row in COMPANY_TRANSITIONS.items():
        i, j = COMPANY_STATES.index(s), COMPANY_ACTIONS.index(a)
        for t, p in row.items():
            P[i, j, COMPANY_STATES.index(t)] = p
        R[i, j] = COMPANY_STATE_REWARDS[s]
    return MDP(
        COMPANY_STATES, COMPANY_ACTIONS, P, R, gamma, COMPANY_STATE_LABELS, COMPANY_ACTION_LABELS
    )


def bellman_backup(mdp: MDP, Q: np.ndarray) -> np.ndarray:
    """The Bellman optimality operator:
    (TQ)(s, a) = R(s, a) + gamma sum_s' P(s, a, s') max_a' Q(s', a')."""
    return mdp.R + mdp.gamma * mdp.P @ Q.max(axis=1)


def value_iteration(
    mdp: MDP, tol: float = 1e-12, max_iter: int = 100_000
) -> tuple[np.ndarray, np.ndarray, int]:
    """Q* by repeated Bellman backups, starting from Q = 0.

    The operator is a gamma-contraction in the max norm, so the error after k sweeps is at
    most gamma^k times the first; iteration stops when one sweep changes Q by less than
    ``tol`` (the remaining error is then below ``tol * gamma / (1 - gamma)``).

    Returns:
        ``(Q, V, sweeps)``: Q*(s, a), V*(s) = max_a Q*(s, a) and the number of sweeps.
    """
    Q = np.zeros_like(mdp.R, dtype=float)
    for k in range(1, max_iter + 1):
        new = bellman_backup(mdp, Q)
        change = float(np.max(np.abs(new - Q)))
        Q = new
        if change < tol:
            return Q, Q.max(axis=1), k
    raise RuntimeError(f"value iteration did not converge in {max_iter} sweeps")


def value_iteration_table(mdp: MDP, sweeps: int) -> np.ndarray:
    """V_k(s) for k = 1..sweeps, starting from V_0 = 0 (a ``(sweeps, |S|)`` array).

    V_1 is the immediate reward, V_2 adds one discounted step, and so on, as in the tables of
    value iteration in MDP tutorials.
    """
    V = np.zeros(mdp.n_states)
    rows = []
    for _ in range(sweeps):
        V = (mdp.R + mdp.gamma * mdp.P @ V).max(axis=1)
        rows.append(V.copy())
    return np.array(rows)


def greedy_policy(Q: np.ndarray) -> np.ndarray:
    """The greedy action of each state (first index on ties)."""
    return np.argmax(Q, axis=1)


@dataclass(frozen=True, eq=False)
class QLearningResult:
    """The outcome of :func:`q_learning`.

    Attributes:
        Q: the learnt Q values after the last step.
        steps: the step numbers at which ``errors`` was recorded.
        errors: max_{s, a} |Q_t(s, a) - Q*(s, a)| at those steps (empty without ``Q_star``).
        visits: how often each (s, a) pair was updated.
    """

    Q: np.ndarray
    steps: np.ndarray
    errors: np.ndarray
    visits: np.ndarray


def q_learning(
    mdp: MDP,
    n_steps: int,
    *,
    seed: int = 0,
    start_state: int = 0,
    alpha: float | None = None,
    alpha_power: float = 0.8,
    epsilon: float = 1.0,
    Q_star: np.ndarray | None = None,
    record_every: int = 100,
) -> QLearningResult:
    """Tabular Q-learning, equation (2), along one long trajectory of the MDP.

    At each step t the agent in state s picks an action a (uniformly at random with
    probability ``epsilon``, greedily otherwise: Q-learning is off-policy, so any behaviour that
    keeps trying every action learns Q*), draws s' from P(s, a, .) and updates

        Q(s, a) <- Q(s, a) + alpha_t [R(s, a) + gamma max_a' Q(s', a') - Q(s, a)].

    With ``alpha=None`` the learning rate of a pair is ``1 / n(s, a) ** alpha_power`` where
    n(s, a) counts its updates: for 1/2 < alpha_power <= 1 these rates satisfy the conditions
    (sum alpha = infinity, sum alpha^2 < infinity) under which Watkins and Dayan prove
    convergence to Q* with probability 1.  A constant ``alpha`` (the paper uses 0.05) does not
    converge exactly: Q keeps fluctuating around Q*.

    Randomness comes only from ``numpy.random.default_rng(seed)``, so a seed fixes the run.
    """
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    if alpha is not None and not 0.0 < alpha <= 1.0:
        raise ValueError(f"alpha must lie in (0, 1], got {alpha}")
    if not 0.5 < alpha_power <= 1.0:
        raise ValueError(f"alpha_power must lie in (1/2, 1], got {alpha_power}")
    if record_every < 1:
        raise ValueError(f"record_every must be >= 1, got {record_every}")
    rng = np.random.default_rng(seed)
    n, m = mdp.n_states, mdp.n_actions
    # Draw all random numbers up front: one for exploration, one for the action, one for s'.
    explore = (rng.random(n_steps) < epsilon).tolist()
    random_action = rng.integers(0, m, size=n_steps).tolist()
    u = rng.random(n_steps).tolist()
    # The loop runs on plain Python lists: for a table this small they are several times
    # faster than numpy element access, and the arithmetic is the same IEEE double arithmetic.
    cum = np.cumsum(mdp.P, axis=2).tolist()
    R = mdp.R.tolist()
    gamma = float(mdp.gamma)
    Q = [[0.0] * m for _ in range(n)]
    best = [0.0] * n  # max_a Q(s, a), kept up to date
    visits = [[0] * m for _ in range(n)]
    steps, errors = [], []
    s = start_state
    for t in range(n_steps):
        row = Q[s]
        a = random_action[t] if explore[t] else row.index(max(row))
        c, x = cum[s][a], u[t]
        s_next = 0
        while s_next < n - 1 and x >= c[s_next]:
            s_next += 1
        visits[s][a] += 1
        rate = alpha if alpha is not None else visits[s][a] ** -alpha_power
        row[a] += rate * (R[s][a] + gamma * best[s_next] - row[a])
        best[s] = max(row)
        s = s_next
        if Q_star is not None and (t + 1) % record_every == 0:
            steps.append(t + 1)
            errors.append(float(np.max(np.abs(np.array(Q) - Q_star))))
    return QLearningResult(
        np.array(Q),
        np.array(steps, dtype=np.int64),
        np.array(errors),
        np.array(visits, dtype=np.int64),
    )
