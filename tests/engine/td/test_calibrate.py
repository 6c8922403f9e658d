"""Friction calibration from measured hookloads, against hookloads computed in closed form.

The generator is the SPEC rung-2 well (vertical 1000 m, build 6°/30 m, R = 286.479 m, to 90°, then the
lateral), w_b = 300 N/m, with the casing shoe at the heel: μ_cased acts in the build, μ_open in the lateral.
With the bit at depth d in the lateral (lateral length L = d − 1450 m), off bottom:

- lateral: dT/ds = σ μ_o w_b  →  T_heel = −σ μ_o w_b L               (σ = −1 pickup, +1 slack-off)
- build, θ the inclination, s = R θ: dT/dθ = −w_b R cos θ + σ μ_c |T − w_b R sin θ|. On each side of
  T = w_b R sin θ this is linear, dT/dθ − k T = −w_b R (cos θ + k sin θ) with k = ±σ μ_c, solved by
  T = A sin θ + B cos θ + C e^{kθ}, A = w_b R (k² − 1)/(1 + k²), B = 2 k w_b R/(1 + k²); where T crosses
  w_b R sin θ (found by bisection on the closed form) the branch changes and C is set by continuity.
- vertical: no contact, H = T_KOP + w_b × 1000 m.

The generator is checked against the SPEC's published rung-2 numbers first. No part of it calls the
project's T&D. Gaussian noise (σ = 2 kN, seeded) is added; the fit must recover the friction factors within
three of its own standard errors, with an RMS residual near the noise.
"""
import math

import numpy as np
import pytest

from engine.td.calibrate import calibrate
from engine.case import parse_case
from engine.errors import InputError
from engine.readers.hookloads import Measured, read_measured
from engine.td.softstring import G

R = 286.479
W = 300.0
KOP, HEEL = 1000.0, 1000.0 + math.pi / 2 * R
MUD = 1000.0
BF = 1 - MUD / 7850.0


def _branch(theta0, t0, k):
    a = W * R * (k * k - 1) / (1 + k * k)
    b = 2 * k * W * R / (1 + k * k)
    c = (t0 - a * math.sin(theta0) - b * math.cos(theta0)) * math.exp(-k * theta0)
    return lambda th: a * np.sin(th) + b * np.cos(th) + c * np.exp(k * th)


def _build(t_heel, mu, sigma):
    """Tension at the KOP from the tension at the heel (closed form, branch switches located by bisection)."""
    theta, t = math.pi / 2, t_heel
    while theta > 0:
        side = 1.0 if t - W * R * math.sin(theta) >= 0 else -1.0
        f = _branch(theta, t, sigma * mu * side)
        grid = np.linspace(theta, 0.0, 4001)
        g = side * (f(grid) - W * R * np.sin(grid))
        bad = np.nonzero(g[1:] < 0)[0]
        if len(bad) == 0:
            return float(f(0.0))
        lo, hi = grid[bad[0] + 1], grid[bad[0]]  # g(lo) < 0 <= g(hi)
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if side * (f(mid) - W * R * math.sin(mid)) < 0:
                lo = mid
            else:
                hi = mid
        theta, t = lo, float(f(lo))
    return t


def closed_form_hookload(bit_depth, mode, mu_cased, mu_open, wob=0.0):
    if mode == "rotating":  # no axial friction: buoyed weight × TVD (the bit is in the lateral)
        return W * (KOP + R) - wob
    sigma = {"pickup": -1.0, "slackoff": 1.0}[mode]
    t_heel = -wob - sigma * mu_open * W * (bit_depth - HEEL)
    return _build(t_heel, mu_cased, sigma) + W * KOP


@pytest.mark.parametrize("mode,wob,expected", [("pickup", 0.0, 583_902.0), ("slackoff", 0.0, 151_368.0),
                                               ("slackoff", 50e3, 71_270.0)])
def test_generator_reproduces_the_spec_rung_2(mode, wob, expected):
    """The closed-form generator gives SPEC rung 2's hookloads (μ = 0.3 everywhere, 1500 m lateral) to 1 N."""
    assert closed_form_hookload(HEEL + 1500, mode, 0.3, 0.3, wob) == pytest.approx(expected, abs=1.0)


