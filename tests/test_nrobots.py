"""n robots (beyond the paper): the n-robot step and learners at n = 2 give exactly the
two-robot numbers (logs and tables, byte for byte, and the committed cells recomputed);
the standard placements follow their stated rule; the step for n > 2 follows the rules of
``coordlearn.env.nrobots`` (a plain-Python oracle here); the pairwise and pooled IDLs keep
what their docstrings say."""

from __future__ import annotations

import hashlib
import io
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coordlearn.env.config import kernel_args, ordered_moves
from coordlearn.env.domains import load_domain
from coordlearn.env.nrobots import (
    PLACEMENT_RULES,
    STANDARD_PLACEMENTS,
    PlacementError,
    TeamArrays,
    cell_of,
    render_team,
    robot_steps,
    rule_placement,
    team_advance,
    team_domain,
    team_step,
)
from coordlearn.experiment.future_work import base_reading, grid_path
from coordlearn.experiment.readings import IDENTIFIED, LITERAL
from coordlearn.experiment.reporting import csv_text
from coordlearn.experiment.run_rows import run_row
from coordlearn.experiment.task import Task, execute, run_seeds
from coordlearn.experiment.teams import team_reading
from coordlearn.learners import get_approach
from coordlearn.learners.idl import IDLOptions, vision_distances
from coordlearn.learners.idl_pooled import pooled_keys
from coordlearn.learners.team import team_spec
from coordlearn.params import Parameters

ROOT = Path(__file__).resolve().parents[1]
SHORT = Parameters().replace(episodes=300, averaged_episodes=100)

#: Readings that exercise every branch of the step: the two readings, and departures that
#: bounce, restart, fail moves, swap, trace and fix JSAL's arrived part (with per-robot and
#: joint exploration, with and without traces).
VARIANTS = {
    "literal": LITERAL,
    "identified": IDENTIFIED,
    "restart-stay-noise": LITERAL.replace(
        collision_ends_episode=False, arrived_leaves=False, action_noise=0.1, step_cap=60
    ),
    "swap-next-fixed": IDENTIFIED.replace(
        swap_is_collision=True,
        collision_update="bootstrap_next",
        jsal_arrived="fixed",
        tie_break="first",
        action_order="ESWN",
    ),
    "trace-joint-none": LITERAL.replace(
        baseline_trace=True, jsal_exploration="joint", collision_update="none", move_cost=0.05
    ),
    # JSAL's joint exploration and Watkins' cut with an arrived robot held (main's 4bb3ee7)
    "joint-fixed": LITERAL.replace(jsal_exploration="joint", jsal_arrived="fixed"),
    "joint-fixed-trace": IDENTIFIED.replace(jsal_exploration="joint"),
}
PAIRS = (("IL", "IL-N"), ("JSAL", "JSAL-N"), ("IDL", "IDL-PAIRWISE"), ("IDL", "IDL-POOLED"))
MAPS = ("HG", "TTG", "TR", "ISR")


def log_digest(log) -> str:
    h = hashlib.sha256()
    for a in (log.returns, log.collided, log.steps, log.arrival_step, log.trajectories):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


# --------------------------------------------------------------------------- n = 2


@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("two,team", PAIRS, ids=[p[1] for p in PAIRS])
def test_the_team_learners_at_two_robots_are_the_paper_learners(two, team, variant):
    reading = VARIANTS[variant]
    sampled = np.array([5, 40, 299])
    for domain in MAPS:
        dom = reading.domain(domain)
        options = reading.options("idl") if two == "IDL" else None
        for seed in (1, 2):
            a = get_approach(two, options).run(dom, SHORT, reading.dynamics, seed, sampled)
            b = get_approach(team, options).run(
                dom, SHORT, reading.dynamics, seed, sampled, general=True
            )
            assert log_digest(a.log) == log_digest(b.log), (domain, seed)
            assert (a.states, a.actions, a.q_values) == (b.states, b.actions, b.q_values)
            if two in ("IL", "JSAL"):
                np.testing.assert_array_equal(a.tables.q, b.tables.q)
            else:
                np.testing.assert_array_equal(a.tables.q, b.tables.q)
                np.testing.assert_array_equal(a.independent_degree, b.independent_degree)
                np.testing.assert_array_equal(a.tables.joint_states, b.tables.joint_states)
                assert a.extras == b.extras


