"""Open points declared once, on their fields: departures, the book's table, readings read
back from a row and grids of readings all come from the declarations."""

from __future__ import annotations

import dataclasses
import math
import re

import pytest

from coordlearn.env.config import DynamicsConfig
from coordlearn.experiment.readings import (
    FIRST_IDENTIFIED,
    FIXED_DECISIONS,
    IDENTIFIED,
    LITERAL,
    grid,
    open_points_table,
    reading_from_row,
    resolve,
)
from coordlearn.learners import Approach, register, unregister
from coordlearn.learners.cl import CLOptions
from coordlearn.learners.idl import IDLOptions
from coordlearn.open_points import check_closed, code, coerce, open_point, open_points


@pytest.mark.parametrize("config", [DynamicsConfig, IDLOptions, CLOptions])
def test_every_field_is_a_declared_open_point(config):
    names = [op.name for op, _ in open_points(config)]
    assert names == [f.name for f in dataclasses.fields(config)]
    for op, default in open_points(config):
        assert default in op.values, op.name  # the literal value is a defensible one
        assert op.evidence.startswith("["), op.name
        assert "{" in op.wording, op.name


@pytest.mark.parametrize("config", [DynamicsConfig, IDLOptions, CLOptions])
def test_every_open_point_is_in_its_class_docstring(config):
    # the docstring's "Attributes:" list is what help() and the API pages show a user
    listed = re.findall(r"^ {8}(\w+):", config.__doc__, re.MULTILINE)
    assert listed == [op.name for op, _ in open_points(config)]


def test_departures_are_generated_from_the_declarations():
    assert LITERAL.departures == ()
    assert FIRST_IDENTIFIED.departures[:5] == (
        "every Q value starts at +5 (the paper does not say; 0 is the natural value)",
        "robots swapping cells in one step do not collide",
        "the colliding step learns from the value of the start cells",
        "JSAL explores per robot (each part of the joint action is random with probability "
        "epsilon)",
        "Step is the mean of the two robots' arrival steps",
    )
    changed = LITERAL.replace(step_cap=250, **{"idl.decay": "gamma_times_lambda"})
    assert changed.departures == (
        "episodes are cut after T = 250 steps",
        "IDL's traces decay by gamma * lambda",
    )


def test_names_plain_or_grouped_and_clear_errors():
    assert resolve("step_cap") is not None and resolve("environment.step_cap").name == "step_cap"
    assert resolve("cl.centre_rule").group == "cl"
    with pytest.raises(KeyError, match="unknown open point 'T'; choose from environment.step_cap"):
        resolve("T")
    with pytest.raises(KeyError, match="unknown open point 'idl.step_cap'"):
        resolve("idl.step_cap")
    with pytest.raises(ValueError, match="step_cap must be a whole number"):
        LITERAL.replace(step_cap="2.5")
    with pytest.raises(ValueError, match="swap_is_collision must be True or False"):
        LITERAL.replace(swap_is_collision="yes")
    assert coerce(DynamicsConfig, "initial_q", "5") == 5.0


def test_a_reading_survives_a_csv_row():
    for reading in (
        LITERAL,
        IDENTIFIED,
        IDENTIFIED.replace(name="other", tie_break="first", **{"cl.scan_check": False}),
    ):
        row = {k: str(v) for k, v in reading.fields().items()}  # as read from a CSV file
        row["candidate"] = reading.name
        assert reading_from_row(row) == reading
    # plain column names, extra columns and missing open points
    back = reading_from_row({"step_cap": "500", "score": "1.5", "robot_cells": math.nan}, "x")
    assert back == LITERAL.replace(name="x", step_cap=500)


def test_options_reach_the_learners():
    reading = IDENTIFIED.replace(**{"idl.vision_metric": "path", "cl.centre_rule": "cover"})
    assert reading.approach("IDL").options.vision_metric == "path"
    assert reading.approach("CL2").options.centre_rule == "cover"
    assert IDENTIFIED.approach("IDL").options == IDLOptions()


def test_grid_crosses_the_factors():
    readings = grid(
        IDENTIFIED,
        {"step_cap": [250, 500, 1000], "idl.decay": ["gamma_pow_lambda", "gamma_times_lambda"]},
    )
    assert len(readings) == 6 and len(set(r.name for r in readings)) == 6
    assert {(r.dynamics.step_cap, r.options("idl").decay) for r in readings} == {
        (t, d) for t in (250, 500, 1000) for d in ("gamma_pow_lambda", "gamma_times_lambda")
    }
    assert all(r.robot_cells == IDENTIFIED.robot_cells for r in readings)


