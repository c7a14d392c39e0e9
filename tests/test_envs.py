"""The PettingZoo environments (:mod:`coordlearn.envs`): PettingZoo's own API checks on every
domain under both readings, and the environment against the compiled kernel of the learners
(and the plain-Python oracle) on seeded random action sequences (Section V-A's rules)."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

from gymnasium.utils import seeding  # noqa: E402
from numba import njit  # noqa: E402
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test  # noqa: E402

from coordlearn import envs  # noqa: E402
from coordlearn.env import rng as kernel_rng  # noqa: E402
from coordlearn.env.domains import DOMAIN_NAMES  # noqa: E402
from coordlearn.env.dynamics import advance_pair, step_pair  # noqa: E402
from coordlearn.experiment.readings import get_reading  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import oracle  # noqa: E402

READINGS = ("literal", "identified")
CASES = [(d, r) for d in DOMAIN_NAMES for r in READINGS]
#: Random action sequences per domain and reading in the kernel-agreement test.
SEQUENCES = 1000
#: Longest sequence; an episode still running then is compared up to there (with the
#: shortest-path bias of :func:`drive` nearly all end well before).
LENGTH = 300
#: Step caps below T = 1000, so that truncation is exercised by the random sequences too.
SHORT_CAPS = (1, 3, 8, 25)
SHORT_CAP_SEQUENCES = 40  # per short cap, on top of SEQUENCES


def quiet(fn, *args, **kwargs):
    """Run one of PettingZoo's checks with its advisory warnings silenced.

    ``api_test`` warns "Observation is not a NumPy array" for any non-array observation,
    Discrete's integers included, and that a MultiDiscrete space "probably should be" Box
    or Discrete; neither is a failure.  Every other warning stays an error.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message="Observation is not a NumPy array")
        warnings.filterwarnings("ignore", message="Observation space for each agent probably")
        return fn(*args, **kwargs)


# --------------------------------------------------------------------------- PettingZoo's tests


@pytest.mark.parametrize("domain,reading", CASES, ids=[f"{d}-{r}" for d, r in CASES])
def test_pettingzoo_api(domain, reading, capsys):
    for observe_other in (False, True):
        quiet(
            parallel_api_test,
            envs.parallel_env(domain, reading, observe_other=observe_other),
            num_cycles=1000,
        )
        quiet(
            parallel_seed_test,
            lambda oo=observe_other: envs.parallel_env(domain, reading, observe_other=oo),
        )
        quiet(api_test, envs.env(domain, reading, observe_other=observe_other), num_cycles=1000)
        quiet(seed_test, lambda oo=observe_other: envs.env(domain, reading, observe_other=oo))
    out = capsys.readouterr().out
    assert out.count("Passed Parallel API test") == 2 and out.count("Passed API test") == 2


# --------------------------------------------------------------------------- the kernel


@njit(cache=False)
def kernel_reference(
    moves,
    goals,
    starts,
    k,
    actions,
    lengths,
    cells,
    rewards,
    collided,
    terminated,
    truncated,
    finished,
    seeds,
):
    """Drive the compiled step exactly as the learners' loop does (``il.il_loop``): per
    sequence, ``step_pair`` then ``advance_pair`` until the episode ends, the step cap, or
    the sequence's length.  Per step the outputs of the robots active before it (-1 / NaN /
    False for the others).  With action noise (an invented rule) each sequence's failing
    moves draw from a stream seeded with ``seeds[s]``, as the environment's reset seeds it."""
    stream = kernel_rng.stream(0)
    for s in range(actions.shape[0]):
        if k.action_noise > 0.0:
            kernel_rng.seed_stream(stream, seeds[s])
        p0, p1, on0, on1 = starts[0], starts[1], True, True
        t = 0
        done = False
        while t < k.step_cap and t < lengths[s]:
            n0, n1, r0, r1, g0, g1, hit = step_pair(
                moves, goals, p0, p1, actions[s, t, 0], actions[s, t, 1], on0, on1, k, stream
            )
            q0, q1, o0, o1, done = advance_pair(p0, p1, on0, on1, n0, n1, g0, g1, hit, starts, k)
            cap = t + 1 >= k.step_cap
            if on0:
                cells[s, t, 0], rewards[s, t, 0] = q0, r0
                terminated[s, t, 0] = done or g0
                truncated[s, t, 0] = cap and not (done or g0)
            if on1:
                cells[s, t, 1], rewards[s, t, 1] = q1, r1
                terminated[s, t, 1] = done or g1
                truncated[s, t, 1] = cap and not (done or g1)
            collided[s, t] = hit
            p0, p1, on0, on1 = q0, q1, o0, o1
            t += 1
            if done:
                break
        finished[s] = done or t >= k.step_cap


