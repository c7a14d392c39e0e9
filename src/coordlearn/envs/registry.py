"""Discovering the environments: one id per domain of the paper (Fig. 2 and Fig. 4).

PettingZoo has no registry of its own (Gymnasium's ``gymnasium.make`` is for single-agent
environments), so the ids live here, in Gymnasium's ``namespace/Name-vN`` form::

    >>> from coordlearn import envs
    >>> envs.ENV_IDS[:3]
    ('coordlearn/HG-v0', 'coordlearn/TTG-v0', 'coordlearn/TR-v0')
    >>> par = envs.make("coordlearn/HG-v0", reading="identified")
    >>> aec = envs.make("coordlearn/HG-v0", api="aec")
"""

from __future__ import annotations

from typing import Any

from pettingzoo import AECEnv, ParallelEnv

from coordlearn.env.domains import DOMAIN_NAMES
from coordlearn.envs.pettingzoo import EnvArgumentError, TwoRobotGridEnv, env, parallel_env

NAMESPACE = "coordlearn"
VERSION = 0
#: Every environment id, in the order of Tables II and III (HG first, CMU last).
ENV_IDS: tuple[str, ...] = tuple(f"{NAMESPACE}/{name}-v{VERSION}" for name in DOMAIN_NAMES)
_BY_KEY = {env_id.lower(): name for env_id, name in zip(ENV_IDS, DOMAIN_NAMES)}
APIS = ("parallel", "aec")


def domain_of(env_id: str) -> str:
    """The domain name of an id (``coordlearn/HG-v0`` -> ``HG``), case-insensitive."""
    if not isinstance(env_id, str):
        raise TypeError(f"env_id must be an id such as {ENV_IDS[0]!r}, got {env_id!r}")
    try:
        return _BY_KEY[env_id.strip().lower()]
    except KeyError:
        raise EnvArgumentError(
            f"env_id: unknown environment id {env_id!r}; the ids are {', '.join(ENV_IDS)}"
        ) from None


def make(
    env_id: str, *, api: str = "parallel", **kwargs: Any
) -> TwoRobotGridEnv | ParallelEnv | AECEnv:
    """The environment of ``env_id``: the ``ParallelEnv`` (``api="parallel"``) or its AEC
    form (``api="aec"``); keywords as :class:`~coordlearn.envs.TwoRobotGridEnv`
    (``reading``, ``observe_other``, ``render_mode``, ...); with ``robots=n`` the map with n
    robots (:class:`~coordlearn.envs.teams.TeamGridEnv`, beyond the paper)."""
    if api not in APIS:
        raise ValueError(f"api must be one of {', '.join(APIS)}, got {api!r}")
    name = domain_of(env_id)
    robots = kwargs.pop("robots", None)
    if robots is not None:  # n robots, beyond the paper (coordlearn.envs.teams)
        from coordlearn.envs.teams import team_env, team_parallel_env

        maker = team_parallel_env if api == "parallel" else team_env
        return maker(name, robots, **kwargs)
    return parallel_env(name, **kwargs) if api == "parallel" else env(name, **kwargs)


__all__ = ["APIS", "ENV_IDS", "NAMESPACE", "domain_of", "make"]
