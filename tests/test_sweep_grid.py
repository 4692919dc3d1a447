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