def _case():
    # Helical contact off: the closed form is the plain soft string (the slack-off points are buckled in
    # the vertical, where Mitchell's term would add drag the closed form does not have).
    return parse_case({
        "name": "rung 2", "survey": {"stations": [[0, 0, 0], [KOP, 0, 0], [HEEL, 90, 0], [HEEL + 1500, 90, 0]]},
        "bit_depth": HEEL + 1500,
        "hole": {"bit_diameter": 0.2159, "casing_shoe": HEEL, "friction_cased": 0.2, "friction_open": 0.2},
        "mud": {"density": MUD, "plastic_viscosity": 0.0, "yield_point": 0.0, "flow_rate": 0.0},
        "string": [{"name": "pipe", "od": 0.127, "id": 0.105, "to_surface": True, "linear_mass": W / G / BF}],
        "oscillator": {"distance_from_bit": 100.0, "force_amplitude": 0.0, "frequency": 10.0,
                       "shock_tool_stiffness": 1e9, "length": 2.0, "shock_tool_length": 1.0, "od": 0.127,
                       "id": 0.105, "linear_mass": W / G / BF},
        "drilling": {"wob": 50e3, "rop_ref": 0.001, "wob_ref": 65e3, "wob_threshold": 5e3},
        "numerics": {"helical_contact": False},
    })


def _measured(mu_cased, mu_open, noise, modes=("pickup", "slackoff"), seed=0):
    depths = np.arange(1600.0, HEEL + 1500 + 1, 100.0)
    rng = np.random.default_rng(seed)
    d, h, m = [], [], []
    for depth in depths:
        for mode in modes:
            d.append(depth), m.append(mode)
            h.append(closed_form_hookload(depth, mode, mu_cased, mu_open) + rng.normal(0.0, noise))
    return Measured(np.array(d), np.array(h), tuple(m), tuple(range(2, 2 + len(d))))


def test_model_matches_the_closed_form_without_noise():
    """Before fitting: the project's soft string at the true factors equals the closed form (to 2 N on the
    2 m broomstick grid), so a fit has a true minimum to find."""
    from engine.td.calibrate import model_hookloads

    data = _measured(0.25, 0.35, 0.0)
    model = model_hookloads(_case(), data, {"friction_cased": 0.25, "friction_open": 0.35})
    assert np.max(np.abs(model - data.hookload)) < 2.0


@pytest.mark.parametrize("seed", range(4))
def test_calibration_recovers_both_friction_factors_from_noisy_hookloads(seed):
    """True μ_cased = 0.25, μ_open = 0.35; start from 0.2/0.2; 2 kN noise on 30 points (four seeded noise
    draws). Each fitted value lies within 3 σ of the truth (σ its own standard error, ~0.003–0.006) and the
    RMS residual is the noise level (1–3 kN). A 3 σ bound fails by chance for ~0.3 % of draws per value (a
    seed-7 draw is such a 3.5 σ case): the seeds are fixed so the test is reproducible."""
    fit = calibrate(_case(), _measured(0.25, 0.35, 2e3, seed=seed), fit=("friction_cased", "friction_open"))
    for name, true in (("friction_cased", 0.25), ("friction_open", 0.35)):
        assert abs(fit.values[name] - true) < 3 * fit.errors[name], (name, fit.values, fit.errors)
        assert fit.errors[name] < 0.02
    assert 1e3 < fit.rms < 3e3
    assert fit.residual == pytest.approx(fit.measured.hookload - fit.model)


def test_calibration_of_the_open_hole_alone():
    """With μ_cased known (0.25, set in the case), fitting μ_open alone recovers 0.35 within 3 σ."""
    case = _case().with_value("hole.friction_cased", 0.25)
    fit = calibrate(case, _measured(0.25, 0.35, 2e3))
    assert fit.params == ("friction_open",)
    assert abs(fit.values["friction_open"] - 0.35) < 3 * fit.errors["friction_open"]
    assert fit.case(case).hole.friction_open == pytest.approx(fit.values["friction_open"])


