"""The environments check what they are given where it is given (issue 18, item 5): the AEC
form refuses an out-of-range action at once, naming the agent, and stays usable; bad
constructor arguments raise ValueError or TypeError naming the argument (never an
AttributeError from deep inside); a negative, NaN or infinite perception distance is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from coordlearn import envs  # noqa: E402
from coordlearn.params import Parameters  # noqa: E402


def _play(aec, actions):
    """Step the AEC env with ``actions`` (one per turn); the rewards of each full step."""
    out = []
    for a in actions:
        aec.step(a)
        if aec.agent_selection == envs.AGENTS[0]:
            out.append(dict(aec.rewards))
    return out


@pytest.mark.parametrize("bad", [7, -1, 4, 1.0, True, "1", None])
@pytest.mark.parametrize("who", [0, 1])
def test_aec_refuses_a_bad_action_at_once_naming_the_agent_and_stays_usable(bad, who):
    aec = envs.env("HG", "literal")
    aec.reset(seed=0)
    plain = envs.env("HG", "literal")
    plain.reset(seed=0)
    if who == 1:
        aec.step(1)
    agent = envs.AGENTS[who]
    assert aec.agent_selection == agent
    with pytest.raises(ValueError, match=agent) as caught:
        aec.step(bad)
    other = envs.AGENTS[1 - who]
    assert other not in str(caught.value)
    # nothing was stored: the same agent is asked again, and valid actions go on as in an
    # environment that never saw the bad one
    assert aec.agent_selection == agent
    rest = [1, 2, 0, 3, 1, 1] if who == 0 else [2, 0, 3, 1, 1]
    got = _play(aec, rest)
    want = _play(plain, [1, 2, 0, 3, 1, 1])
    assert got == want and len(got) == 3
    assert np.array_equal(aec.unwrapped.state(), plain.unwrapped.state())


def test_aec_numpy_actions_still_work():
    aec = envs.env("TTG", "identified")
    aec.reset(seed=1)
    aec.step(np.int64(1))
    aec.step(np.int32(2))
    assert aec.agent_selection == envs.AGENTS[0]


@pytest.mark.parametrize(
    ("kwargs", "kind", "name"),
    [
        ({"domain": 3}, TypeError, "domain"),
        ({"domain": None}, TypeError, "domain"),
        ({"domain": "XX"}, ValueError, "domain"),
        ({"reading": 5}, TypeError, "reading"),
        ({"reading": "nope"}, ValueError, "reading"),
        ({"params": "x"}, TypeError, "params"),
        ({"params": {"perception_distance": 2}}, TypeError, "params"),
        ({"dynamics": "x"}, TypeError, "dynamics"),
        ({"observe_other": "no"}, TypeError, "observe_other"),
        ({"observe_other": None}, TypeError, "observe_other"),
        ({"perception_distance": "2"}, TypeError, "perception_distance"),
        ({"perception_distance": True}, TypeError, "perception_distance"),
        ({"perception_distance": -1}, ValueError, "perception_distance"),
        ({"perception_distance": -0.5}, ValueError, "perception_distance"),
        ({"perception_distance": math.nan}, ValueError, "perception_distance"),
        ({"perception_distance": math.inf}, ValueError, "perception_distance"),
        ({"perception_distance": -math.inf}, ValueError, "perception_distance"),
        ({"params": Parameters().replace(perception_distance=math.inf)}, ValueError, "perception"),
        ({"render_mode": 3}, ValueError, "render_mode"),
    ],
)
def test_bad_constructor_arguments_name_the_argument(kwargs, kind, name):
    args = {"domain": "HG", "reading": "literal", **kwargs}
    for make in (envs.parallel_env, envs.env):
        with pytest.raises(kind, match=name) as caught:
            make(**args)
        assert not isinstance(caught.value, AttributeError)


def test_unknown_names_stay_key_errors_too():
    # the refusal of an unknown name is a ValueError, and still the KeyError it was
    with pytest.raises(KeyError, match="domain"):
        envs.parallel_env("XX")
    with pytest.raises(ValueError, match="env_id"):
        envs.make("HG-v1")
    with pytest.raises(TypeError, match="env_id"):
        envs.make(3)


def test_good_arguments_still_accepted():
    par = envs.parallel_env(
        "HG", "literal", observe_other=np.bool_(True), perception_distance=np.float64(1.5)
    )
    assert par.perception_distance == 1.5 and par.observe_other
    assert envs.parallel_env("HG", perception_distance=0).perception_distance == 0.0
