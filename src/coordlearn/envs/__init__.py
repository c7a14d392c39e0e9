"""The nine domains as PettingZoo multi-agent environments (optional: the ``envs`` extra).

Install with ``pip install "coordlearn[envs]"`` (PettingZoo and Gymnasium); the rest of the
package never imports them.  Each domain of Section V (Fig. 2 and Fig. 4) is a two-robot
Dec-MDP (Section III-A) with the rules of Section V-A under one reading of the open points
(:mod:`coordlearn.experiment.readings`)::

    from coordlearn import envs

    par = envs.parallel_env("HG", reading="identified")   # or envs.make("coordlearn/HG-v0")
    obs, infos = par.reset(seed=0)
    while par.agents:
        obs, rewards, terms, truncs, infos = par.step(
            {a: par.action_space(a).sample() for a in par.agents})

:func:`parallel_env` gives the ``ParallelEnv``, :func:`env` the AEC form, :func:`make` either
by id from :data:`ENV_IDS`.  Beyond the paper, :func:`team_parallel_env` and :func:`team_env`
(or ``make(..., robots=3)``) give a map with n robots (:mod:`coordlearn.envs.teams`).
:mod:`coordlearn.envs.pettingzoo` documents the spaces, the rewards and the episode ends.
"""

from __future__ import annotations

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as exc:  # pragma: no cover - depends on what is installed
    raise ImportError(
        "coordlearn.envs needs PettingZoo and Gymnasium: pip install 'coordlearn[envs]'"
    ) from exc

from coordlearn.envs.pettingzoo import AGENTS, RENDER_MODES, TwoRobotGridEnv, env, parallel_env
from coordlearn.envs.registry import ENV_IDS, domain_of, make
from coordlearn.envs.teams import TeamGridEnv, team_env, team_parallel_env

__all__ = [
    "AGENTS",
    "ENV_IDS",
    "RENDER_MODES",
    "TeamGridEnv",
    "TwoRobotGridEnv",
    "domain_of",
    "env",
    "make",
    "parallel_env",
    "team_env",
    "team_parallel_env",
]
