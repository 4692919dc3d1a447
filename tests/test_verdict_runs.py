"""The verdict on runs just below and just above a predicted border, on both protocols: it
agrees with the sign of the ringing's envelope (tests/test_metrics.py has the rule on
synthetic logs)."""

from __future__ import annotations

import dataclasses

import pytest

from unified_ic.scenarios.analysis import arm_contact_model
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.ringing import RATE_RESOLUTION_PER_S
from unified_ic.scenarios.runner import run_scenario

pytestmark = pytest.mark.slow  # a border needs a simulated run, and four more runs around it

QUIET = ["robot.friction_scale=0", "sensor.noise_power=0"]  # as the linear model


@pytest.fixture(scope="module", params=["admittance", "hybrid n = 0.9"])
def case(request):
    """The controller's overrides and its predicted border on table_press [N/m]."""
    overrides = {"admittance": ["controller.kind=admittance"],
                 "hybrid n = 0.9": ["controller.kind=hybrid", "controller.n=0.9"]}  # fmt: skip
    chosen = [*overrides[request.param], *QUIET]
    model = arm_contact_model(load_scenario("table_press", [*chosen, "metrics.protocol=held"]))
    border = model.borders(1e3, 1e7).first_unstable_ke
    assert border is not None
    return chosen, border


@pytest.mark.parametrize("protocol", ["plain", "held"])
@pytest.mark.parametrize("factor", [0.9, 1.1])
def test_the_verdict_agrees_with_the_envelope_near_the_predicted_border(case, protocol, factor):
    """At 0.9 of the predicted border the ringing decays (or is below a readable level) and
    the run is stable or settling; at 1.1 it oscillates and its envelope does not decay (it
    grows, or holds at the level where lift-off or the torque limits bound it)."""
    overrides, border = case
    spec = load_scenario("table_press", [*overrides, f"metrics.protocol={protocol}"])
    summary = run_scenario(dataclasses.replace(spec, table_stiffness=factor * border)).summary
    rate, trend = summary["contact_decay_rate_per_s"], summary["contact_ringing_trend"]
    if factor < 1.0:
        assert summary["verdict"] in ("stable", "settling")
        assert trend in ("decays", None) and (trend is None or rate < -RATE_RESOLUTION_PER_S)
        assert (summary["verdict"] == "settling") is (not summary["stable"])
    else:
        assert summary["verdict"] == "oscillating"
        assert trend in ("holds", "grows") and rate > -RATE_RESOLUTION_PER_S
