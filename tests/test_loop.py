"""The sampled loop shared by the 1-DoF simulation and the arm's runner."""

from __future__ import annotations

import pytest

from unified_ic.simulation import REPORT_EVERY, LoopEnd, Stop, closed_loop


@pytest.mark.parametrize("samples", [1, REPORT_EVERY, 3 * REPORT_EVERY + 7])
def test_every_sample_is_followed_by_one_step_but_the_last(samples):
    times, commands, reports = [], [], []
    end = closed_loop(
        samples, 1e-3, lambda k, t: times.append(t) or k, commands.append, progress=reports.append
    )
    assert end == LoopEnd(samples, None)
    assert times == pytest.approx([k * 1e-3 for k in range(samples)], abs=0)
    assert commands == list(range(samples - 1))  # the command of sample k held for step k
    assert sum(reports) == samples and all(r <= REPORT_EVERY for r in reports)


@pytest.mark.parametrize(("logged", "kept"), [(True, 451), (False, 450)])
def test_a_stop_ends_the_run_at_its_sample_with_or_without_its_row(logged, kept):
    steps = []
    end = closed_loop(
        1000, 0.002, lambda k, t: Stop(logged) if k == 450 else k, steps.append, progress=None
    )
    assert end.samples == kept and end.stopped_at == pytest.approx(0.9, abs=1e-15)
    assert len(steps) == 450  # no step after the stop
