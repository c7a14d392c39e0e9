"""The compiled two-robot dynamics (coordlearn.env.dynamics) against the plain-Python oracle, and
hand-built cases of the reward and collision accounting."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.control import event
from hypothesis.errors import InvalidArgument

import oracle
from coordlearn.env import rng
from coordlearn.env.config import COLLISION_UPDATES, DynamicsConfig, kernel_args, ordered_moves
from coordlearn.env.domains import DOMAIN_NAMES, load_domain
from coordlearn.env.dynamics import StepArrays, World, advance, env_step
from coordlearn.learners.rules import bootstrap_cell, epsilon_greedy, greedy, td_target
from coordlearn.params import Parameters

PARAMS = Parameters()
DOMAINS = {name: load_domain(name) for name in DOMAIN_NAMES}
#: Any reading's rules will do for the noise tests; these are the identified reading's.
IDENTIFIED_LIKE = DynamicsConfig(
    initial_q=5.0, swap_is_collision=False, collision_update="bootstrap_start"
)
N, E, S, W = range(4)  # the default action order NESW

#: More examples for a thorough search: COORDLEARN_EXAMPLES=5000 pytest tests/test_dynamics.py
EXAMPLES = int(os.environ.get("COORDLEARN_EXAMPLES", "150"))
SETTINGS = settings(
    deadline=None,
    max_examples=EXAMPLES,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)

configs = st.builds(
    DynamicsConfig,
    step_cap=st.integers(1, 80),
    move_cost=st.sampled_from([0.0, 0.05, 1.0]),
    swap_is_collision=st.booleans(),
    arrived_leaves=st.booleans(),
    collision_ends_episode=st.booleans(),
    collision_update=st.sampled_from(COLLISION_UPDATES),
    action_order=st.permutations("NESW").map("".join),
)


class Compiled:
    """The compiled functions on numpy buffers, called directly from Python."""

    def __init__(self, domain, cfg):
        self.k = kernel_args(PARAMS, cfg)
        self.world = World(
            ordered_moves(domain.moves, cfg.action_order),
            np.array(domain.starts, dtype=np.int64),
            np.array(domain.goals, dtype=np.int64),
        )
        self.starts = self.world.starts

    @staticmethod
    def arrays(pos, active, act=(0, 0), s: oracle.Step | None = None) -> StepArrays:
        out = StepArrays.allocate()
        out.pos[:], out.active[:], out.act[:] = pos, active, act
        if s is not None:
            out.nxt[:], out.rew[:], out.reached[:] = s.nxt, s.rew, s.reached
        return out

    def step(self, pos, active, act):
        a = self.arrays(pos, active, act)
        collided = env_step(self.world, self.k, a, rng.stream(0))  # no noise: no draw
        return oracle.Step(
            (int(a.nxt[0]), int(a.nxt[1])),
            (float(a.rew[0]), float(a.rew[1])),
            (bool(a.reached[0]), bool(a.reached[1])),
            bool(collided),
        )

    def bootstrap(self, i, s: oracle.Step):
        return int(
            bootstrap_cell(
                i, s.collided, self.arrays((0, 0), (True, True), s=s), self.starts, self.k
            )
        )

    def advance(self, pos, active, s: oracle.Step):
        a = self.arrays(pos, active, s=s)
        done = advance(a, s.collided, self.starts, self.k)
        return [int(x) for x in a.pos], [bool(x) for x in a.active], bool(done)


def note(what: str) -> None:
    """A Hypothesis event (shown by --hypothesis-show-statistics); a no-op outside @given."""
    try:
        event(what)
    except InvalidArgument:
        pass


def check_step(domain, cfg, comp, pos, active, act, next_max):
    """One step of both implementations from the same state; returns the oracle's results."""
    moves = oracle.move_table(domain, cfg.action_order)
    want = oracle.step(moves, domain.goals, pos, active, act, cfg, PARAMS)
    got = comp.step(pos, active, act)
    assert got == want, (domain.name, pos, active, act)
    if want.collided:
        note("collision")
    if any(want.reached):
        note("arrival")
    if (
        not cfg.arrived_leaves
        and active[0] != active[1]
        and any(active[i] and moves[pos[i]][act[i]] == pos[1 - i] for i in (0, 1))
    ):
        note("bounced off an arrived robot")
    for i in (0, 1):
        if active[i]:
            b = oracle.bootstrap(i, want, domain.starts, cfg)
            assert comp.bootstrap(i, want) == b
            y = oracle.target(want.rew[i], b, next_max, cfg, PARAMS)
            assert td_target(want.rew[i], b, next_max, comp.k) == pytest.approx(y, abs=1e-12)
    after = oracle.advance(pos, active, want, domain.starts, cfg)
    assert comp.advance(pos, active, want) == after
    return want, after