class Records:
    """Per sequence and step, what the environment reported (the layout of the reference)."""

    def __init__(self, count: int, length: int) -> None:
        self.actions = np.zeros((count, length, 2), dtype=np.int64)
        self.lengths = np.zeros(count, dtype=np.int64)
        self.cells = -np.ones((count, length, 2), dtype=np.int64)
        self.rewards = np.full((count, length, 2), np.nan)
        self.collided = np.zeros((count, length), dtype=np.bool_)
        self.terminated = np.zeros((count, length, 2), dtype=np.bool_)
        self.truncated = np.zeros((count, length, 2), dtype=np.bool_)
        self.finished = np.zeros(count, dtype=np.bool_)

    def fields(self):
        return (
            self.cells,
            self.rewards,
            self.collided,
            self.terminated,
            self.truncated,
            self.finished,
        )


def drive(par, count: int, length: int, rng: np.random.Generator) -> Records:
    """Run ``count`` episodes of random actions through the Python API.

    Each robot takes, with probability 1/2, a move that shortens its path to the goal and
    otherwise a uniform action, so that arrivals happen on the large maps too; the actions
    are recorded, and the kernel is later driven with the very same sequences.
    """
    rec = Records(count, length)
    d = par.domain
    dist = d.distances
    towards = [dist[par._moves, d.goals[i]] for i in (0, 1)]  # (N, 4) distance after a move
    for s in range(count):
        obs, _ = par.reset(seed=s)
        t = 0
        while par.agents and t < length:
            acts = {}
            for agent in par.agents:
                i = envs.AGENTS.index(agent)
                cell = int(obs[agent])
                if rng.random() < 0.5:
                    best = np.flatnonzero(towards[i][cell] == towards[i][cell].min())
                    a = int(rng.choice(best))
                else:
                    a = int(rng.integers(4))
                acts[agent] = a
                rec.actions[s, t, i] = a
            obs, rew, term, trunc, info = par.step(acts)
            assert set(obs) == set(rew) == set(term) == set(trunc) == set(info) == set(acts)
            hits = {info[a]["collision"] for a in info}
            assert len(hits) == 1
            rec.collided[s, t] = hits.pop()
            for agent in obs:
                i = envs.AGENTS.index(agent)
                rec.cells[s, t, i] = obs[agent]
                rec.rewards[s, t, i] = rew[agent]
                rec.terminated[s, t, i] = term[agent]
                rec.truncated[s, t, i] = trunc[agent]
                assert info[agent]["arrived"] == (rew[agent] == par.params.goal_reward)
            t += 1
        rec.lengths[s] = t
        rec.finished[s] = not par.agents
    return rec


def reference(par, rec: Records) -> Records:
    ref = Records(*rec.actions.shape[:2])
    # drive() resets sequence s with seed s; the environment then seeds its noise stream
    # with the first draw of its np_random (only when the reading has action noise)
    seeds = np.array(
        [int(seeding.np_random(s)[0].integers(2**31 - 1)) for s in range(len(rec.lengths))]
    )
    kernel_reference(
        par._moves,
        par._goals,
        par._starts,
        par._kernel,
        rec.actions,
        rec.lengths,
        *ref.fields(),
        seeds,
    )
    return ref


def assert_same(rec: Records, ref: Records, what: str) -> None:
    names = ("cells", "rewards", "collisions", "terminations", "truncations", "episode ends")
    for name, ours, theirs in zip(names, rec.fields(), ref.fields()):
        np.testing.assert_array_equal(ours, theirs, err_msg=f"{what}: {name} differ")


def oracle_check(par, rec: Records, count: int) -> None:
    """The first ``count`` sequences against ``tests/oracle.py`` (written from the rules,
    not from the compiled code)."""
    cfg, d = par.dynamics, par.domain
    moves = oracle.move_table(d, cfg.action_order)
    for s in range(count):
        pos, active = list(d.starts), [True, True]
        for t in range(rec.lengths[s]):
            st = oracle.step(moves, d.goals, pos, active, list(rec.actions[s, t]), cfg, par.params)
            new_pos, new_active, done = oracle.advance(pos, active, st, d.starts, cfg)
            assert bool(rec.collided[s, t]) == st.collided
            for i in (0, 1):
                if active[i]:
                    assert rec.cells[s, t, i] == new_pos[i], (s, t, i)
                    assert rec.rewards[s, t, i] == st.rew[i], (s, t, i)
                    assert rec.terminated[s, t, i] == (done or st.reached[i]), (s, t, i)
            pos, active = new_pos, new_active
            if done:
                break