def test_the_delayed_update_at_two_robots_is_shared_too():
    options = IDLOptions(xi_window=10)
    dom = IDENTIFIED.domain("HG")
    a = get_approach("IDL", options).run(dom, SHORT, IDENTIFIED.dynamics, 3)
    for team in ("IDL-PAIRWISE", "IDL-POOLED"):
        b = get_approach(team, options).run(dom, SHORT, IDENTIFIED.dynamics, 3, general=True)
        assert log_digest(a.log) == log_digest(b.log)
        np.testing.assert_array_equal(a.independent_degree, b.independent_degree)


#: Committed cells of the literal reading (data/results/literal/runs.csv), recomputed with
#: the team learners at n = 2 through the protocol; the literal reading does not change.
COMMITTED = (("HG", "IL"), ("TR", "JSAL"), ("TTG", "IDL"), ("ISR", "IDL"))


@pytest.mark.parametrize("domain,approach", COMMITTED)
def test_committed_two_robot_cells_recomputed_by_the_team_learners(domain, approach):
    committed = pd.read_csv(ROOT / "data" / "results" / "literal" / "runs.csv")
    rows = committed[(committed["domain"] == domain) & (committed["approach"] == approach)]
    params = Parameters()
    seeds = run_seeds(0, params.runs, params.episodes, params.averaged_episodes, 50)
    team = team_spec(approach).name if approach != "IDL" else "IDL-POOLED"
    reading = team_reading(LITERAL, 2)
    for run in (0, 1):
        seed, sampled = seeds[run]
        task = Task(domain, team, reading, params, run, seed, sampled, 50)
        got = run_row(execute(task))
        got["approach"] = approach
        # as runs.csv stores it: written with the project's 6 significant digits, read back
        back = pd.read_csv(io.StringIO(csv_text(pd.DataFrame([got])))).iloc[0]
        want = rows[rows["run"] == run].dropna(axis=1, how="all").iloc[0]
        assert set(back.dropna().index) == set(want.index)
        for column, value in want.items():
            assert back[column] == value, (column, back[column], value)
    # the protocol runs a team of two on the two-robot loop; the general loop gives the
    # same run at the full protocol too
    seed, sampled = seeds[0]
    dom = reading.domain(domain)
    paper = get_approach(approach).run(dom, params, reading.dynamics, seed, sampled)
    general = get_approach(team).run(dom, params, reading.dynamics, seed, sampled, general=True)
    assert log_digest(paper.log) == log_digest(general.log)


def test_a_team_of_two_runs_the_two_robot_loop_unless_asked():
    dom = IDENTIFIED.domain("TR")
    options = IDLOptions(xi_window=10)
    for team, two in (("IL-N", "IL"), ("JSAL-N", "JSAL"), ("IDL-POOLED", "IDL")):
        opts = options if two == "IDL" else None
        fast = get_approach(team, opts).run(dom, SHORT, IDENTIFIED.dynamics, 4)
        paper = get_approach(two, opts).run(dom, SHORT, IDENTIFIED.dynamics, 4)
        general = get_approach(team, opts).run(dom, SHORT, IDENTIFIED.dynamics, 4, general=True)
        # the same numbers all three ways; the fast path's tables are the two-robot learner's
        assert log_digest(fast.log) == log_digest(paper.log) == log_digest(general.log)
        assert type(fast.tables) is type(paper.tables)
        if two == "IDL":  # general=True did run the pooled loop: its own tables
            assert type(general.tables) is not type(paper.tables)


# --------------------------------------------------------------------------- placements


@pytest.mark.parametrize("name", list(STANDARD_PLACEMENTS))
def test_the_standard_placements_follow_their_rule(name):
    dom = load_domain(name)
    assert set(STANDARD_PLACEMENTS[name]) == {3, 4}
    for n, (starts, goals) in STANDARD_PLACEMENTS[name].items():
        assert rule_placement(dom, n) == (starts, goals)
        team = team_domain(dom, n)
        assert len(team.starts) == len(team.goals) == n
        # robots 1 and 2 keep the map's cells, and robot 1 its goal
        assert team.starts[:2] == dom.starts and team.goals[0] == dom.goals[0]
        if PLACEMENT_RULES[name] == "cycle":  # each goal the next robot's start
            assert all(team.goals[i] == team.starts[(i + 1) % n] for i in range(n))
        else:
            assert team.goals[:2] == dom.goals
        text = render_team(team)
        assert all(str(k + 1) in text for k in range(n))