@st.composite
def states(draw):
    """A domain, a config and a reachable state: an arrived robot sits on its goal, an active
    robot is off its goal, two active robots are on different cells, and a robot that stays on
    the grid after arriving is not shared with the other robot.  An active robot is put
    anywhere, within two moves of the other robot, or next to its goal, so that collisions,
    swaps, bounces and arrivals all occur."""
    domain = DOMAINS[draw(st.sampled_from(DOMAIN_NAMES))]
    cfg = draw(configs)
    n = domain.n_cells

    def around(cell, reach):
        cells = {cell}
        for _ in range(reach):
            cells |= {int(m) for c in cells for m in domain.moves[c]}
        return cells

    active = list(
        draw(st.sampled_from([(True, True)] * 3 + [(True, False), (False, True), (False, False)]))
    )
    pos = [None if active[i] else domain.goals[i] for i in (0, 1)]
    for i in (0, 1):
        if not active[i]:
            continue
        other = pos[1 - i]
        exclude = {domain.goals[i]}
        if other is not None and (active[1 - i] or not cfg.arrived_leaves):
            exclude.add(other)
        anchor = draw(st.sampled_from(["anywhere", "near the other", "near the goal"]))
        cells = set(range(n))
        if anchor == "near the other" and other is not None:
            cells = around(other, draw(st.integers(1, 2)))
        elif anchor == "near the goal":
            cells = around(domain.goals[i], 1)
        pos[i] = draw(st.sampled_from(sorted(cells - exclude) or sorted(set(range(n)) - exclude)))
    act = [draw(st.integers(0, 3)), draw(st.integers(0, 3))]
    return domain, cfg, pos, active, act


@settings(SETTINGS, max_examples=3 * EXAMPLES)
@given(states(), st.floats(-20, 40, allow_nan=False))
def test_one_step_agrees_with_oracle(state, next_max):
    domain, cfg, pos, active, act = state
    check_step(domain, cfg, Compiled(domain, cfg), pos, active, act, next_max)


def toward_goal(domain, moves, cell, goal):
    """The first action of the (reordered) move table that shortens the way to ``goal``."""
    dist = domain.distances[:, goal]
    return min(range(4), key=lambda a: dist[moves[cell][a]])


@SETTINGS
@given(
    name=st.sampled_from(DOMAIN_NAMES),
    cfg=configs,
    data=st.data(),
    plan=st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), min_size=1, max_size=80),
)
def test_whole_episode_agrees_with_oracle(name, cfg, data, plan):
    """Random action sequences from the start cells (or other start cells) to the episode's end.

    Codes 0-3 are actions; 4 and 5 mean "head for the goal", which makes arrivals and
    collisions in doorways common.
    """
    domain = DOMAINS[name]
    if data.draw(st.booleans(), label="other starts"):
        n = domain.n_cells
        a = data.draw(st.integers(0, n - 1), label="start 1")
        b = data.draw(st.integers(0, n - 1).filter(lambda s: s != a), label="start 2")
        domain = domain.with_starts((a, b))  # in swap maps the goals follow the starts
        if a == domain.goals[0] or b == domain.goals[1]:  # a marked goal under a start
            domain = domain.with_starts((a, b), goals=(b, a))
    comp = Compiled(domain, cfg)
    moves = oracle.move_table(domain, cfg.action_order)
    pos, active = list(domain.starts), [True, True]
    total, arrival, hit, t, done = [0.0, 0.0], [-1, -1], False, 0, False
    while t < cfg.step_cap and not done:
        codes = plan[t % len(plan)]
        act = [
            c if c < 4 else toward_goal(domain, moves, pos[i], domain.goals[i])
            for i, c in enumerate(codes)
        ]
        s, (new_pos, new_active, done) = check_step(domain, cfg, comp, pos, active, act, 1.0)
        for i in (0, 1):
            if active[i]:
                total[i] += s.rew[i]
                arrival[i] = t + 1 if s.reached[i] else arrival[i]
        hit = hit or s.collided
        t += 1
        if s.collided and not cfg.collision_ends_episode:
            assert new_pos == list(domain.starts) and new_active == active and not done
        pos, active = new_pos, new_active
    # episode-level accounting of the oracle
    if hit and cfg.collision_ends_episode:  # nobody had arrived: a collision needs both active
        assert done and max(total) <= PARAMS.collision_reward and arrival == [-1, -1]
    if done and not hit:
        assert arrival[0] > 0 and arrival[1] > 0 and max(arrival) == t
    if not done:
        assert t == cfg.step_cap


