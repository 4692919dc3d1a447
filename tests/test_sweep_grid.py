"""The grid of a sweep: axes from KEY=V1,V2,... and ranges, and the points they span."""

from __future__ import annotations

import math

import pytest

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.scenarios.library import load_scenario
from unified_ic.sweep.grid import MAX_POINTS, GridAxis, grid_points, parse_axis


def test_values_and_ranges_parse_to_the_numbers_they_name():
    assert parse_axis("controller.n=0,0.5,1").values == (0, 0.5, 1)
    stiffness = parse_axis("world.table.stiffness=log:1e3:1e6:4").values
    assert stiffness == pytest.approx((1e3, 1e4, 1e5, 1e6), rel=1e-12)
    assert stiffness[0] == 1e3 and stiffness[-1] == 1e6  # both ends exactly
    assert parse_axis("controller.delta=lin:0.01:0.02:3").values == pytest.approx(
        (0.01, 0.015, 0.02), abs=1e-15
    )
    # a range and single values together, and a bare word
    assert parse_axis("controller.n=0.1,lin:0.5:0.9:2").values == pytest.approx((0.1, 0.5, 0.9))
    assert parse_axis("controller.kind=impedance,hybrid").values == ("impedance", "hybrid")
    assert parse_axis("controller.n=lin:0.3:0.3:1").values == (0.3,)


def test_the_points_are_the_product_first_axis_slowest_and_load_as_scenarios():
    axes = [parse_axis("controller.n=0.2,0.9"), parse_axis("world.table.stiffness=1e3,2e3,4e3")]
    points = grid_points(axes)
    assert len(points) == 6
    assert points[0] == ["controller.n=0.2", "world.table.stiffness=1000.0"]
    assert points[2] == ["controller.n=0.2", "world.table.stiffness=4000.0"]
    assert points[3][0] == "controller.n=0.9"
    specs = [load_scenario("table_press", point) for point in points]
    assert [(s.controller.n, s.table_stiffness) for s in specs[:4]] == [
        (0.2, 1e3), (0.2, 2e3), (0.2, 4e3), (0.9, 1e3),
    ]  # fmt: skip
    # a grid value that the scenario's own validation refuses is refused when loaded
    with pytest.raises(InvalidParameterError, match=r"controller\.n"):
        load_scenario("table_press", grid_points([parse_axis("controller.n=1.5")])[0])


@pytest.mark.parametrize(
    ("item", "error", "message"),
    [
        ("controller.n", InvalidParameterError, "KEY=V1,V2"),
        ("=1,2", InvalidParameterError, "KEY=V1,V2"),
        ("controller.n=", InvalidParameterError, "non-empty value"),
        ("controller.n=0.1,,0.2", InvalidParameterError, "non-empty value"),
        ("controller.n=0.5,0.5", InvalidParameterError, "each value once"),
        ("world.table.stiffness=log:0:1e6:5", InvalidParameterError, "positive numbers"),
        ("world.table.stiffness=log:1e3:1e6", InvalidParameterError, "START:STOP:COUNT"),
        ("world.table.stiffness=lin:a:1e6:5", InvalidParameterError, "START:STOP:COUNT"),
        ("world.table.stiffness=lin:1:2:0", InvalidParameterError, "COUNT >= 1"),
        ("world.table.stiffness=lin:1:2:1", InvalidParameterError, "COUNT >= 2"),
        ("world.table.stifness=1e3", UnknownNameError, "stifness"),
        ("world.table=1e3", InvalidParameterError, "it is a table"),
    ],
)
def test_a_malformed_axis_is_refused_naming_it(item, error, message):
    with pytest.raises(error, match=message):
        parse_axis(item)


def test_a_grid_needs_an_axis_distinct_keys_and_a_bounded_size():
    with pytest.raises(InvalidParameterError, match="at least one --grid"):
        grid_points([])
    axis = parse_axis("controller.n=0.2,0.5")
    with pytest.raises(InvalidParameterError, match="one axis only"):
        grid_points([axis, axis])
    big = GridAxis(
        "world.table.stiffness", tuple(float(i) for i in range(math.isqrt(MAX_POINTS) + 1))
    )
    other = GridAxis(
        "controller.n", tuple(i / big.values.__len__() for i in range(len(big.values)))
    )
    with pytest.raises(InvalidParameterError, match=f"at most {MAX_POINTS}"):
        grid_points([big, other])


