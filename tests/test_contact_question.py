"""The question the arm's analysis answers: the stiffness of the surface under the probe in the
contact window (the table's or a patch's key), and whether the probe slides there."""

from __future__ import annotations

import re

import numpy as np
import pytest

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models import load_robot
from unified_ic.plants.table import SurfacePatch, Table, default_damping
from unified_ic.scenarios.analysis import arm_contact_model
from unified_ic.scenarios.library import load_scenario, load_scenario_table
from unified_ic.scenarios.posture import (
    SLIDING_SPEED_M_PER_S,
    ContactRun,
    ContactWindow,
    _window,
)

HOME = load_robot("panda").home  # soft_pad's pad lies under the probe's start (its home)


def test_the_analysis_varies_the_stiffness_of_the_pad_under_the_probe():
    """soft_pad presses its pad (1500 N/m): the analysis varies the pad's stiffness with the
    pad's damping and friction, not world.table.stiffness, which the probe never touches."""
    pad = arm_contact_model(load_scenario("soft_pad"), posture=HOME)
    assert pad.pressed.key == "world.table.patches[0].stiffness"
    assert (pad.pressed.name, pad.pressed.stiffness) == ("soft pad", 1500.0)
    assert pad.damping(3e3) == pytest.approx(default_damping(3e3)) and pad.sticking
    # the pad moved away from the probe: the table again
    moved = load_scenario("soft_pad", ["world.table.patches[0].center=[0.3, 0.0]"])
    assert arm_contact_model(moved, posture=HOME).pressed.key == "world.table.stiffness"
    # the pad's own damping and a frictionless pad (the table keeps its friction)
    own = load_scenario("soft_pad", ["world.table.patches[0].damping=5.0",
                                     "world.table.patches[0].lateral_friction=0.0"])  # fmt: skip
    frictionless = arm_contact_model(own, posture=HOME)
    assert frictionless.damping(3e3) == 5.0 and not frictionless.sticking
    assert frictionless.radius_of(frictionless.system(3e3).admittance_step) != pytest.approx(
        pad.radius_of(pad.system(3e3).admittance_step), rel=1e-6
    )


def test_a_patch_s_stiffness_is_a_key_of_set_and_of_a_grid():
    from unified_ic.sweep.grid import parse_axis

    table, _ = load_scenario_table("soft_pad", ["world.table.patches[0].stiffness=3000"])
    assert table["world"]["table"]["patches"][0]["stiffness"] == 3000
    assert load_scenario("soft_pad", ["world.table.patches[0].stiffness=3000"]).patches[0].stiffness
    axis = parse_axis("world.table.patches[0].stiffness=1e3,2e3")
    assert axis.values == (1e3, 2e3)
    for bad, message in (
        ("world.table.patches[2].stiffness=1", "up to 1 (the scenario's list has 1 entry"),
        ("world.table.stiffness[0]=1", "only on a list of tables"),
        ("world.table.patches[0].center.x=1", "one key below world.table.patches[0]"),
    ):
        with pytest.raises(InvalidParameterError, match=re.escape(message)):
            load_scenario("soft_pad", [bad])


def _log(t: np.ndarray, x: np.ndarray) -> dict[str, np.ndarray]:
    position = np.zeros((len(t), 3))
    position[:, 0] = x
    return {"t": t, "x_ee": position, "penetration": np.full(len(t), 1e-3)}