# ------------------------------------------------------------------ hand-built accounting

HG = DOMAINS["HG"]
TTG = DOMAINS["TTG"]
LITERAL_LIKE = DynamicsConfig()


def run_step(domain, cfg, pos, active, act):
    """The compiled step plus advance; checked against the oracle on the way."""
    comp = Compiled(domain, cfg)
    s, after = check_step(domain, cfg, comp, pos, active, act, 0.0)
    return s, after


@pytest.mark.parametrize("ends", [True, False])
def test_hg_doorway_collision(ends):
    cfg = LITERAL_LIKE.replace(collision_ends_episode=ends)
    door = HG.cell(2, 2)
    pos = [HG.cell(2, 1), HG.cell(2, 3)]
    s, (new_pos, new_active, done) = run_step(HG, cfg, pos, [True, True], [E, W])
    assert s.collided and s.nxt == (door, door)
    assert s.rew == (-10.0, -10.0) and s.reached == (False, False)
    if ends:
        assert done
    else:  # "transferred back to their original states", the episode goes on
        assert not done and new_pos == list(HG.starts) and new_active == [True, True]


def test_hg_collision_when_one_robot_bumps_and_the_other_moves_in():
    pos = [HG.cell(2, 2), HG.cell(2, 3)]  # robot 1 in the doorway bumps north into '#'
    s, _ = run_step(HG, LITERAL_LIKE, pos, [True, True], [N, W])
    assert s.collided and s.rew == (-10.0, -10.0)


def test_wall_bump_keeps_the_cell():
    pos = [HG.starts[0], HG.starts[1]]
    s, (new_pos, _, done) = run_step(HG, LITERAL_LIKE, pos, [True, True], [N, S])
    assert s.nxt == (pos[0], HG.cell(1, 4)) and s.rew == (-1.0, 0.0) and not s.collided
    assert new_pos == [pos[0], HG.cell(1, 4)] and not done
    s, _ = run_step(HG, LITERAL_LIKE, [HG.cell(0, 1), HG.cell(1, 4)], [True, True], [E, E])
    assert s.nxt == (HG.cell(0, 1), HG.cell(1, 4)) and s.rew == (-1.0, -1.0)  # '#' and frame


def test_reaching_the_goal():
    pos = [HG.cell(3, 4), HG.cell(0, 4)]
    s, (new_pos, new_active, done) = run_step(HG, LITERAL_LIKE, pos, [True, True], [S, S])
    assert s.reached == (True, False) and s.rew == (20.0, 0.0)
    assert new_pos[0] == HG.goals[0] and new_active == [False, True] and not done
    # the arrived robot no longer acts and earns nothing
    s, (new_pos2, new_active2, _) = run_step(HG, LITERAL_LIKE, new_pos, new_active, [N, S])
    assert s.nxt[0] == HG.goals[0] and s.rew[0] == 0.0 and not s.reached[0]
    assert new_pos2[0] == HG.goals[0] and new_active2 == [False, True]
    # the second arrival ends the episode
    s, (_, new_active3, done) = run_step(
        HG, LITERAL_LIKE, [HG.goals[0], HG.cell(3, 0)], [False, True], [N, S]
    )
    assert s.rew == (0.0, 20.0) and new_active3 == [False, False] and done


@pytest.mark.parametrize("swap", [True, False])
def test_swap(swap):
    cfg = LITERAL_LIKE.replace(swap_is_collision=swap)
    a, b = HG.cell(2, 1), HG.cell(2, 2)
    s, (new_pos, _, _) = run_step(HG, cfg, [a, b], [True, True], [E, W])
    assert s.nxt == (b, a)
    assert s.collided is swap
    assert s.rew == ((-10.0, -10.0) if swap else (0.0, 0.0))
    if not swap:
        assert new_pos == [b, a]