def test_rotating_points_alone_cannot_calibrate_friction():
    """Rotating off bottom has no axial drag: the data do not constrain the friction, and the fit says so."""
    with pytest.raises(InputError, match="do not constrain friction_open"):
        calibrate(_case(), _measured(0.25, 0.35, 2e3, modes=("rotating",)))


def test_measured_file_with_units_and_bad_rows(tmp_path):
    """A rig export with a title line, feet and klbf in the header, decimal commas: read into m and N.
    A bad number, an unknown mode and a missing hookload unit are each refused naming the line and column."""
    good = tmp_path / "hl.csv"
    good.write_text("Rig hookloads, well X\nBit Depth (ft);Hookload (klbf);Mode\n5000;120,5;PU\n6000;95;SO\n"
                    "7000;101;ROB\n")
    m = read_measured(good)
    assert m.bit_depth == pytest.approx([1524.0, 1828.8, 2133.6])
    assert m.hookload == pytest.approx([120.5 * 4448.2216152605, 95 * 4448.2216152605, 101 * 4448.2216152605])
    assert m.mode == ("pickup", "slackoff", "rotating") and m.rows == (3, 4, 5)
    for text, message in (("MD (m),Hookload (kN),Mode\n100,50,PU\n200,5O,SO\n",
                           "line 3, column 'Hookload (kN)': '5O' is not a number"),
                          ("MD (m),Hookload (kN),Mode\n100,50,reaming\n", "line 2, column 'Mode': mode 'reaming'"),
                          ("MD (m),Hookload,Mode\n100,50,PU\n", "no unit in the header"),
                          ("MD (furlong),Hookload (kN),Mode\n100,50,PU\n", "unit 'furlong' is not m, ft or usft"),
                          ("Depth,Weight\n100,50\n", "no header with bit depth, hookload and mode")):
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
            read_measured(bad)


def test_measured_xlsx(tmp_path):
    """The same columns in a spreadsheet (hookload in tonnes-force); a bad row is named by its sheet row."""
    import openpyxl

    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "HL"
    for row in (["Bit depth [m]", "Hookload [t]", "Operation"], [1000, 50.0, "pickup"], [1100, None, "SO"]):
        ws.append(row)
    path = tmp_path / "hl.xlsx"
    wb.save(path)
    with pytest.raises(InputError, match=r"row 3 \(sheet 'HL'\), column 'Hookload \[t\]'"):
        read_measured(path)
    ws.delete_rows(3)
    wb.save(path)
    assert read_measured(path).hookload == pytest.approx([50.0 * 9806.65])


def test_a_sound_fit_has_no_warnings():
    """Noisy (2 kN) pickup and slack-off points at every depth: a fit that means something, and says nothing
    more (the warnings below must not fire on good data)."""
    fit = calibrate(_case(), _measured(0.25, 0.35, 2e3), ("friction_cased", "friction_open"))
    assert fit.warnings == ()


def test_points_at_one_depth_warn_that_the_fit_says_little():
    """All points at one bit depth in the open hole: the audit's fit came out at its bound with an uncertainty
    larger than itself (0.000 ± 1.12) and no word; now both are said."""
    full = _measured(0.25, 0.35, 2e3, modes=("slackoff",))
    one = [len(full) - 1] * 3  # three slack-off readings at TD, heavier than even a frictionless string gives
    data = Measured(full.bit_depth[one], full.hookload[one] + np.array([600e3, 601e3, 599e3]),
                    ("slackoff",) * 3, (2, 3, 4))
    fit = calibrate(_case(), data)
    assert fit.values["friction_open"] == 0.0
    assert any("friction_open = 0.000 is at its bound" in w for w in fit.warnings), fit.warnings


def test_kn_numbers_under_a_klbf_header_warn_of_a_misfit():
    """Hookloads in kN read as klbf (4.45× too large): the model cannot follow them; the RMS residual is far
    above the data's scale and the fit says so (it exited 0 with 0.299 ± 1.52 and an RMS of 2.99 MN)."""
    good = _measured(0.25, 0.35, 2e3)
    data = Measured(good.bit_depth, good.hookload * 4.448, good.mode, good.rows)
    fit = calibrate(_case(), data)
    assert any("RMS residual" in w for w in fit.warnings), fit.warnings
