"""The protocol a scenario is measured with: ``metrics.protocol`` and ``--protocol``."""

from __future__ import annotations

import argparse

import pytest

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.protocol import APPROACH_S, HOLD_S
from unified_ic.scenarios.spec import held_contact


def test_the_held_protocol_approaches_the_press_slowly_and_holds_it():
    plain = load_scenario("table_press")
    held = load_scenario("table_press", ["metrics.protocol=held"])
    assert plain.metrics.protocol == "plain" and held.metrics.protocol == "held"
    # table_press: 3.5 cm above the table at 2.5 s, then down to the press (reached at 4 s)
    assert plain.waypoints[3][0] == 2.5 and plain.waypoints[4][1][2] == pytest.approx(-0.09)
    assert held.waypoints == (*plain.waypoints[:4], (2.5 + APPROACH_S, plain.waypoints[4][1]))
    assert held.duration == pytest.approx(2.5 + APPROACH_S + HOLD_S)
    assert held.metrics.contact_window == pytest.approx((2.5 + APPROACH_S + 1.0, held.duration))
    assert held.metrics.free_window == plain.metrics.free_window  # it ends before the approach
    assert held_contact(held) == held  # applying it again changes nothing


def test_the_protocol_is_the_same_by_key_and_by_function():
    """``--set metrics.protocol=held`` is the benchmark's held_contact of the scenario."""
    overrides = ["controller.kind=admittance", "world.table.stiffness=7000"]
    by_key = load_scenario("wipe", [*overrides, "metrics.protocol=held"])
    assert by_key == held_contact(load_scenario("wipe", overrides))
    # wipe's deepest waypoint is its press (4 s), before the slide: the hold does not slide
    assert {point[1][1] for point in by_key.waypoints} == {0.0}


def test_an_unknown_protocol_and_a_motion_that_does_not_descend_are_refused():
    with pytest.raises(UnknownNameError, match=r"metrics.protocol 'hold'.*held, plain"):
        load_scenario("table_press", ["metrics.protocol=hold"])
    flat = ["motion.waypoints=[{time = 0.0, position = [0.0, 0.0, 0.0]}, "
            "{time = 1.0, position = [0.0, 0.0, 0.01]}]", "metrics.free_window=[0.0, 0.5]",
            "metrics.contact_window=[0.5, 1.0]", "duration=1.0"]  # fmt: skip
    load_scenario("table_press", flat)  # plain: a valid scenario (it misses the table)
    with pytest.raises(InvalidParameterError, match=r"metrics.protocol = 'held'.*moves down"):
        load_scenario("table_press", [*flat, "metrics.protocol=held"])


@pytest.mark.parametrize("command", ["run", "compare", "sweep", "border", "stability-map"])
def test_every_command_that_runs_or_analyses_a_scenario_takes_protocol(command):
    """``--protocol held`` is ``--set metrics.protocol=held`` on every scenario command."""
    from unified_ic.cli import build_parser
    from unified_ic.cli.scenario_commands import scenario_overrides

    required = {"sweep": ["table_press", "--grid", "controller.n=0.5", "--out", "x"],
                "stability-map": ["--delta", "0.02", "--scenario", "table_press"],
                "border": ["--scenario", "table_press"]}  # fmt: skip
    args = build_parser().parse_args([command, *required.get(command, []), "--protocol", "held"])
    assert isinstance(args, argparse.Namespace) and args.protocol == "held"
    assert "metrics.protocol=held" in scenario_overrides(args)


@pytest.mark.slow
def test_run_with_the_held_protocol_writes_the_held_run(tmp_path, capsys):
    """``run --protocol held`` runs the held contact: its summary and scenario.json say so
    and its log is the held run's (19.5 s on table_press)."""
    import json

    import numpy as np

    from unified_ic.cli import main

    out = tmp_path / "held"
    assert main(["run", "--protocol", "held", "--quiet", "--out", str(out)]) == 0
    assert "table_press, held contact with hybrid:" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["protocol"] == "held" and "metrics.protocol=held" in summary["overrides"]
    assert summary["simulated_time_s"] == pytest.approx(2.5 + APPROACH_S + HOLD_S)
    assert json.loads((out / "scenario.json").read_text())["metrics"]["protocol"] == "held"
    assert len(np.load(out / "log.npz")["t"]) == round((2.5 + APPROACH_S + HOLD_S) / 1e-3) + 1
