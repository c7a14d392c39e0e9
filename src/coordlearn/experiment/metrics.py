"""The measures of Tables II and III, per run and over runs.

Per run, over the last ``averaged_episodes`` episodes (N_avg = 2,000):

* **Reward**: the mean per-robot undiscounted return (the mean of the two robots' returns);
* **Collision**: the fraction of episodes with a collision (the paper's "Collision(%)" column
  holds fractions);
* **Step**: over the episodes in which both robots reached their goals without a collision,
  the time until both arrived (``max``) or the mean of the two arrival steps (``mean``).

Over runs: the mean and the half-width of the 95% interval of the mean,
t(0.975, n - 1) * s / sqrt(n), from the runs' values (:func:`summarise_frame`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from coordlearn.env.dynamics import EpisodeLog


@dataclass(frozen=True)
class RunMetrics:
    reward: float
    collision_fraction: float
    steps: float
    arrived_fraction: float


def run_metrics(log: EpisodeLog, window: int, step_metric: str = "max") -> RunMetrics:
    """The three table measures of one run over its last ``window`` episodes."""
    last = slice(log.returns.shape[0] - window, None)
    returns = log.returns[last]
    collided = log.collided[last]
    arrival = log.arrival_step[last]
    both = (arrival >= 0).all(axis=1) & ~collided
    if both.any():
        per_episode = (
            arrival[both].max(axis=1) if step_metric == "max" else arrival[both].mean(axis=1)
        )
        steps = float(per_episode.mean())
    else:
        steps = math.nan
    return RunMetrics(float(returns.mean()), float(collided.mean()), steps, float(both.mean()))


def mean_ci95(values: np.ndarray) -> tuple[float, float]:
    """Mean and 95% half-width (t distribution) of the finite values; NaN where undefined."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan
    if v.size == 1:
        return float(v[0]), math.nan
    half = stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size)
    return float(v.mean()), float(half)


def learning_curve(log: EpisodeLog, bin_size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per bin of ``bin_size`` episodes: the last episode's number (1-based), the mean
    per-robot return and the collision fraction."""
    e = log.returns.shape[0]
    nb = e // bin_size
    reward = log.returns[: nb * bin_size].mean(axis=1).reshape(nb, bin_size).mean(axis=1)
    coll = log.collided[: nb * bin_size].reshape(nb, bin_size).mean(axis=1)
    return (np.arange(1, nb + 1) * bin_size), reward, coll


#: The table measures with an interval, each with the name of its half-width column.
_INTERVALS = (
    ("reward", "reward_ci95"),
    ("collision_fraction", "collision_ci95"),
    ("steps", "steps_ci95"),
)


def summarise_frame(runs: pd.DataFrame, steps: str = "steps") -> pd.DataFrame:
    """One row per (domain, approach) of a table of per-run values: the columns of Tables II
    and III, each measure as the mean over runs with its 95% half-width (:func:`mean_ci95`).

    ``runs`` has the columns ``domain``, ``approach``, ``reward``, ``collision_fraction`` and
    the column named by ``steps`` (each run's Step); where it also has ``states`` and
    ``q_values`` (the runs of ``coordlearn reproduce``, not those of the identification
    study), the rows carry their means and ``actions`` = Q values / states, in the order of
    ``SUMMARY_COLUMNS``.  Rows come in the order in which the cells first appear in ``runs``,
    and each mean is taken over the runs in their order in ``runs``.
    """
    counts = {"states", "q_values"} <= set(runs.columns)
    rows = []
    for (d, a), g in runs.groupby(["domain", "approach"], sort=False):
        row: dict[str, object] = {"domain": d, "approach": a}
        if counts:
            states = float(np.mean(g["states"].to_numpy()))
            q_values = float(np.mean(g["q_values"].to_numpy()))
            row.update(states=states, actions=q_values / states, q_values=q_values)
        for measure, ci in _INTERVALS:
            column = steps if measure == "steps" else measure
            row[measure], row[ci] = mean_ci95(g[column].to_numpy())
        rows.append(row)
    columns = [
        "domain",
        "approach",
        *(("states", "actions", "q_values") if counts else ()),
        *(c for pair in _INTERVALS for c in pair),
    ]
    return pd.DataFrame(rows, columns=columns)
