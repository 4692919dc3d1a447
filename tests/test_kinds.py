"""The registry of controller kinds: a new law is its module plus one registration, and the
scenario schema, the command line and the summary pick it up."""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from unified_ic.cli import main
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.scenarios import kinds
from unified_ic.scenarios.kinds import ControllerKind, controller_kind, register_controller_kind
from unified_ic.scenarios.library import load_scenario


def _damped_impedance(spec, parts):
    """A 'new law' for the test: impedance with its damping scaled by a setting of its own."""
    from unified_ic.controllers import ImpedanceController
    from unified_ic.gains import TargetImpedance

    target = parts.impedance.target
    scale = spec.settings["damped"]["damping_scale"]
    scaled = TargetImpedance(target.inertia, scale * target.damping, target.stiffness)
    return ImpedanceController(scaled, parts.dt, parts.impedance.space), None


@pytest.fixture
def damped():
    kind = register_controller_kind(
        ControllerKind(
            "damped",
            "impedance with scaled damping",
            _damped_impedance,
            settings={"damping_scale": ("positive", 2.0)},
            linearization="impedance",
        )
    )
    try:
        yield kind
    finally:
        del kinds._KINDS["damped"]


def test_the_built_in_kinds_and_their_flags():
    assert kinds.controller_kinds() == ("impedance", "admittance", "hybrid", "adaptive")
    assert [controller_kind(k).switches for k in kinds.controller_kinds()] == [0, 0, 1, 1]
    assert controller_kind("hybrid").fixed_duty_cycle
    assert not controller_kind("adaptive").fixed_duty_cycle
    with pytest.raises(
        UnknownNameError, match="available are adaptive, admittance, hybrid, impedance"
    ):
        controller_kind("pid")


def test_the_built_in_kinds_declare_their_linearization():
    assert kinds.linearized_kinds() == ("impedance", "admittance", "hybrid")
    assert controller_kind("adaptive").linearization is None
    with pytest.raises(InvalidParameterError, match="linearization"):
        register_controller_kind(
            ControllerKind("spline", "", _damped_impedance, linearization="spline")
        )


def test_a_registered_linear_law_is_analysed_with_its_own_gains(damped):
    """The analysis reads the laws from the controller the kind builds: the new kind's target
    damping is 1.5 x impedance's, and the arm's impedance step at the same posture differs,
    the stiffness and the table the same."""
    import numpy as np

    from unified_ic.scenarios.analysis import arm_contact_model

    assert "damped" in kinds.linearized_kinds()
    plain = load_scenario("table_press", ["controller.kind=impedance"])
    new = load_scenario(
        "table_press", ["controller.kind=damped", "controller.damped.damping_scale=1.5"]
    )
    from unified_ic.models import load_robot

    posture = load_robot("panda").home
    ours, theirs = (arm_contact_model(spec, posture=posture) for spec in (new, plain))
    np.testing.assert_allclose(ours.target.damping, 1.5 * theirs.target.damping, rtol=1e-12)
    np.testing.assert_array_equal(ours.target.stiffness, theirs.target.stiffness)
    assert ours.linearization == theirs.linearization == "impedance"
    assert ours.spectral_radius(5e4) != theirs.spectral_radius(5e4)


def test_a_name_is_registered_once_and_must_be_an_identifier():
    for name in ("hybrid", "two words"):
        with pytest.raises(InvalidParameterError, match="controller kind"):
            register_controller_kind(ControllerKind(name, "", _damped_impedance))
    # a table named like a shared key would shadow it; a setting needs a known type
    with pytest.raises(InvalidParameterError, match=r"none of .*'limits'"):
        register_controller_kind(
            ControllerKind("limits", "", _damped_impedance, settings={"x": ("float", 0.0)})
        )
    with pytest.raises(InvalidParameterError, match="settings 'gain'"):
        register_controller_kind(
            ControllerKind("typo", "", _damped_impedance, settings={"gain": ("postive", 1.0)})
        )
    assert "limits" not in kinds.controller_kinds() and "typo" not in kinds.controller_kinds()


def test_a_registered_kind_gets_its_settings_table_and_runs_from_the_command_line(damped, tmp_path):
    spec = load_scenario(
        "table_press", ["controller.kind=damped", "controller.damped.damping_scale=3"]
    )
    assert spec.controller.settings["damped"] == {"damping_scale": 3.0}
    with pytest.raises(InvalidParameterError, match=r"controller\.damped\.damping_scale"):
        load_scenario("table_press", ["controller.damped.damping_scale=-1"])
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main([
            "run", "table_press", "--controller", "damped", "--set", "duration=0.2",
            "--set", "metrics.free_window=[0.0, 0.1]", "--set", "metrics.contact_window=[0.1, 0.2]",
            "--out", str(tmp_path / "run"), "--json", "--quiet",
        ])  # fmt: skip
    assert status == 0
    summary = json.loads(out.getvalue())
    assert summary["controller"] == "damped"
    assert summary["n"] is None and summary["delta_s"] is None  # it neither switches nor has n
    # the law it built is the one that ran: impedance's at the start, at rest, to rounding
    assert summary["free_steady_state_error_m"] < 1e-3


def test_options_that_the_kind_does_not_take_are_refused(damped, capsys):
    status = main(["run", "--controller", "damped", "--delta", "0.01", "--out", "unused"])
    assert status == 2
    error = capsys.readouterr().err.strip()
    assert error.endswith("--delta applies only to hybrid and adaptive (this run: damped)")


def test_an_installed_package_adds_a_kind_through_its_entry_point(tmp_path, monkeypatch):
    """The entry-point group unified_ic.controller_kinds, as a package's pyproject declares
    it; a broken entry point is one clear error, not a traceback deep in the import."""
    import importlib.metadata
    import sys

    (tmp_path / "my_laws.py").write_text(
        "from unified_ic.scenarios.kinds import ControllerKind\n"
        "def build(spec, parts):\n"
        "    return parts.impedance, None\n"
        "MINE = ControllerKind('mine', 'impedance under another name', build)\n"
        "NOT_A_KIND = 3\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    entries = [importlib.metadata.EntryPoint("mine", "my_laws:MINE", kinds.ENTRY_POINT_GROUP)]
    monkeypatch.setattr(
        kinds.importlib.metadata, "entry_points",
        lambda group: entries if group == kinds.ENTRY_POINT_GROUP else [],
    )  # fmt: skip
    monkeypatch.setattr(kinds, "_plugins_loaded", False)
    try:
        assert kinds.controller_kinds()[-1] == "mine"
        assert load_scenario("table_press", ["controller.kind=mine"]).controller.kind == "mine"
        del kinds._KINDS["mine"]
        entries[:] = [importlib.metadata.EntryPoint("bad", "my_laws:NOT_A_KIND", "x")]
        monkeypatch.setattr(kinds, "_plugins_loaded", False)
        with pytest.raises(
            kinds.UnifiedICError, match="names an object of type int, not a unified_ic"
        ):
            kinds.controller_kinds()
    finally:
        kinds._KINDS.pop("mine", None)
        sys.modules.pop("my_laws", None)