@pytest.mark.parametrize("domain", DOMAIN_NAMES)
def test_environment_matches_the_kernel(domain):
    rng = np.random.default_rng([11, DOMAIN_NAMES.index(domain)])
    for reading in READINGS:
        par = envs.parallel_env(domain, reading)
        rec = drive(par, SEQUENCES, LENGTH, rng)
        assert_same(rec, reference(par, rec), f"{domain} {reading}")
        if par.dynamics.action_noise > 0.0:
            # the oracle draws no failing moves: check the reading's other rules without them
            # (tests/test_dynamics.py checks the noise against the oracle)
            still = envs.parallel_env(
                domain, reading, dynamics=par.dynamics.replace(action_noise=0.0)
            )
            oracle_check(still, drive(still, 100, LENGTH, rng), 100)
        else:
            oracle_check(par, rec, 100)
        # the random sequences must reach every kind of step, or the test proves little
        assert rec.collided.any() and (rec.rewards == par.params.wall_reward).any()
        assert (rec.rewards == par.params.goal_reward).any()
        cut = 0
        for cap in SHORT_CAPS:
            short = envs.parallel_env(domain, reading, dynamics=par.dynamics.replace(step_cap=cap))
            rec = drive(short, SHORT_CAP_SEQUENCES, LENGTH, rng)
            assert_same(rec, reference(short, rec), f"{domain} {reading} T={cap}")
            assert rec.finished.all()
            cut += int(rec.truncated.any(axis=(1, 2)).sum())
        assert cut > 0


@pytest.mark.parametrize(
    "changes",
    [
        {"collision_ends_episode": False},
        {"arrived_leaves": False, "swap_is_collision": True},
        {"action_order": "ESWN", "collision_ends_episode": False, "arrived_leaves": False},
    ],
)
def test_other_rules_match_the_kernel(changes):
    # the open points that neither reading uses still follow the kernel
    rng = np.random.default_rng(5)
    for domain in ("TTG", "TR"):
        dyn = get_reading("literal").dynamics.replace(step_cap=60, **changes)
        par = envs.parallel_env(domain, "literal", dynamics=dyn, observe_other=False)
        rec = drive(par, 200, LENGTH, rng)
        assert_same(rec, reference(par, rec), f"{domain} {changes}")
        oracle_check(par, rec, 50)


def test_step_cap_truncates_at_t():
    # both robots of HG start on the top row: pushing north bumps the wall every step
    # (the first identified reading: T = 1000 and no failing moves)
    par = envs.parallel_env("HG", "first-identified")
    north = par.action_names.index("N")
    par.reset(seed=0)
    total = {a: 0.0 for a in par.agents}
    for t in range(1, 1001):
        _, rew, term, trunc, _ = par.step({a: north for a in par.agents})
        for a in rew:
            total[a] += rew[a]
        assert not any(term.values())
        assert all(trunc.values()) == (t == 1000)
    assert par.agents == [] and total == {"robot_1": -1000.0, "robot_2": -1000.0}
    with pytest.raises(RuntimeError):
        par.step({})


def test_arrived_robot_leaves_and_collision_info():
    par = envs.parallel_env("HG", "literal")
    d = par.domain
    dist = d.distances
    obs, _ = par.reset()
    # robot 1 walks a shortest path home while robot 2 bumps into the top wall
    north = par.action_names.index("N")
    while "robot_1" in par.agents:
        cell = int(obs["robot_1"])
        a = int(np.argmin(dist[par._moves[cell], d.goals[0]]))
        obs, rew, term, _, info = par.step({"robot_1": a, "robot_2": north})
    assert term == {"robot_1": True, "robot_2": False} and rew["robot_1"] == 20.0
    assert info["robot_1"] == {"collision": False, "arrived": True}
    assert par.agents == ["robot_2"] and par.state()[0] == d.n_cells
    with pytest.raises(ValueError, match="robot_2"):
        par.step({"robot_1": 0})


def test_collision_ends_the_episode_for_both():
    # TTG: both robots head for the one shared goal; an ending collision terminates both
    par = envs.parallel_env("TTG", "literal")
    rng = np.random.default_rng(0)
    for _ in range(200):
        par.reset()
        while par.agents:
            _, rew, term, trunc, info = par.step({a: int(rng.integers(4)) for a in par.agents})
        if info[next(iter(info))]["collision"] and len(term) == 2:
            assert term == {"robot_1": True, "robot_2": True}
            assert rew == {"robot_1": -10.0, "robot_2": -10.0}
            assert not any(trunc.values())
            return
    pytest.fail("no collision in 200 random episodes")


