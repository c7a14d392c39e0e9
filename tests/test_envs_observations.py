"""PettingZoo observations beyond the defaults: an arrived robot that stays on its goal
(``arrived_leaves = False``) and perception distances other than Table I's R = 2."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from coordlearn import envs  # noqa: E402
from coordlearn.experiment.readings import get_reading  # noqa: E402
from coordlearn.params import Parameters  # noqa: E402


def walk_robot_1_home(par, other_action: str = "N"):
    """Robot 1 takes a shortest path to its goal while robot 2 repeats ``other_action``;
    returns the last step's outputs."""
    d = par.domain
    obs, _ = par.reset(seed=0)  # seeded: a reading with failing moves repeats exactly
    a2 = par.action_names.index(other_action)
    out = None
    while "robot_1" in par.agents:
        cell = int(obs["robot_1"][0] if par.observe_other else obs["robot_1"])
        a1 = int(np.argmin(d.distances[par._moves[cell], d.goals[0]]))
        out = par.step({"robot_1": a1, "robot_2": a2})
        obs = out[0]
    return out


@pytest.mark.parametrize("leaves", [True, False])
def test_an_arrived_robot_that_stays_is_seen_and_in_the_state(leaves):
    """TTG: robot 1 walks home while robot 2 waits at its start.  With ``arrived_leaves``
    the state and robot 2's observation say "gone" (N); when it stays on its goal, the state
    holds its goal cell and robot 2 perceives it there once it is within R."""
    dyn = get_reading("literal").dynamics.replace(arrived_leaves=leaves)
    par = envs.parallel_env("TTG", "literal", dynamics=dyn, observe_other=True)
    d, n = par.domain, par.n_cells
    obs, rew, term, _, _ = walk_robot_1_home(par, "N")
    assert term["robot_1"] and rew["robot_1"] == 20.0 and par.agents == ["robot_2"]
    goal = d.goals[0]
    assert par.state()[0] == (n if leaves else goal)
    # bring robot 2 next to robot 1's goal (TTG's goals coincide: robot 2 walks home too)
    seen = []
    while par.agents:
        cell = int(obs["robot_2"][0])
        toward = int(np.argmin(d.distances[par._moves[cell], d.goals[1]]))
        obs, rew, term, _, info = par.step({"robot_2": toward})
        if par.agents:
            o = obs["robot_2"]
            near = np.hypot(*(d.coords[int(o[0])] - d.coords[goal])) <= 2.0
            seen.append((bool(near), int(o[1])))
        if len(seen) > 50:
            break
    if leaves:
        assert all(other == n for _, other in seen)
    else:
        assert any(near for near, _ in seen)
        assert all(other == (goal if near else n) for near, other in seen)


def test_an_arrived_robot_that_stays_is_an_obstacle():
    """HG: robot 1 arrives and stays on its goal; robot 2 stepping into that cell bumps back
    (-1, like a wall) instead of passing, and its observation then shows robot 1."""
    # without the identified reading's failing moves (action_noise): every move below must be
    # the one asked for (with them, one run in ten failed: a noisy step missed the goal)
    dyn = get_reading("identified").dynamics.replace(arrived_leaves=False, action_noise=0.0)
    par = envs.parallel_env("HG", "identified", dynamics=dyn, observe_other=True)
    d = par.domain
    walk_robot_1_home(par, "N")
    goal = d.goals[0]
    # put robot 2 next to robot 1's goal by its own moves: a shortest path to a neighbour
    target = next(int(c) for c in par._moves[goal] if c != goal)
    obs = {"robot_2": np.array([par.state()[1], 0])}
    for _ in range(40):
        cell = int(obs["robot_2"][0])
        if cell == target:
            break
        step = int(np.argmin(d.distances[par._moves[cell], target]))
        obs, *_ = par.step({"robot_2": step})
    assert int(obs["robot_2"][0]) == target and int(obs["robot_2"][1]) == goal
    into = int(np.flatnonzero(par._moves[target] == goal)[0])
    obs, rew, term, _, _ = par.step({"robot_2": into})
    assert rew["robot_2"] == -1.0 and int(obs["robot_2"][0]) == target and not term["robot_2"]


@pytest.mark.parametrize("radius", [0.0, 1.0, 1.5, 3.0, 10.0])
@pytest.mark.parametrize("how", ["argument", "params"])
def test_the_perception_distance_decides_what_a_robot_sees(radius, how):
    """R other than 2, given to the environment or through Table I's parameters: a robot
    observes the other exactly when their cells' Euclidean distance is at most R."""
    kwargs = (
        {"perception_distance": radius}
        if how == "argument"
        else {"params": Parameters(perception_distance=radius)}
    )
    par = envs.parallel_env("HG", "identified", observe_other=True, **kwargs)
    assert par.perception_distance == radius
    coords = par.domain.coords
    n = par.n_cells
    rng = np.random.default_rng(int(radius * 10))
    counts = {"seen": 0, "unseen": 0}
    for game in range(20):
        obs, _ = par.reset(seed=game)
        for _ in range(60):
            state = par.state()
            for agent, o in obs.items():
                i = envs.AGENTS.index(agent)
                other = state[1 - i]
                if other < n and np.hypot(*(coords[o[0]] - coords[other])) <= radius:
                    assert o[1] == other
                    counts["seen"] += 1
                else:
                    assert o[1] == n
                    counts["unseen"] += 1
            if not par.agents:
                break
            obs, *_ = par.step({a: int(rng.integers(4)) for a in par.agents})
    if radius >= 10.0:
        assert counts["seen"] > counts["unseen"]  # HG is 5 x 5: seen unless gone
    elif radius == 0.0:
        assert counts["seen"] == 0 < counts["unseen"]  # robots never share a cell
    else:
        assert counts["seen"] > 0 and counts["unseen"] > 0


def test_a_wider_radius_sees_at_least_what_a_narrower_one_sees():
    d = envs.parallel_env("HG", "identified", observe_other=True, perception_distance=1.0)
    w = envs.parallel_env("HG", "identified", observe_other=True, perception_distance=3.0)
    assert (d._within <= w._within).all() and (w._within & ~d._within).any()
    assert d._within.diagonal().all()