def test_ttg_shared_goal_arrived_robot_leaves():
    cfg = LITERAL_LIKE.replace(arrived_leaves=True)
    g = TTG.goals[0]
    s, (pos, active, done) = run_step(
        TTG, cfg, [TTG.cell(2, 1), TTG.cell(2, 2)], [True, True], [W, W]
    )
    assert s.reached == (True, False) and s.rew == (20.0, 0.0) and not s.collided
    assert pos == [g, TTG.cell(2, 1)] and active == [False, True] and not done
    s, (pos, active, done) = run_step(TTG, cfg, pos, active, [E, W])
    assert s.reached == (False, True) and s.rew == (0.0, 20.0) and not s.collided
    assert pos == [g, g] and active == [False, False] and done


def test_ttg_shared_goal_arrived_robot_stays_and_bounces():
    cfg = LITERAL_LIKE.replace(arrived_leaves=False)
    g = TTG.goals[0]
    s, (pos, active, done) = run_step(
        TTG, cfg, [TTG.cell(2, 1), TTG.cell(2, 2)], [True, True], [W, W]
    )
    assert s.reached == (True, False) and pos == [g, TTG.cell(2, 1)] and active == [False, True]
    for _ in range(3):  # the second robot can never finish: it is bounced like off a wall
        s, (pos, active, done) = run_step(TTG, cfg, pos, active, [N, W])
        assert s.nxt == (g, TTG.cell(2, 1)) and s.rew == (0.0, -1.0)
        assert not s.reached[1] and not s.collided and not done


def test_thin_wall_bump_in_the_tunnel_then_collision():
    """TTG's G (2, 0) has a single open neighbour, (2, 1): robot 1 there bumps north into the
    tunnel's thin wall (stays) while robot 2 follows it in from (2, 2): a collision."""
    g = TTG.goals[0]
    assert {int(x) for x in TTG.moves[g]} == {g, TTG.cell(2, 1)}
    s, _ = run_step(TTG, LITERAL_LIKE, [TTG.cell(2, 1), TTG.cell(2, 2)], [True, True], [W, W])
    assert not s.collided and s.nxt == (g, TTG.cell(2, 1)) and s.rew == (20.0, 0.0)
    s, _ = run_step(TTG, LITERAL_LIKE, [TTG.cell(2, 1), TTG.cell(2, 2)], [True, True], [N, W])
    assert s.collided and s.nxt == (TTG.cell(2, 1), TTG.cell(2, 1)) and s.rew == (-10.0, -10.0)


def test_bootstrap_codes():
    pos = [HG.cell(2, 1), HG.cell(2, 3)]
    expected = {
        "terminal": oracle.TERMINAL,
        "bootstrap_start": HG.starts[0],
        "bootstrap_next": HG.cell(2, 2),
        "none": oracle.NO_UPDATE,
    }
    for mode, cell in expected.items():
        cfg = LITERAL_LIKE.replace(collision_update=mode)
        comp = Compiled(HG, cfg)
        s = comp.step(pos, [True, True], [E, W])
        assert comp.bootstrap(0, s) == cell
    comp = Compiled(HG, LITERAL_LIKE)
    s = comp.step([HG.cell(3, 4), HG.cell(0, 4)], [True, True], [S, S])
    assert comp.bootstrap(0, s) == oracle.TERMINAL and comp.bootstrap(1, s) == HG.cell(1, 4)


def test_move_cost_is_learning_only():
    cfg = LITERAL_LIKE.replace(move_cost=0.5)
    k = kernel_args(PARAMS, cfg)
    s, _ = run_step(HG, cfg, [HG.cell(3, 4), HG.cell(0, 4)], [True, True], [S, S])
    assert s.rew == (20.0, 0.0)  # the environment reward is untouched
    assert td_target(20.0, oracle.TERMINAL, 123.0, k) == pytest.approx(19.5)
    assert td_target(0.0, HG.cell(1, 4), 2.0, k) == pytest.approx(-0.5 + 0.95 * 2.0)


# ------------------------------------------------------------------------ action choice


def test_greedy_random_ties_pick_every_tied_action():
    row = np.array([1.0, 3.0, 3.0, 3.0])
    stream = rng.stream(1234)
    picks = [greedy(row, True, stream) for _ in range(600)]
    counts = np.bincount(picks, minlength=4)
    assert counts[0] == 0
    assert (counts[1:] > 150).all()  # 200 expected each, sd about 11.5
    stream = rng.stream(99)
    all_tied = np.bincount([greedy(np.zeros(4), True, stream) for _ in range(800)], minlength=4)
    assert (all_tied > 150).all()


