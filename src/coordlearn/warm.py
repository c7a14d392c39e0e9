"""Fill Numba's on-disk cache, so that a chapter runs in seconds on its first run.

The compiled loops are cached on disk (``cache=True``, in the folder that
:func:`coordlearn._configure_numba_cache` keys on the package's sources), but only once
they have been compiled: without this, the first chapter run after an installation spends
most of its time compiling.  ``python -m coordlearn.warm`` runs every approach of the
paper once on HG for a few episodes under both readings, through the protocol that the
book calls (:func:`coordlearn.experiment.protocol.run_experiment`), and steps the
PettingZoo environment once when PettingZoo is installed.  The numbers it produces are
thrown away; what it leaves is the cache.
"""

from __future__ import annotations

import sys
import time

from coordlearn.experiment.protocol import run_experiment
from coordlearn.experiment.readings import READINGS
from coordlearn.learners import approach_names
from coordlearn.params import Parameters

EPISODES = 20  # a loop is compiled whole, so a few episodes compile every branch


def warm(domain: str = "HG", episodes: int = EPISODES) -> list[str]:
    """Run each of the paper's approaches for 2 runs of ``episodes`` episodes on ``domain``
    under each reading; returns what was run, as ``reading approach`` lines."""
    params = Parameters(averaged_episodes=episodes // 2)
    approaches = list(approach_names(paper_only=True))
    done: list[str] = []
    for name, reading in READINGS.items():
        run_experiment(
            domain,
            approaches,
            runs=2,
            episodes=episodes,
            reading=reading,
            params=params,
            curve_bin=1,
        )
        done.extend(f"{name} {a}" for a in approaches)
    done.extend(_warm_extras(domain, params, episodes))
    done.extend(_warm_envs(domain))
    return done


def _warm_extras(domain: str, params: Parameters, episodes: int) -> list[str]:
    # the approaches beyond the paper (chapter 11): one reading compiles them for any
    # reading and any number of robots (the loops' argument types are the same)
    extras = [a for a in approach_names(extra=True) if a not in approach_names()]
    run_experiment(domain, extras, runs=2, episodes=episodes, params=params, curve_bin=1)
    return [f"extra {a}" for a in extras]


def _warm_envs(domain: str) -> list[str]:
    try:
        from coordlearn import envs
    except ImportError:  # the optional PettingZoo extra is not installed
        return []
    env = envs.parallel_env(domain)
    env.reset(seed=0)
    env.step({a: 0 for a in env.agents})
    team = envs.team_parallel_env(domain, 3)
    team.reset(seed=0)
    team.step({a: 0 for a in team.agents})
    return [f"environment {domain}", f"environment {domain}, 3 robots"]


def main() -> int:
    start = time.perf_counter()
    done = warm()
    seconds = time.perf_counter() - start
    print(f"coordlearn.warm: compiled {len(done)} runs into Numba's cache in {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