def test_placement_errors_name_what_exists():
    with pytest.raises(PlacementError, match="no standard placement of 3 robots on MIT"):
        team_domain(load_domain("MIT"), 3)
    with pytest.raises(PlacementError, match="at least 2 robots"):
        team_domain(load_domain("HG"), 1)
    with pytest.raises(PlacementError, match="two robots start on one cell"):
        team_domain(load_domain("HG"), starts=((0, 0), (0, 0)), goals=((4, 4), (4, 0)))
    assert team_domain(load_domain("HG"), 2) is load_domain("HG")


def test_a_reading_that_moves_robots_1_and_2_gets_the_rule_from_there():
    # the identified reading moves CIT's robots (its robot cells): the cycle rule places
    # robots 3 and 4 from where that reading puts robots 1 and 2
    cit = IDENTIFIED.domain("CIT")
    assert cit.starts != load_domain("CIT").starts
    for n in (3, 4):
        team = team_domain(cit, n)
        assert team.starts[:2] == cit.starts and len(set(team.starts)) == n
        assert all(team.goals[i] == team.starts[(i + 1) % n] for i in range(n))
        assert (
            tuple(cell_of(cit, c) for c in team.starts),
            tuple(cell_of(cit, c) for c in team.goals),
        ) == rule_placement(cit, n)
    moved = load_domain("HG").with_starts((1, 2))
    team = team_domain(moved, 3)
    assert team.starts == (1, 2, moved.goals[0]) and team.goals[2] == 1


# --------------------------------------------------------------------------- the step, n > 2


def oracle_step(moves, goals, pos, active, act, cfg, params):
    """The rules 1 to 4 of coordlearn.env.nrobots in plain Python (no action noise)."""
    n = len(pos)
    nxt = [moves[pos[i]][act[i]] if active[i] else pos[i] for i in range(n)]
    if not cfg.arrived_leaves:
        for i in range(n):
            if active[i] and any(not active[j] and nxt[i] == pos[j] for j in range(n)):
                nxt[i] = pos[i]
    hit = [False] * n
    for i in range(n):
        for j in range(i + 1, n):
            if active[i] and active[j]:
                swap = cfg.swap_is_collision and nxt[i] == pos[j] and nxt[j] == pos[i]
                if nxt[i] == nxt[j] or swap:
                    hit[i] = hit[j] = True
    rew, reached = [0.0] * n, [False] * n
    for i in range(n):
        if not active[i]:
            continue
        if hit[i]:
            rew[i] = params.collision_reward
        elif nxt[i] == pos[i]:
            rew[i] = params.wall_reward
        elif nxt[i] == goals[i]:
            rew[i], reached[i] = params.goal_reward, True
    return nxt, rew, reached, hit


@pytest.mark.parametrize(
    "reading",
    [
        # the oracle has no failing moves (the n = 2 tests above cover action_noise's draws)
        IDENTIFIED.replace(action_noise=0.0),
        LITERAL.replace(collision_ends_episode=False, arrived_leaves=False),
        LITERAL.replace(swap_is_collision=True, collision_ends_episode=False),
    ],
    ids=["identified-without-noise", "restart-stay", "swap-restart"],
)
@pytest.mark.parametrize("name,robots", [("HG", 4), ("TTG", 3), ("TR", 4)])
def test_the_n_robot_step_follows_the_rules(name, robots, reading):
    params = Parameters()
    dom = team_domain(reading.domain(name), robots)
    k = kernel_args(params, reading.dynamics)
    moves = ordered_moves(dom.moves, reading.dynamics.action_order)
    table = moves.tolist()
    starts = np.array(dom.starts, np.int64)
    goals = np.array(dom.goals, np.int64)
    rng = np.random.default_rng(0)
    s = TeamArrays.allocate(robots)
    stream = np.zeros(1, np.uint32)  # never drawn from: no action noise
    collisions = 0
    for _ in range(300):
        s.pos[:] = starts
        s.active[:] = True
        for _ in range(60):
            # walk mostly towards the goals, so that robots meet and arrive
            for i in range(robots):
                d = dom.distances[:, dom.goals[i]]
                closer = [a for a in range(4) if d[table[s.pos[i]][a]] < d[s.pos[i]]]
                s.act[i] = rng.choice(closer) if closer and rng.random() < 0.7 else rng.integers(4)
            pos, active, act = list(s.pos), list(s.active), list(s.act)
            nxt, rew, reached, hit = oracle_step(
                table, list(goals), pos, active, act, reading.dynamics, params
            )
            collided = team_step(moves, goals, s, k, stream)
            assert list(s.nxt) == nxt and list(s.rew) == rew and list(s.reached) == reached
            assert list(s.hit) == hit and collided == any(hit)
            for i in range(robots):
                partners = {j for j in range(robots) if (int(s.partners[i]) >> j) & 1}
                assert (i in partners) is False and bool(partners) == hit[i]
            collisions += collided
            done = team_advance(s, collided, starts, k)
            if collided and reading.dynamics.collision_ends_episode:
                assert done
                break
            for i in range(robots):
                if active[i] and hit[i]:
                    assert s.pos[i] == starts[i] and s.active[i]
                elif active[i]:
                    assert s.pos[i] == nxt[i] and s.active[i] == (not reached[i])
            if done:
                assert not s.active.any()
                break
    assert collisions > 0


