"""The measures of Tables II and III, per run and over runs.

Per run, over the last ``averaged_episodes`` episodes (N_avg = 2,000):

* **Reward**: the mean per-robot undiscounted return (the mean of the two robots' returns);
* **Collision**: the fraction of episodes with a collision (the paper's "Collision(%)" column
  holds fractions);
* **Step**: over the episodes in which both robots reached their goals without a collision,
  the time until both arrived (``max``) or the mean of the two arrival steps (``mean``).

Over runs: the mean and the half-width of the 95% interval of the mean,
t(0.975, n - 1) * s / sqrt(n), from the runs' values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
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
        per_episode = arrival[both].max(axis=1) if step_metric == "max" else arrival[both].mean(axis=1)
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
