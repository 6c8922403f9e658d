"""Rung 2 of the validation ladder: static soft-string torque & drag against closed forms.

The reference well (derived for this project, SPEC rung 2): vertical 1000 m, build 6°/30 m (R = 286.479 m) to
90°, lateral 1500 m; buoyed weight 300 N/m; μ = 0.3 everywhere. The closed-form hookloads are exact solutions
of the vector soft-string equation on that geometry, rounded to the newton.
"""
import numpy as np
import pytest

from engine.errors import InputError
from engine.td.softstring import G, soft_string
from engine.well.string import Component, lay_out
from engine.well.trajectory import Survey, minimum_curvature

R = 286.479
BIT = 1000 + np.pi / 2 * R + 1500


@pytest.fixture(scope="module")
def well():
    tr = minimum_curvature(Survey([0, 1000, 1000 + np.pi / 2 * R, BIT], [0, 0, 90, 90], [0, 0, 0, 0]))
    segs = lay_out((Component("pipe", 0.127, 0.1, 300 / G, to_surface=True),), BIT)
    return tr, segs


@pytest.mark.parametrize("mode,wob,mu,expected", [
    ("slackoff", 0.0, 0.0, 385_944.0),   # frictionless: w_b × TVD
    ("pickup", 0.0, 0.3, 583_902.0),
    ("slackoff", 0.0, 0.3, 151_368.0),
    ("slackoff", 50e3, 0.3, 71_270.0),
])
def test_closed_form_hookloads(well, mode, wob, mu, expected):
    """Hookload equals the closed form to 1 N (the reference's rounding; RK4 on a 1 m grid is ~1e-6 N away)."""
    tr, segs = well
    td = soft_string(tr, BIT, segs, 1.0, mu, mu, 0.0, mode, wob, max_step=1.0)
    assert td.hookload == pytest.approx(expected, abs=1.0)


def test_rk4_converges_at_fourth_order(well):
    """Refining the grid, the pickup hookload error falls like h⁴ (observed order fitted from 3 grids > 3.5),
    which is only true if every step's arc geometry is evaluated on its own side of the stations."""
    tr, segs = well
    hl = [soft_string(tr, BIT, segs, 1.0, 0.3, 0.3, 0.0, "pickup", 0.0, max_step=h).hookload for h in (80, 40, 20)]
    order = np.log2(abs(hl[0] - hl[1]) / abs(hl[1] - hl[2]))
    assert order > 3.5


def test_vector_form_lets_tension_and_gravity_cancel_in_the_build(well):
    """In the build, high tension pulls the pipe to the high side while gravity pulls it low: the contact
    force is |T/R − w_b sin(inc)|, smaller than their sum. Check at mid-build in pickup against that formula."""
    tr, segs = well
    td = soft_string(tr, BIT, segs, 1.0, 0.3, 0.3, 0.0, "pickup", 0.0, max_step=1.0)
    s_mid = 1000 + np.pi / 4 * R
    j = np.argmin(abs(td.md - s_mid))
    inc = np.arccos(np.cos(td.inc[j]))
    assert td.contact[j] == pytest.approx(abs(td.tension[j] / R - 300 * np.sin(inc)), rel=1e-9)
    assert td.contact[j] < td.tension[j] / R + 300 * np.sin(inc) - 100


def test_rotating_has_no_axial_drag_but_torque(well):
    """Rotating: the hookload is the frictionless one (w_b × TVD), and the torque is ∫ μ w_c r ds > 0."""
    tr, segs = well
    td = soft_string(tr, BIT, segs, 1.0, 0.3, 0.3, 0.0, "rotating", 0.0, max_step=1.0)
    assert td.hookload == pytest.approx(300 * (1000 + R), rel=1e-9)
    # Lateral alone: μ w_b L r = 0.3 × 300 × 1500 × 0.0635 N·m; the build adds a little.
    assert td.torque > 0.3 * 300 * 1500 * 0.0635


def test_casing_shoe_switches_friction(well):
    """With μ_cased = 0 above a shoe at the end of the build, slack-off drag comes from the lateral only:
    hookload = w_b × TVD − μ w_b × 1500 (zero WOB, vertical-above-the-shoe tension unaffected)."""
    tr, segs = well
    shoe = 1000 + np.pi / 2 * R
    td = soft_string(tr, BIT, segs, 1.0, 0.0, 0.3, shoe, "slackoff", 0.0, max_step=1.0)
    assert td.hookload == pytest.approx(300 * (1000 + R) - 0.3 * 300 * 1500, abs=1.0)


def test_bad_mode_is_refused(well):
    tr, segs = well
    with pytest.raises(InputError, match="mode"):
        soft_string(tr, BIT, segs, 1.0, 0.3, 0.3, 0.0, "reaming", 0.0)
