"""The two readings of the open semantics that travel through the whole reproduction.

* **literal**: only what the paper states, each open point at its most natural value;
* **identified**: the reading that best fits the paper's IL and JSAL rows in the
  identification study (:mod:`coordlearn.identify`, results in ``data/identification/``),
  with every departure from the literal reading named (:attr:`Reading.departures`).

IDL's and CL's rows are never used to choose anything here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from coordlearn.env.domains import Domain, load_domain
from coordlearn.env.dynamics import DynamicsConfig

#: How each open point is worded when a reading departs from the literal value.
_WORDING = {
    "step_cap": "episodes are cut after T = {} steps",
    "move_cost": "a learning-only cost of {} per move (the returns reported are the paper's rewards only)",
    "initial_q": "every Q value starts at {:+g} (the paper does not say; 0 is the natural value)",
    "swap_is_collision": "robots swapping cells in one step {}",
    "arrived_leaves": "an arrived robot {}",
    "collision_ends_episode": "a collision {}",
    "collision_update": "the colliding step learns from {}",
    "tie_break": "greedy ties go to the {} action",
    "action_order": "the actions are ordered {}",
    "jsal_exploration": "JSAL explores {}",
    "jsal_arrived": "JSAL's arrived robot's part of the joint action is {}",
    "step_metric": "Step is {}",
    "baseline_trace": "IL and JSAL learn with Q(lambda) {}",
}
_VALUES = {
    ("swap_is_collision", True): "collide", ("swap_is_collision", False): "do not collide",
    ("arrived_leaves", True): "leaves the grid", ("arrived_leaves", False): "stays on its goal as an obstacle",
    ("collision_ends_episode", True): "ends the episode",
    ("collision_ends_episode", False): "sends both robots back to their starts and the episode goes on",
    ("collision_update", "terminal"): "its reward alone (a terminal step)",
    ("collision_update", "bootstrap_start"): "the value of the start cells",
    ("collision_update", "bootstrap_next"): "the value of the cell moved into",
    ("collision_update", "none"): "nothing (no update)",
    ("tie_break", "first"): "first", ("tie_break", "random"): "a random tied",
    ("jsal_exploration", "per_robot"): "per robot (each part of the joint action is random with probability epsilon)",
    ("jsal_exploration", "joint"): "on the joint action",
    ("jsal_arrived", "free"): "ignored", ("jsal_arrived", "fixed"): "held at the first action",
    ("step_metric", "mean"): "the mean of the two robots' arrival steps",
    ("step_metric", "max"): "the time until both robots arrived",
    ("baseline_trace", True): "(Watkins, replacing traces)", ("baseline_trace", False): "off",
}


@dataclass(frozen=True)
class Reading:
    """A named configuration of the open points.

    Attributes:
        name: ``literal`` or ``identified`` (or a candidate's name in the study).
        dynamics: the environment and baseline semantics.
        robot_cells: per domain, other (row, col) start cells for robots 1 and 2 than the map
            file's (only for maps whose robot cells are a reconstruction).
    """

    name: str
    dynamics: DynamicsConfig
    robot_cells: dict[str, tuple[tuple[int, int], tuple[int, int]]] = field(default_factory=dict)

    def domain(self, name: str) -> Domain:
        """The domain as this reading uses it (robot cells replaced where the reading says)."""
        domain = load_domain(name)
        cells = self.robot_cells.get(domain.name)
        if cells is None:
            return domain
        return domain.with_starts((domain.cell(*cells[0]), domain.cell(*cells[1])))

    @property
    def departures(self) -> tuple[str, ...]:
        """Each way in which this reading departs from the literal one, in words."""
        out = []
        for name, (_, value) in LITERAL_DYNAMICS.differences(self.dynamics).items():
            out.append(_WORDING[name].format(_VALUES.get((name, value), value)))
        for dom, (r1, r2) in sorted(self.robot_cells.items()):
            out.append(f"{dom}: the robots start at {r1} and {r2} (row, col) instead of the map file's cells")
        return tuple(out)


LITERAL_DYNAMICS = DynamicsConfig(
    step_cap=1000,
    move_cost=0.0,
    initial_q=0.0,
    swap_is_collision=True,
    arrived_leaves=True,
    collision_ends_episode=True,
    collision_update="terminal",
    tie_break="random",
    action_order="NESW",
    jsal_exploration="joint",
    jsal_arrived="free",
    step_metric="max",
    baseline_trace=False,
)
LITERAL = Reading("literal", LITERAL_DYNAMICS)

# Chosen by the identification study (`coordlearn identify`): the best-scoring reading of
# data/identification/readings.csv and, for the maps with reconstructed robot cells, the
# best pair of data/identification/cells.csv.  tests/test_readings.py checks the agreement.
IDENTIFIED = Reading(
    "identified",
    LITERAL_DYNAMICS.replace(
        initial_q=5.0,
        swap_is_collision=False,
        collision_update="bootstrap_start",
        jsal_exploration="per_robot",
        step_metric="mean",
    ),
    robot_cells={
        "PTG": ((6, 1), (7, 5)),
        "CIT": ((10, 10), (11, 0)),
        "SUNY": ((1, 2), (7, 2)),
    },
)

READINGS: dict[str, Reading] = {"literal": LITERAL, "identified": IDENTIFIED}


def get_reading(name: str) -> Reading:
    """``literal`` or ``identified``."""
    try:
        return READINGS[name.strip().lower()]
    except KeyError:
        raise KeyError(f"unknown reading {name!r}; choose from {', '.join(READINGS)}") from None