def test_the_contact_window_says_where_the_probe_presses_and_whether_it_slides():
    """In soft_pad's window [5, 6.5] s the probe rests on a patch (x in [0.48, 0.52] m) until
    5.75 s, then slides at 4 cm/s and leaves it at 6.25 s: a half of the window slides, a
    sixth of it is on the table."""
    spec = load_scenario("soft_pad")
    assert spec.metrics.contact_window == (5.0, 6.5)
    table = Table(patches=(SurfacePatch("strip", (0.5, 0.0), (0.04, 0.1), 3e3),))
    t = np.arange(0.0, 8.0 + 1e-9, spec.dt)
    x = 0.5 + 0.04 * np.clip(t - 5.75, 0.0, None)
    window = _window(spec, table, _log(t, x))
    assert window.surfaces["world.table.patches[0].stiffness"] == pytest.approx(5 / 6, abs=2e-3)
    assert window.surfaces["world.table.stiffness"] == pytest.approx(1 / 6, abs=2e-3)
    assert window.sliding_fraction == pytest.approx(0.5, abs=2e-3) and window.slides
    assert window.sliding_speed == pytest.approx(0.04)
    caveats = window.caveats("world.table.patches[0].stiffness")
    assert len(caveats) == 2 and "slides over 50%" in caveats[0]
    assert "world.table.stiffness 17%" in caveats[1]
    # at rest on the patch (a creep under the sliding speed): no caveat
    creep = _window(spec, table, _log(t, 0.5 + 0.5 * SLIDING_SPEED_M_PER_S * t))
    assert not creep.slides and creep.caveats("world.table.patches[0].stiffness") == []


def _plan(scenario: str, stiffness_key: str):
    from unified_ic.sweep.grid import parse_axis
    from unified_ic.sweep.results import SweepPlan

    table, source = load_scenario_table(scenario, ["controller.kind=hybrid"])
    axes = tuple(parse_axis(a) for a in (f"{stiffness_key}=1e3,3e3", "controller.n=0.5,0.9"))
    return SweepPlan(scenario, source, table, (), axes, (), "0")


def test_a_sweep_s_predicted_map_varies_the_surface_under_the_probe(monkeypatch):
    """A sweep of soft_pad over its pad's stiffness draws the border of the pad (the map's
    radius is the model's on the pad); one over world.table.stiffness says which surface the
    probe presses instead of drawing the table's."""
    from unified_ic.scenarios import analysis
    from unified_ic.sweep.maps import PredictedMap, map_keys, predicted_map

    window = ContactWindow({"world.table.patches[0].stiffness": 1.0})
    monkeypatch.setattr(analysis, "contact_run", lambda spec: ContactRun(HOME, window))
    pad = _plan("soft_pad", "world.table.patches[0].stiffness")
    assert map_keys(pad) == ("controller.n", "world.table.patches[0].stiffness")
    predicted = predicted_map(pad)
    assert isinstance(predicted, PredictedMap) and predicted.caveats == ()
    assert predicted.stiffness_key == "world.table.patches[0].stiffness"
    model = arm_contact_model(load_scenario("soft_pad", ["controller.kind=hybrid"]), posture=HOME)
    expected = [model.spectral_radius(k) for k in predicted.stiffnesses[::12]]
    np.testing.assert_allclose(predicted.radius[0][::12], expected, rtol=1e-10)  # n = 0.5
    table = predicted_map(_plan("soft_pad", "world.table.stiffness"))
    assert table == (
        "no predicted border: the probe presses world.table.patches[0].stiffness (soft pad) "
        "in the contact window, the grid varies world.table.stiffness"
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("scenario", "key", "slides"),
    [("table_press", "world.table.stiffness", False),
     ("soft_pad", "world.table.patches[0].stiffness", False),
     ("wipe", "world.table.stiffness", True)],
)  # fmt: skip
def test_border_with_a_scenario_names_the_surface_and_flags_a_sliding_contact(
    capsys, scenario, key, slides
):
    """border --scenario varies the stiffness the probe presses in the contact window (on
    soft_pad its pad's, which it named world.table.stiffness) and flags in one line a probe
    that slides there (wipe), where its sticking contact is not the run's."""
    import json

    from unified_ic.cli import main

    args = ["border", "--scenario", scenario, "--controller", "admittance", "--json", "--quiet",
            "--ke-min", "1e3", "--ke-max", "1e5"]  # fmt: skip
    assert main(args) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert result["stiffness_key"] == key and result["contact_window"]["surfaces"] == {key: 1.0}
    assert result["contact_window"]["slides"] is slides
    assert len(result["caveats"]) == int(slides)
    warnings = [line for line in captured.err.splitlines() if "warning" in line]
    assert len(warnings) == int(slides)
    if slides:
        assert "slides over" in warnings[0] and "sticking contact" in warnings[0]
        assert result["contact_window"]["sliding_fraction"] > 0.5