def test_the_book_table_lists_every_point_and_decision():
    table = open_points_table([LITERAL, FIRST_IDENTIFIED, IDENTIFIED])
    n_points = sum(1 for _ in LITERAL.settings())
    assert len(table) == n_points + len(FIXED_DECISIONS)
    row = table.set_index("parameter").loc["DynamicsConfig.initial_q"]
    assert (row["literal"], row["first-identified"], row["identified"], row["section"]) == (
        "0.0",
        "5.0",
        "4.0",
        "5",
    )
    assert table.set_index("parameter").loc["DynamicsConfig.move_cost", "invented"]
    assert list(dict.fromkeys(table["group"])) == [
        "environment",
        "baselines",
        "metric",
        "idl",
        "cl",
    ]


@dataclasses.dataclass(frozen=True)
class DoorOptions:
    patience: int = open_point(
        3,
        group="door",
        section="-",
        point="how long a robot waits",
        wording="a robot waits {} steps",
        values=(1, 3, 5),
        evidence="[choice] invented for this test",
        invented=True,
    )


class Door(Approach):
    name = "DOOR"

    def __init__(self, options: DoorOptions) -> None:
        self.options = options

    def _run(self, ctx):  # pragma: no cover - never run here
        raise NotImplementedError


def test_one_field_adds_an_open_point_of_a_new_approach():
    register("door", Door, options="door", default_options=DoorOptions())
    try:
        assert "door.patience" in LITERAL.fields()
        reading = LITERAL.replace(patience=5)
        assert reading.departures == ("a robot waits 5 steps (an invented rule)",)
        assert reading.approach("DOOR").options.patience == 5
        assert open_points_table([LITERAL, reading]).iloc[-1]["group"] == "door"
    finally:
        unregister("DOOR")
    assert "door.patience" not in LITERAL.fields()


CLOSED = {
    DynamicsConfig: (
        "collision_update",
        "tie_break",
        "jsal_exploration",
        "jsal_arrived",
        "step_metric",
    ),
    IDLOptions: (
        "decay",
        "normalise",
        "vision_metric",
        "qc_init",
        "trajectory_reset",
        "conflict_cell",
    ),
    CLOptions: ("centre_rule", "seen_outside", "joint_exploration"),
}


@pytest.mark.parametrize("config", list(CLOSED))
def test_closed_points_refuse_other_values_from_their_declaration(config):
    closed = tuple(op.name for op, _ in open_points(config) if op.closed)
    assert closed == CLOSED[config]
    for op, _ in open_points(config):
        if not op.closed:
            continue
        for value in op.values:  # every declared value is accepted
            config(**{op.name: value})
        allowed = ", ".join(op.values)
        with pytest.raises(ValueError, match=f"^{op.name} must be one of {allowed}, got 'bogus'$"):
            config(**{op.name: "bogus"})


def test_a_closed_point_declared_on_a_new_class_is_checked_and_coded():
    @dataclasses.dataclass(frozen=True)
    class Options:
        rule: str = open_point(
            "a",
            group="x",
            point="p",
            wording="rule {}",
            values=("a", "b", "c"),
            evidence="[choice]",
            section="2",
            closed=True,
        )
        width: int = open_point(
            1, group="x", point="w", wording="w {}", values=(1, 2), evidence="[choice]", section="2"
        )

        def __post_init__(self) -> None:
            check_closed(self)

    assert [code(Options(rule=r), "rule") for r in "abc"] == [0, 1, 2]
    with pytest.raises(ValueError, match="rule must be one of a, b, c, got 'd'"):
        Options(rule="d")
    assert Options(width=7).width == 7  # an open (not closed) point takes other values
    with pytest.raises(ValueError, match="width is not a closed open point"):
        code(Options(), "width")
    with pytest.raises(ValueError, match="Options has no open point 'nope'"):
        code(Options(), "nope")


def test_the_loops_codes_are_the_declared_order():
    from coordlearn.env import config
    from coordlearn.learners import cl_regions, idl, rules

    d = DynamicsConfig
    assert [code(d(collision_update=v), "collision_update") for v in config.COLLISION_UPDATES] == [
        0,
        1,
        2,
        3,
    ]
    assert (rules.UPDATE_TERMINAL, rules.UPDATE_START, rules.UPDATE_NEXT) == (0, 1, 2)
    assert code(IDLOptions(qc_init="copy"), "qc_init") == idl.QC_COPY
    assert code(IDLOptions(qc_init="zero"), "qc_init") == idl.QC_ZERO
    assert code(CLOptions(centre_rule="mass"), "centre_rule") == cl_regions.RULE_MASS
    assert code(CLOptions(centre_rule="share_max"), "centre_rule") == cl_regions.RULE_SHARE_MAX
