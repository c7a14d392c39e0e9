"""The PettingZoo environments with n robots (beyond the paper): PettingZoo's own API checks
for n = 2, 3, 4, and the environment against the team learners' step; at n = 2 the team
environment steps as the two-robot one."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test  # noqa: E402

from coordlearn import envs  # noqa: E402
from coordlearn.env.config import kernel_args  # noqa: E402
from coordlearn.env.nrobots import TeamArrays, team_advance, team_step  # noqa: E402
from coordlearn.params import Parameters  # noqa: E402


def quiet(fn, *args, **kwargs):
    # PettingZoo's advisory warnings about non-array observations and MultiDiscrete spaces
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message="Observation is not a NumPy array")
        warnings.filterwarnings("ignore", message="Observation space for each agent probably")
        return fn(*args, **kwargs)


@pytest.mark.parametrize("robots", [2, 3, 4])
@pytest.mark.parametrize("domain", ["HG", "TTG", "CMU"])
def test_pettingzoo_api_for_n_robots(domain, robots, capsys):
    for observe_other in (False, True):
        quiet(
            parallel_api_test,
            envs.team_parallel_env(domain, robots, observe_other=observe_other),
            num_cycles=500,
        )
        quiet(
            parallel_seed_test,
            lambda oo=observe_other: envs.team_parallel_env(domain, robots, observe_other=oo),
        )
    quiet(api_test, envs.team_env(domain, robots), num_cycles=500)
    assert capsys.readouterr().out.count("Passed Parallel API test") == 2


def test_make_takes_a_robot_count():
    env = envs.make("coordlearn/TR-v0", robots=4, reading="literal")
    assert isinstance(env, envs.TeamGridEnv) and env.possible_agents[-1] == "robot_4"
    obs, _ = envs.make("coordlearn/TR-v0", robots=3, observe_other=True).reset(seed=0)
    assert obs["robot_1"].shape == (3,)
    with pytest.raises(ValueError, match="no standard placement"):
        envs.make("coordlearn/MIT-v0", robots=3)


def test_at_two_robots_it_steps_as_the_two_robot_environment():
    rng = np.random.default_rng(1)
    for domain in ("HG", "TTG", "ISR"):
        two = envs.parallel_env(domain)
        team = envs.team_parallel_env(domain, 2)
        for episode in range(50):
            a, _ = two.reset(seed=episode)
            b, _ = team.reset(seed=episode)
            assert {k: int(v) for k, v in a.items()} == {k: int(v) for k, v in b.items()}
            while two.agents:
                assert team.agents == two.agents
                act = {x: int(rng.integers(4)) for x in two.agents}
                out_a, out_b = two.step(act), team.step(act)
                for got, want in zip(out_b[:4], out_a[:4]):
                    assert {k: np.asarray(v).tolist() for k, v in got.items()} == {
                        k: np.asarray(v).tolist() for k, v in want.items()
                    }
                for x in out_a[4]:
                    assert out_b[4][x]["collision"] == out_a[4][x]["collision"]
                    assert out_b[4][x]["arrived"] == out_a[4][x]["arrived"]
            assert not team.agents


def test_the_environment_is_the_learners_step():
    env = envs.team_parallel_env("TR", 4)
    params = Parameters()
    k = kernel_args(params, env.dynamics)
    rng = np.random.default_rng(2)
    s = TeamArrays.allocate(4)
    assert k.action_noise > 0  # the identified reading: failing moves draw from the stream
    for episode in range(100):
        env.reset(seed=episode)
        stream = env._stream.copy()  # the episode's draws, as the environment makes them
        s.pos[:] = env.domain.starts
        s.active[:] = True
        while env.agents:
            act = {x: int(rng.integers(4)) for x in env.agents}
            for i, name in enumerate(env.possible_agents):
                s.act[i] = act.get(name, 0)
            live = [i for i in range(4) if s.active[i]]
            collided = team_step(env._moves, env._goals, s, k, stream)
            rewards = dict(zip(live, s.rew[live]))
            team_advance(s, collided, env._starts, k)
            _, got, *_ = env.step(act)
            assert {env.possible_agents.index(a): r for a, r in got.items()} == pytest.approx(
                rewards
            )


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"domain": 3}, TypeError, "domain must be a domain name"),
        ({"domain": "XX"}, KeyError, "domain: "),
        ({"reading": "nope"}, KeyError, "reading: unknown reading 'nope'"),
        ({"robots": 2.5}, TypeError, "robots must be a whole number"),
        ({"robots": 5}, ValueError, "no standard placement of 5 robots on HG"),
        ({"observe_other": "yes"}, TypeError, "observe_other must be True or False"),
        ({"perception_distance": -1.0}, ValueError, "perception_distance must be a finite"),
        ({"params": {}}, TypeError, "params must be a Parameters"),
    ],
)
def test_bad_arguments_name_the_argument(kwargs, error, match):
    with pytest.raises(error, match=match):
        envs.team_parallel_env(**{"domain": "HG", "robots": 3, **kwargs})
