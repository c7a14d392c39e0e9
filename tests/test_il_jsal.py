"""IL and JSAL (coordlearn.learners.il / jsal): what they learn, what they count, that a seed
fixes a run, and that the compiled IL behaves like the plain-Python oracle."""

from __future__ import annotations

import numpy as np
import pytest

import oracle
from coordlearn.env.config import ordered_moves
from coordlearn.env.domains import DOMAIN_NAMES, load_domain
from coordlearn.experiment.readings import FIRST_IDENTIFIED, LITERAL
from coordlearn.learners.il import IL
from coordlearn.learners.jsal import JSAL
from coordlearn.params import Parameters

PARAMS = Parameters()
LOG_FIELDS = (
    "returns",
    "collided",
    "steps",
    "arrival_step",
    "sampled",
    "sample_of",
    "trajectories",
)


def learn(approach, domain, cfg, seed, episodes, params=PARAMS):
    """Run ``approach`` through its public ``run``; return its learned Q array and its log."""
    params = params.replace(
        episodes=episodes, averaged_episodes=min(params.averaged_episodes, episodes - 1)
    )
    result = approach.run(domain, params, cfg, seed=seed)
    return result.tables.q, result.log


def greedy_path(q_robot, moves, start, goal, cap=200):
    """Follow argmax Q (ties to the first action) from ``start``; the number of moves to
    ``goal``, or None if it is not reached within ``cap`` moves."""
    s = start
    for t in range(cap):
        if s == goal:
            return t
        s = int(moves[s, int(np.argmax(q_robot[s]))])
    return None


# ------------------------------------------------------------------ IL: shortest paths


@pytest.mark.parametrize("reading", [LITERAL, FIRST_IDENTIFIED], ids=lambda r: r.name)
def test_il_robot_alone_learns_its_shortest_path(reading):
    """CMU with robot 1 in the corridor's west end (start (0, 3), goal (2, 9), 8 moves, via
    row 1) and robot 2 at the east end (start (4, 30), goal (6, 28), 4 moves, via row 5):
    the two robots never meet, so each learns alone.  After learning, following argmax Q
    from the start takes exactly the shortest-path number of moves."""
    cmu = load_domain("CMU")
    d = cmu.with_starts((cmu.cell(0, 3), cmu.cell(4, 30)), goals=(cmu.cell(2, 9), cmu.cell(6, 28)))
    cfg = reading.dynamics
    moves = ordered_moves(d.moves, cfg.action_order)
    for seed in (1, 2, 3):
        q, log = learn(IL(), d, cfg, seed, 1500)
        assert not log.collided.any()  # alone indeed
        for i in (0, 1):
            shortest = int(d.distances[d.starts[i], d.goals[i]])
            assert shortest == (8, 4)[i]
            assert greedy_path(q[i], moves, d.starts[i], d.goals[i]) == shortest
        # and the episodes of the last part are mostly optimal ones
        assert np.median(log.arrival_step[-200:, 0]) == 8


def test_il_learns_longer_paths_too():
    """ISR with robot 1 on its own: start (1, 0), goal (9, 3), robot 2 parked far away."""
    isr = load_domain("ISR")
    d = isr.with_starts((isr.cell(1, 0), isr.cell(0, 7)), goals=(isr.cell(9, 3), isr.cell(1, 8)))
    cfg = FIRST_IDENTIFIED.dynamics
    q, log = learn(IL(), d, cfg, 11, 3000)
    moves = ordered_moves(d.moves, cfg.action_order)
    shortest = int(d.distances[d.starts[0], d.goals[0]])
    assert shortest >= 10
    assert greedy_path(q[0], moves, d.starts[0], d.goals[0]) == shortest
    assert greedy_path(q[1], moves, d.starts[1], d.goals[1]) == d.distances[d.starts[1], d.goals[1]]