# --------------------------------------------------------------------------- learners, n > 2


def test_team_learners_run_for_three_and_four_robots():
    # the chapter's reading (data/future-work.toml: the identified reading), under which
    # robots arrive within 500 episodes
    chapter, _, _ = base_reading(grid_path())
    params = SHORT.replace(episodes=500, averaged_episodes=100)
    for robots in (3, 4):
        reading = team_reading(chapter, robots)
        dom = reading.domain("HG")
        for name in ("IL", "JSAL", "IDL-PAIRWISE", "IDL-POOLED"):
            result = reading.approach(name).run(dom, params, reading.dynamics, 1)
            assert result.log.returns.shape == (500, robots)
            assert result.log.collided.any() and (result.log.arrival_step >= 0).any()
            assert robot_steps(result.log) <= int(result.log.steps.sum()) * robots
        jsal = reading.approach("JSAL").run(dom, params, reading.dynamics, 1)
        assert jsal.states == 21**robots and jsal.actions == 4**robots


def test_a_two_robot_learner_refuses_a_team():
    dom = team_domain(load_domain("HG"), 3)
    with pytest.raises(ValueError, match="learns for two robots"):
        get_approach("IDL").run(dom, SHORT, LITERAL.dynamics, 0)
    with pytest.raises(KeyError, match="IDL learns for two robots only"):
        team_spec("IDL")


def test_pooled_rows_are_keyed_without_identities():
    dom = load_domain("TR")
    vision = vision_distances(dom, "euclidean")
    offset_bit, rank, masks = pooled_keys(dom, vision, 2.0, 3)
    assert masks == 1 + 12 + 66  # no robot, one, or two seen among the 12 offsets
    assert pooled_keys(dom, vision, 2.0, 2)[2] == 1 + 12
    s, a, b = dom.cell(2, 3), dom.cell(2, 2), dom.cell(2, 4)
    mask = (1 << offset_bit[s, a]) | (1 << offset_bit[s, b])
    assert rank[mask] >= 0 and offset_bit[s, s] == -1
    with pytest.raises(ValueError, match="offsets"):
        pooled_keys(dom, vision_distances(dom, "chebyshev"), 3.0, 3)


def test_pairwise_degrees_move_pair_by_pair():
    params = SHORT.replace(episodes=400, averaged_episodes=50)
    reading = team_reading(IDENTIFIED, 4)
    result = reading.approach("IDL-PAIRWISE").run(reading.domain("HG"), params, reading.dynamics, 2)
    psi = result.tables.psi.sum(axis=2)
    # a collision of i and j adjusts both robots' degrees with each other, and only those
    np.testing.assert_array_equal(psi > 0, (psi > 0).T)
    assert np.all(np.diag(psi) == 0) and (psi > 0).any()
    assert result.independent_degree.shape == (4, 21)


def test_the_delayed_update_holds_xi_between_windows():
    dom = IDENTIFIED.domain("HG")
    options = IDLOptions(xi_window=10)
    runs = {
        e: get_approach("IDL", options).run(
            dom, SHORT.replace(episodes=e, averaged_episodes=1), IDENTIFIED.dynamics, 4
        )
        for e in (20, 29)
    }
    # xi was last recomputed after episode 20: unchanged through episode 29, while psi grew
    np.testing.assert_array_equal(runs[20].independent_degree, runs[29].independent_degree)
    assert (runs[29].tables.psi >= runs[20].tables.psi).all()
    immediate = get_approach("IDL").run(
        dom, SHORT.replace(episodes=29, averaged_episodes=1), IDENTIFIED.dynamics, 4
    )
    assert log_digest(immediate.log) != log_digest(runs[29].log)
    with pytest.raises(ValueError, match="xi_window"):
        IDLOptions(xi_window=0)
