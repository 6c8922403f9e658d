"""Rung 5 of the validation ladder: DETF converged in element length, time step and run length.

All on the shipped study case (tool at 201 m, 20 kN, 15 Hz, 2e7 N/m), 30 s runs averaged after 10 s. The
block-averaging error of each DETF is ~0.03 kN (0.1 %), so a 2 % criterion is far above the noise.
"""
import math

import pytest

from engine import study
from engine.transient import runner

from conftest import short


def detf_at(case, h, safety=0.9):
    return study.detf(case.with_values({"numerics.element_length": h, "numerics.time_step_safety": safety}))


@pytest.fixture(scope="module")
def case(study_case):
    return short(study_case, duration=30.0, transient=10.0)


def test_detf_changes_less_than_2_percent_when_element_halved(case):
    """SPEC rung 5: default 2 m elements vs 1 m (the CFL time step halves with them): |ΔDETF| < 2 %."""
    coarse, fine = detf_at(case, 2.0).value, detf_at(case, 1.0).value
    assert abs(coarse - fine) < 0.02 * abs(fine)


def test_detf_changes_less_than_2_percent_when_time_step_halved(case):
    """Same mesh, Courant safety factor 0.9 -> 0.45 (Δt halved): |ΔDETF| < 2 %."""
    a, b = detf_at(case, 2.0, 0.9).value, detf_at(case, 2.0, 0.45).value
    assert abs(a - b) < 0.02 * abs(b)


def test_observed_order_of_mesh_convergence(case):
    """Refining 14 -> 7 -> 3.5 m, the DETF differences shrink at an observed order of at least 1
    (order = log2(|D14 − D7| / |D7 − D3.5|)); the scheme is second order in smooth regions, friction's
    switching makes the practical order lower, but it must converge."""
    d = [detf_at(case, h).value for h in (14.0, 7.0, 3.5)]
    order = math.log2(abs(d[0] - d[1]) / max(abs(d[1] - d[2]), 1e-9))
    assert order > 1.0


@pytest.mark.parametrize("with_tool", [True, False])
def test_mean_wob_converged_in_run_length(study_case, with_tool):
    """The running mean after the transient has settled: the mean WOB over 10–35 s and over 35–60 s (disjoint
    windows) differ by less than 0.05 % (≈ 50 N), and by less than four of their combined block errors."""
    run = study.simulate(short(study_case, duration=60.0, transient=10.0), with_tool=with_tool)
    first, err1 = runner.block_mean(run.wob[(run.time > 10) & (run.time <= 35)], 5)
    second, err2 = runner.block_mean(run.wob[run.time > 35], 5)
    assert abs(first - second) < 5e-4 * second
    assert abs(first - second) < 4 * math.hypot(err1, err2)