def test_observe_other_uses_idls_perception():
    from coordlearn.learners.idl import vision_distances

    rng = np.random.default_rng(3)
    for domain in ("HG", "CMU"):
        par = envs.parallel_env(domain, "identified", observe_other=True)
        n = par.n_cells
        assert par.observation_space("robot_1") == envs.pettingzoo.gymnasium.spaces.MultiDiscrete(
            [n, n + 1]
        )
        vision = vision_distances(par.domain, "euclidean")
        seen_any = unseen_any = False
        for game in range(30):
            # seeded, so that the test repeats exactly: unseeded, the robots of CMU (a large
            # map) never came within R of each other in 30 random games in about 3 runs of
            # 100, and `seen_any` failed; these 30 games see both branches on both maps
            obs, _ = par.reset(seed=game)
            while par.agents:
                state = par.state()
                for agent, o in obs.items():
                    i = envs.AGENTS.index(agent)
                    # a robot that just arrived sees its goal; the state has it gone (N)
                    own = state[i] if state[i] < n else par.domain.goals[i]
                    assert o.dtype == np.int64 and o[0] == own
                    other = state[1 - i]
                    if other < n and vision[o[0], other] <= 2.0:
                        assert o[1] == other
                        seen_any = True
                    else:
                        assert o[1] == n
                        unseen_any = True
                obs, *_ = par.step({a: int(rng.integers(4)) for a in par.agents})
        assert seen_any and unseen_any


@pytest.mark.parametrize("reading", ["literal", "identified"])
def test_reset_seeds_np_random_like_gymnasium(reading):
    par = envs.parallel_env("HG", reading)
    par.reset(seed=7)
    draws = par.np_random.random(3)
    expected, seed = seeding.np_random(7)
    if par.dynamics.action_noise > 0.0:
        expected.integers(2**31 - 1)  # the reset seeded the failing moves' stream from it
    assert np.array_equal(draws, expected.random(3)) and par.np_random_seed == seed == 7
    par.reset()  # no seed: the generator goes on
    assert not np.array_equal(par.np_random.random(3), draws)
    par.reset(seed=7)
    assert np.array_equal(par.np_random.random(3), draws)


def test_render_modes():
    par = envs.parallel_env("HG", render_mode="ansi")
    par.reset(seed=0)
    text = par.render()
    d = par.domain
    lines = text.splitlines()
    assert lines[0] == "HG t=0: robot_1 (0, 0), robot_2 (0, 4)"
    assert "\n".join(lines[1:]) == d.render()  # at the start the robots sit on their starts
    par.step({"robot_1": par.action_names.index("S"), "robot_2": par.action_names.index("S")})
    assert par.render().splitlines()[2].split() == ["1", ".", "#", ".", "2"]

    img_env = envs.parallel_env("CMU", render_mode="rgb_array")
    img_env.reset()
    img = img_env.render()
    k = envs.pettingzoo.CELL_PIXELS
    assert img.dtype == np.uint8 and img.shape == (
        img_env.domain.height * k,
        img_env.domain.width * k,
        3,
    )
    for i, colour in enumerate(envs.pettingzoo._ROBOT):
        r, c = img_env.domain.coords[img_env.domain.starts[i]]
        assert tuple(img[r * k + k // 2, c * k + k // 2]) == colour
    with pytest.warns(UserWarning, match="render_mode"):
        assert envs.parallel_env("HG").render() is None
    with pytest.raises(ValueError):
        envs.parallel_env("HG", render_mode="human")


def test_ids_and_make():
    assert envs.ENV_IDS == tuple(f"coordlearn/{d}-v0" for d in DOMAIN_NAMES)
    par = envs.make("coordlearn/CMU-v0", reading="literal", observe_other=True)
    assert isinstance(par, envs.TwoRobotGridEnv) and par.domain.name == "CMU"
    assert par.reading.name == "literal" and par.observe_other
    assert str(par) == "coordlearn_cmu_v0"
    aec = envs.make("COORDLEARN/hg-v0", api="aec")
    assert aec.unwrapped.domain.name == "HG" and aec.unwrapped.reading.name == "identified"
    with pytest.raises(KeyError, match="coordlearn/HG-v0"):
        envs.make("HG-v1")
    with pytest.raises(ValueError):
        envs.make("coordlearn/HG-v0", api="gym")


def test_identified_reading_places_the_robots_as_the_reading_says():
    for domain in DOMAIN_NAMES:
        par = envs.parallel_env(domain, "identified")
        obs, _ = par.reset()
        assert [int(obs[a]) for a in envs.AGENTS] == list(
            get_reading("identified").domain(domain).starts
        )


def test_core_does_not_import_pettingzoo():
    code = (
        "import sys, coordlearn, coordlearn.cli, coordlearn.experiment.protocol, "
        "coordlearn.learners, coordlearn.env.dynamics; "
        "bad = [m for m in ('pettingzoo', 'gymnasium') if m in sys.modules]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
