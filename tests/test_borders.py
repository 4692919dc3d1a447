"""Stability borders in k_e: the search itself, the sampled analysis against sim1d on both
sides of a border, and the ``border`` command."""

from __future__ import annotations

import json
import math

import pytest

from unified_ic.analysis import stability_borders
from unified_ic.casestudy.parameters import NOMINAL
from unified_ic.casestudy.stability import (
    PAPER_TRIPLE,
    case_study_borders,
    sampled_case_study_system,
    simulated_growth_rate,
)
from unified_ic.cli import main
from unified_ic.exceptions import InvalidParameterError


def test_the_search_finds_every_crossing_to_its_tolerance():
    """rho = min(0.5 + |log10 k - 3|, 0.9 + |log10 k - 5|): stable on (10^2.5, 10^3.5) and on
    (10^4.9, 10^5.1); each reported interval lies inside the true one, within rtol."""

    def radius(k: float) -> float:
        x = math.log10(k)
        return min(0.5 + abs(x - 3.0), 0.9 + 1.0 * abs(x - 5.0))

    borders = stability_borders(radius, 10.0, 1e7, rtol=1e-6)
    expected = [[10**2.5, 10**3.5], [10**4.9, 10**5.1]]
    assert len(borders.stable_intervals) == 2
    for (lo, hi), (lo_true, hi_true) in zip(borders.stable_intervals, expected, strict=True):
        assert lo == pytest.approx(lo_true, rel=2e-6) and lo >= lo_true
        assert hi == pytest.approx(hi_true, rel=2e-6) and hi <= hi_true
    # unstable from the start: the first unstable stiffness is the range's lower end
    assert borders.first_unstable_ke == 10.0
    first = stability_borders(radius, 400.0, 1e7, rtol=1e-6).first_unstable_ke
    assert first == pytest.approx(10**3.5, rel=2e-6) and first >= 10**3.5
    assert radius(first) >= 1.0  # the border reported is unstable
    assert stability_borders(lambda k: 0.5, 1.0, 1e3).first_unstable_ke is None
    with pytest.raises(InvalidParameterError, match="ke_max"):
        stability_borders(radius, 1e3, 1e3)


def test_the_search_reports_its_progress_to_the_end():
    """One call per evaluation of the radius; the expected count is the scan's, then grows by
    the bisections of the crossings the scan found, and the last call reaches it."""

    def search(rtol: float) -> tuple[list[float], list[tuple[int, int]]]:
        evaluated: list[float] = []
        calls: list[tuple[int, int]] = []

        def radius(k: float) -> float:
            evaluated.append(k)
            x = math.log10(k)
            return min(0.5 + abs(x - 3.0), 0.9 + 1.0 * abs(x - 5.0))  # four crossings

        stability_borders(radius, 10.0, 1e7, rtol=rtol, progress=lambda *a: calls.append(a))
        return evaluated, calls

    scan = 6 * 40 + 1
    for rtol in (1e-4, 1e-6, 0.5):
        evaluated, calls = search(rtol)
        assert [done for done, _ in calls] == list(range(1, len(evaluated) + 1))
        assert {expected for done, expected in calls if done <= scan} == {scan}
        assert calls[-1] == (len(evaluated), len(evaluated))
        assert {expected for done, expected in calls if done > scan} <= {len(evaluated)}
        bisections = len(evaluated) - scan
        assert bisections % 4 == 0 and (bisections > 0) == (rtol < 10 ** (1 / 40) - 1)


def test_the_continuous_borders_bracket_the_papers_triple():
    n, delta = PAPER_TRIPLE.n, PAPER_TRIPLE.delta
    borders = case_study_borders(
        n, delta, NOMINAL.nominal(), analysis="continuous", ke_min=1e3, ke_max=1e5
    )
    low, high = borders.stable_intervals[:2]
    assert low[0] == 1e3 and low[1] < 2.5e4 < high[0]
    for stiffness, stable in zip(PAPER_TRIPLE.stiffnesses, PAPER_TRIPLE.stable, strict=True):
        inside = any(lo <= stiffness <= hi for lo, hi in borders.stable_intervals)
        assert inside == stable


@pytest.mark.slow
@pytest.mark.parametrize(("n", "delta"), [(0.4, 0.02), (1.0, 0.005)])
def test_sim1d_decays_below_the_sampled_border_and_grows_above_at_the_predicted_rate(n, delta):
    """sim1d's model without its Coulomb friction and noise (m_hat = 0.8, c_v = 1, 2 ms force
    delay, 1 kHz): 3 % below the predicted border the step response converges and 3 % above it
    grows, each at ln rho(Phi_s) / delta to 3 %."""
    params = NOMINAL.with_overrides(F_c=0.0, noise_power=0.0)
    border = case_study_borders(n, delta, params).first_unstable_ke
    assert border is not None
    for factor in (0.97, 1.03):
        stiffness = factor * border
        radius = sampled_case_study_system(stiffness, params=params).spectral_radius(n, delta)
        predicted = math.log(radius) / delta
        simulated = simulated_growth_rate(stiffness, n, delta, params)
        assert (simulated > 0) == (factor > 1)
        assert simulated == pytest.approx(predicted, rel=0.03)


def test_the_border_command_reports_json_and_agrees_with_stability(capsys):
    assert main(["border", "--n", "0.4", "--delta", "0.02", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["analysis"] == "sampled" and result["rtol"] == 1e-4
    first = result["first_unstable_ke"]
    assert result["stable_intervals"][0][0] == 1.0 and result["stable_intervals"][0][1] < first
    # stability at the border's two sides says the same
    for stiffness, stable in ((first * (1 - 1e-3), True), (first, False)):
        assert main(["stability", "--n", "0.4", "--ke", repr(stiffness), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["stable"] is stable
    assert main(["border", "--n", "0", "--ke-max", "1e5"]) == 0  # impedance: stable throughout
    assert "stable on the whole range [1, 100000] N/m" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--n", "1.5"], "argument --n: 1.5 is not allowed"),
        (["--ke-min", "1e5", "--ke-max", "1e4"], "argument --ke-max: 10000 is not allowed"),
        (["--ke-min", "0"], "argument --ke-min: 0 is not allowed"),
        (["--analysis", "continuous", "--cv", "1"], "--cv: 1 is not allowed with --analysis"),
        (["--dt", "5e-6"], "argument --dt: 5e-6 is not allowed: the delay 0.002 s is 400"),
        (["--analysis", "discrete"], "argument --analysis: invalid choice: 'discrete'"),
    ],
)
def test_border_bad_input_exits_2_with_one_line(capsys, args, message):
    assert main(["border", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
