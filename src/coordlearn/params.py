"""Table I of the paper: every learning and protocol parameter in one dataclass."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any


@dataclass(frozen=True)
class Parameters:
    """The parameters of Table I ("Parameters setting"), with the paper's values as defaults.

    The rewards are those of Section V-A: +20 for reaching the goal, -1 for hitting a wall and
    -10 for colliding with the other robot.  ``perception_distance`` is IDL's R; the two
    ``scanning_distance`` values are CL_1's R_1 and CL_2's R_2.
    """

    alpha: float = 0.05
    gamma: float = 0.95
    trace_decay: float = 0.8  # lambda
    epsilon: float = 0.1
    delta: float = 0.95
    goal_reward: float = 20.0
    wall_reward: float = -1.0
    collision_reward: float = -10.0
    episodes: int = 10_000
    averaged_episodes: int = 2_000
    offline_episodes: int = 1_000
    perception_distance: float = 2.0
    scanning_distance_cl1: int = 2
    scanning_distance_cl2: int = 4
    runs: int = 25

    def __post_init__(self) -> None:
        checks = [
            (0.0 < self.alpha <= 1.0, f"alpha must lie in (0, 1], got {self.alpha}"),
            (0.0 <= self.gamma < 1.0, f"gamma must lie in [0, 1), got {self.gamma}"),
            (0.0 <= self.trace_decay <= 1.0, f"lambda must lie in [0, 1], got {self.trace_decay}"),
            (0.0 <= self.epsilon <= 1.0, f"epsilon must lie in [0, 1], got {self.epsilon}"),
            (0.0 < self.delta <= 1.0, f"delta must lie in (0, 1], got {self.delta}"),
            (
                self.runs >= 2,
                f"runs must be at least 2 (for a confidence interval), got {self.runs}",
            ),
            (
                self.averaged_episodes >= 1,
                f"the averaging window must be at least 1, got {self.averaged_episodes}",
            ),
            (
                self.episodes > self.averaged_episodes,
                f"episodes ({self.episodes}) must be above the averaging window "
                f"({self.averaged_episodes})",
            ),
            (
                self.offline_episodes >= 1,
                f"offline episodes must be at least 1, got {self.offline_episodes}",
            ),
            (
                self.perception_distance >= 0,
                f"the perception distance must be >= 0, got {self.perception_distance}",
            ),
            (
                self.scanning_distance_cl1 >= 0 and self.scanning_distance_cl2 >= 0,
                "scanning distances must be >= 0",
            ),
        ]
        for ok, msg in checks:
            if not ok:
                raise ValueError(msg)

    def replace(self, **changes: Any) -> Parameters:
        """A validated copy with some values changed."""
        return replace(self, **changes)

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


#: Symbol and meaning of each field, as Table I prints them.
TABLE_I: dict[str, tuple[str, str]] = {
    "alpha": ("α", "The learning rate"),
    "gamma": ("γ", "The discount factor"),
    "trace_decay": ("λ", "The trace-decay parameter"),
    "epsilon": ("ε", "The fixed exploration policy ε-greedy"),
    "delta": ("δ", "Threshold to determine the center of coordinated states in CL"),
    "goal_reward": ("r", "The reward of reaching goals"),
    "wall_reward": ("r", "The reward of colliding into a wall"),
    "collision_reward": ("r", "The reward of colliding with each other"),
    "episodes": ("N", "The number of learning episodes"),
    "averaged_episodes": ("N_avg", "The number of learning episodes for average results"),
    "offline_episodes": ("N_off", "The number of off-line learning episodes in CL"),
    "perception_distance": ("R", "The perception distance in approach IDL"),
    "scanning_distance_cl1": ("R_1", "Perception distance in approach CL_1"),
    "scanning_distance_cl2": ("R_2", "Perception distance in approach CL_2"),
    "runs": ("Run", "The number of Monte Carlo runs"),
}


def table_i(params: Parameters | None = None) -> list[dict[str, object]]:
    """Table I as rows (symbol, value, meaning), rendered from a :class:`Parameters`."""
    params = params or Parameters()
    rows = []
    for f in fields(params):
        symbol, meaning = TABLE_I[f.name]
        value = getattr(params, f.name)
        if f.name == "delta":
            value = f"{value:.0%}"
        elif f.name.endswith("_reward"):
            value = f"{value:+g}"
        elif isinstance(value, int):
            value = f"{value:,}"
        rows.append({"parameter": symbol, "value": value, "meaning": meaning, "field": f.name})
    return rows