def test_a_range_s_count_is_checked_before_its_values_are_made(monkeypatch):
    """``lin:0:1:100000000`` used to build its 1e8 values (a MemoryError) before the limit on
    the points was checked: the count alone is refused, whatever it is."""
    from unified_ic.sweep import grid

    made: list[int] = []
    real_exp = grid.math.exp

    def counting_exp(x: float) -> float:
        made.append(1)
        return real_exp(x)

    monkeypatch.setattr(grid.math, "exp", counting_exp)
    for item in ("controller.n=lin:0:1:100000000", "world.table.stiffness=log:1:2:10000000000"):
        with pytest.raises(InvalidParameterError, match=f"a COUNT of at most {MAX_POINTS}"):
            parse_axis(item)
    assert made == []  # no value of the refused log range was made
    monkeypatch.setattr(grid, "MAX_POINTS", 5)  # the limit applies to one axis already
    with pytest.raises(InvalidParameterError, match="a COUNT of at most 5"):
        parse_axis("controller.n=lin:0:1:6")
    assert len(parse_axis("controller.n=lin:0:1:5").values) == 5


def test_the_huge_range_is_one_line_and_exit_2_on_the_command_line(tmp_path, capsys):
    from unified_ic.cli import main

    out = tmp_path / "out"
    grid = ["--grid", "controller.n=lin:0:1:100000000"]
    assert main(["sweep", "table_press", *grid, "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "lin:0:1:100000000" in error and "at most" in error
    assert not out.exists()


DROPOUT = '[{kind = "dropout", start = 1.0, duration = 0.1}]'
PATCH = '[{name = "pad", center = [0.0, 0.0], size = [0.1, 0.1], stiffness = 2000.0}]'


def test_keys_holding_lists_of_tables_take_arrays_of_inline_tables_as_axis_values():
    """``sensor.faults`` and ``world.table.patches`` hold lists of tables: an axis value is
    a TOML array of inline tables (or ``[]``), and each point's scenario gets that list."""
    faults = parse_axis(f"sensor.faults=[],{DROPOUT}")
    assert faults.values == ([], [{"kind": "dropout", "start": 1.0, "duration": 0.1}])
    patches = parse_axis(f"world.table.patches={PATCH},[]")
    specs = [load_scenario("soft_pad", point) for point in grid_points([faults, patches])]
    assert [(len(s.sensor_faults), len(s.patches)) for s in specs] == [(0, 1), (0, 0), (1, 1),
                                                                         (1, 0)]  # fmt: skip
    fault, patch = specs[2].sensor_faults[0], specs[2].patches[0]
    assert (fault.kind, fault.start, fault.duration) == ("dropout", 1.0, 0.1)
    assert (patch.name, patch.size, patch.stiffness) == ("pad", (0.1, 0.1), 2000.0)
    with pytest.raises(InvalidParameterError, match="each value once"):
        parse_axis(f"sensor.faults={DROPOUT},{DROPOUT}")


def test_a_list_of_tables_axis_is_checked_and_recorded_as_toml():
    """A fault the scenario refuses is bad input before any run; a results.csv cell shows
    the list as the TOML it was given as, which reads back to the same value."""
    from unified_ic.scenarios.schema import parse_value
    from unified_ic.sweep import plan_sweep
    from unified_ic.sweep.point import PointOutcome

    gremlin = DROPOUT.replace("dropout", "gremlin")
    with pytest.raises(UnknownNameError, match=r"sensor\.faults\[0\]\.kind 'gremlin'"):
        plan_sweep("table_press", [f"sensor.faults={gremlin}"])
    plan = plan_sweep("table_press", [f"sensor.faults=[],{DROPOUT}"])
    cell = plan.row(PointOutcome(1))["sensor.faults"]
    assert isinstance(cell, str) and parse_value(cell) == parse_value(DROPOUT)
    assert plan.row(PointOutcome(0))["sensor.faults"] == "[]"


@pytest.mark.parametrize(
    "value", ["true", "nan", "hybrid", 'a "quoted" \\ word', 1e300, [1, {"a b": [True]}], {}]
)
def test_an_axis_value_is_written_as_toml_that_reads_back_to_it(value):
    from unified_ic.scenarios.schema import parse_value
    from unified_ic.sweep.grid import toml_text

    assert parse_value(toml_text(value)) == value