def test_greedy_random_ties_are_seeded():
    row = np.zeros(4)
    stream = rng.stream(7)
    first = [greedy(row, True, stream) for _ in range(50)]
    stream = rng.stream(7)
    assert [greedy(row, True, stream) for _ in range(50)] == first
    stream = rng.stream(8)
    assert [greedy(row, True, stream) for _ in range(50)] != first


def test_greedy_first_tie_and_unique_max():
    stream = rng.stream(3)
    before = stream.copy()
    assert greedy(np.array([1.0, 3.0, 3.0, 3.0]), False, stream) == 1
    assert greedy(np.zeros(4), False, stream) == 0
    assert greedy(np.array([-1.0, -1.0, -0.5, -1.0]), False, stream) == 2
    assert np.array_equal(stream, before)  # first-index ties draw nothing
    assert {greedy(np.array([0.0, 0.0, 5.0, 0.0]), True, stream) for _ in range(100)} == {2}
    assert greedy(np.arange(16.0)[::-1].copy(), False, stream) == 0


def test_epsilon_greedy_explores_at_rate_epsilon():
    row = np.array([0.0, 1.0, 0.0, 0.0])
    stream = rng.stream(5)
    picks = np.array([epsilon_greedy(row, 0.1, True, stream) for _ in range(20000)])
    off = (picks != 1).mean()
    assert abs(off - 0.075) < 0.01  # 3/4 of the exploratory draws leave the greedy action
    counts = np.bincount(picks[picks != 1], minlength=4)[[0, 2, 3]]
    assert (counts > 0.25 * 0.075 * 20000).all()
    stream = rng.stream(5)
    uniform = np.bincount(
        [epsilon_greedy(row, 1.0, False, stream) for _ in range(4000)], minlength=4
    )
    assert (np.abs(uniform - 1000) < 150).all()
    assert {epsilon_greedy(row, 0.0, True, stream) for _ in range(200)} == {1}


class StreamDraws:
    """The compiled stream read from Python, as the oracle's ``rng``."""

    def __init__(self, seed: int) -> None:
        self.state = rng.stream(seed)

    def random(self) -> float:
        return float(rng.random(self.state))


@settings(max_examples=300, deadline=None)
@given(
    domain_name=st.sampled_from(DOMAIN_NAMES),
    noise=st.sampled_from([0.1, 0.2, 0.5]),
    seed=st.integers(0, 2**31 - 2),
    data=st.data(),
)
def test_failing_moves_agree_with_the_oracle_draw_for_draw(domain_name, noise, seed, data):
    """Action noise (an invented rule): the compiled step and the oracle draw the same
    failures from the same stream, and consume the same number of draws."""
    domain = DOMAINS[domain_name]
    cfg = IDENTIFIED_LIKE.replace(action_noise=noise)
    n = domain.n_cells
    pos = [data.draw(st.integers(0, n - 1)), data.draw(st.integers(0, n - 1))]
    active = [data.draw(st.booleans()), data.draw(st.booleans())]
    act = [data.draw(st.integers(0, 3)), data.draw(st.integers(0, 3))]
    comp = Compiled(domain, cfg)
    ours, theirs = rng.stream(seed), StreamDraws(seed)
    a = comp.arrays(pos, active, act)
    collided = env_step(comp.world, comp.k, a, ours)
    want = oracle.step(
        oracle.move_table(domain, cfg.action_order),
        domain.goals,
        pos,
        active,
        act,
        cfg,
        PARAMS,
        theirs,
    )
    assert (tuple(int(x) for x in a.nxt), tuple(float(x) for x in a.rew), bool(collided)) == (
        want.nxt,
        want.rew,
        want.collided,
    )
    assert rng.random(ours) == theirs.random()  # the same number of draws was taken


def test_failing_moves_fail_as_often_as_the_noise_says():
    hg = DOMAINS["HG"]
    cfg = IDENTIFIED_LIKE.replace(action_noise=0.2)
    comp = Compiled(hg, cfg)
    stream = rng.stream(3)
    a = comp.arrays([hg.cell(2, 0), hg.cell(2, 4)], [True, True], [1, 3])  # both step inwards
    stays = 0
    for _ in range(20_000):
        env_step(comp.world, comp.k, a, stream)
        stays += int(a.nxt[0] == a.pos[0]) + int(a.nxt[1] == a.pos[1])
        assert all(a.rew[i] == 0.0 for i in (0, 1) if a.nxt[i] == a.pos[i])  # no bump
    assert abs(stays / 40_000 - 0.2) < 0.01
    with pytest.raises(ValueError, match="action_noise must lie in"):
        cfg.replace(action_noise=1.0)