# ------------------------------------------------------------------ JSAL: coordination


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_jsal_greedy_joint_policy_on_hg_is_collision_free(seed):
    """FIRST_IDENTIFIED dynamics, 10,000 episodes: from the start joint state, argmax Q (ties to the
    first joint action) takes both robots through the doorway to their goals without a
    collision within 50 steps."""
    d = load_domain("HG")
    cfg = FIRST_IDENTIFIED.dynamics
    q, log = learn(JSAL(), d, cfg, seed, 10_000)
    n = d.n_cells
    moves = oracle.move_table(d, cfg.action_order)
    pos, active = list(d.starts), [True, True]
    for t in range(1, 51):
        ja = int(np.argmax(q[pos[0] * n + pos[1]]))
        s = oracle.step(moves, d.goals, pos, active, (ja // 4, ja % 4), cfg, PARAMS)
        assert not s.collided, f"collision at step {t}"
        # the stricter physical reading: no swap through each other either
        assert not (s.nxt[0] == pos[1] and s.nxt[1] == pos[0] and all(active))
        pos, active, done = oracle.advance(pos, active, s, d.starts, cfg)
        if done:
            break
    assert active == [False, False] and pos == list(d.goals)
    assert t >= max(d.distances[d.starts[i], d.goals[i]] for i in (0, 1))
    assert log.collided[-2000:].mean() < 0.2  # exploration only


@pytest.mark.parametrize(
    "arrived",
    [
        "free",
        "fixed",
    ],
)
def test_jsal_second_robot_finishes_after_the_first_arrived(arrived):
    """HG, FIRST_IDENTIFIED dynamics (per-robot exploration) with optimistic initial values (30,
    above any return): once the optimism has been learned away, both robots arrive in most
    episodes.  A regression test: with jsal_arrived='fixed' the target's max once ranged over
    all 16 joint actions, although only the 4 with the arrived robot's part at 0 are ever
    taken; the other 12 kept Q = 30, robot 2 never found stepping into its goal greedy and
    only about 27 % of episodes completed (92-95 % with 'free')."""
    d = load_domain("HG")
    cfg = FIRST_IDENTIFIED.dynamics.replace(jsal_arrived=arrived, initial_q=30.0, step_cap=300)
    _, log = learn(JSAL(), d, cfg, 1, 10_000)
    both = (log.arrival_step[-1000:] >= 0).all(axis=1).mean()
    assert both > 0.8


# ------------------------------------------------------------------ table-size columns


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_count_columns(name):
    d = load_domain(name)
    n = d.n_cells
    params = Parameters(episodes=2, averaged_episodes=1)
    cfg = LITERAL.dynamics.replace(step_cap=50)
    il = IL().run(d, params, cfg, seed=1)
    assert (il.states, il.actions, il.q_values) == (n, 4, 4 * n)
    js = JSAL().run(d, params, cfg, seed=1)
    assert (js.states, js.actions, js.q_values) == (n * n, 16, 16 * n * n)
    assert il.log.returns.shape == js.log.returns.shape == (2, 2)


# ------------------------------------------------------------------ reproducibility


@pytest.mark.parametrize("approach", [IL(), JSAL()], ids=["IL", "JSAL"])
@pytest.mark.parametrize("reading", [LITERAL, FIRST_IDENTIFIED], ids=lambda r: r.name)
def test_same_seed_same_log_different_seed_different_log(approach, reading):
    d = load_domain("HG")
    params = Parameters(episodes=400, averaged_episodes=100)
    sampled = np.array([0, 200, 399])

    def run(seed):
        return approach.run(d, params, reading.dynamics, seed=seed, sampled=sampled).log

    a, b, c = run(12345), run(12345), run(54321)
    for f in LOG_FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and x.shape == y.shape
        assert x.tobytes() == y.tobytes(), f  # bitwise identical
    assert a.trajectories[0, 0].tolist() == list(d.starts)
    assert not np.array_equal(a.returns, c.returns)
    assert not np.array_equal(a.steps, c.steps)
    assert a.steps.sum() > 0 and (a.steps <= reading.dynamics.step_cap).all()


# ------------------------------------------------------------------ compiled IL vs oracle


@pytest.mark.parametrize("name", ["HG", "TTG", "ISR"])
@pytest.mark.parametrize(
    "cfg",
    [
        LITERAL.dynamics.replace(tie_break="first", initial_q=1.0, step_cap=300),
        FIRST_IDENTIFIED.dynamics.replace(tie_break="first", action_order="ESWN", step_cap=300),
        FIRST_IDENTIFIED.dynamics.replace(
            tie_break="first",
            collision_ends_episode=False,
            arrived_leaves=False,
            swap_is_collision=True,
            move_cost=0.1,
            collision_update="bootstrap_start",
            step_cap=200,
        ),
        LITERAL.dynamics.replace(
            tie_break="first", initial_q=3.0, collision_update="none", step_cap=200
        ),
    ],
    ids=["literal-q1", "identified-ESWN", "reset-stay-cost", "no-collision-update"],
)
def test_deterministic_il_matches_oracle_exactly(name, cfg):
    """With epsilon = 0 and first-index ties IL draws no random number at all: the compiled
    loop and the oracle must produce the same Q tables and the same per-episode log.  (With
    every Q value at 0 the greedy robots would only bump into the north wall; the optimistic
    initial values below make them explore: 3 to 98 % of these episodes have collisions and
    2 to 90 % arrivals, depending on map and config.)"""
    d = load_domain(name)
    params = PARAMS.replace(epsilon=0.0)
    q, log = learn(IL(), d, cfg, 0, 200, params)
    ref = oracle.il(d, params, cfg, 200, rng=None)
    np.testing.assert_allclose(q, np.array(ref.q), rtol=0, atol=1e-12)
    assert log.returns.tolist() == [list(r) for r in ref.returns]
    assert log.steps.tolist() == ref.steps
    assert log.collided.tolist() == ref.collided
    assert log.arrival_step.tolist() == [list(a) for a in ref.arrival]


def last_window_stats(returns, collided, steps, window=500):
    """Mean per-robot return, collision fraction and mean episode length of the last episodes."""
    return (
        float(np.mean(returns[-window:])),
        float(np.mean(collided[-window:])),
        float(np.mean(steps[-window:])),
    )


def test_compiled_il_agrees_with_oracle_statistically():
    """TTG, FIRST_IDENTIFIED dynamics (random ties, epsilon = 0.1), 2,000 episodes, 5 seeds each.

    The two use different random streams, so only the distributions can be compared.  The
    statistics are per-seed means over the last 500 episodes.  Their seed-to-seed standard
    deviations, measured on 60 compiled seeds, are 0.68 (return), 0.023 (collision fraction)
    and 0.19 (steps); a difference of two 5-seed means has a standard deviation of
    sd * sqrt(2/5) = 0.43, 0.015 and 0.12, and the tolerances are 4 of those (a false alarm
    about 1 in 10,000 under a normal approximation).  They are still tight enough to catch a
    wrong exploration rate: epsilon 0.07 or 0.13 instead of 0.1 moves the collision fraction
    by 0.1 and 0.065 and the steps by 0.9 and 1.0; a terminal collision update moves the
    return by 3.8 and steps by 12."""
    d = load_domain("TTG")
    cfg = FIRST_IDENTIFIED.dynamics
    episodes, seeds = 2000, range(5)
    compiled = np.array(
        [
            last_window_stats(log.returns, log.collided, log.steps)
            for log in (learn(IL(), d, cfg, 1000 + s, episodes)[1] for s in seeds)
        ]
    )
    plain = []
    for s in seeds:
        ref = oracle.il(d, PARAMS, cfg, episodes, oracle.uniforms(2000 + s))
        plain.append(
            last_window_stats(np.array(ref.returns), np.array(ref.collided), np.array(ref.steps))
        )
    plain = np.array(plain)
    diff = np.abs(compiled.mean(axis=0) - plain.mean(axis=0))
    tolerance = 4 * np.array([0.68, 0.023, 0.19]) * np.sqrt(2 / 5)
    assert (diff < tolerance).all(), (compiled.mean(axis=0), plain.mean(axis=0), tolerance)
