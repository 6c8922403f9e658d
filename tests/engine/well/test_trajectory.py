"""Rung 1 of the validation ladder: survey maths (minimum curvature, arc interpolation, validation)."""
import numpy as np
import pandas as pd
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from engine.errors import InputError
from engine.well.trajectory import Survey, minimum_curvature, tangent, wrap_azimuth_difference

from conftest import DATA


def test_straight_vertical_hole_tvd_equals_md():
    """A vertical hole: TVD = MD at every station and in between, no horizontal departure (exact to 1e-9 m)."""
    tr = minimum_curvature(Survey([0, 500, 1234.5], [0, 0, 0], [0, 0, 0]))
    np.testing.assert_allclose(tr.positions[:, 2], tr.md, atol=1e-9)
    pos, tan, curv = tr.at(np.linspace(0, 1234.5, 37))
    np.testing.assert_allclose(pos[:, 2], np.linspace(0, 1234.5, 37), atol=1e-9)
    np.testing.assert_allclose(pos[:, :2], 0, atol=1e-9)
    np.testing.assert_allclose(curv, 0, atol=1e-12)


def test_quarter_circle_of_known_radius():
    """Build from vertical to horizontal over MD πR/2: the end is R down and R across; every interpolated
    point lies on the circle (centre R across from the kick-off), the tangent is perpendicular to the radius
    and the curvature is 1/R. Exact geometry, so the tolerance is round-off (1e-9 relative)."""
    R, kop = 286.479, 1000.0
    tr = minimum_curvature(Survey([0, kop, kop + np.pi / 2 * R], [0, 0, 90], [45, 45, 45]))
    a = np.radians(45)
    np.testing.assert_allclose(tr.positions[-1], [R * np.cos(a), R * np.sin(a), kop + R], rtol=1e-9)
    s = kop + np.linspace(0, np.pi / 2 * R, 50)
    pos, tan, curv = tr.at(s)
    centre = np.array([R * np.cos(a), R * np.sin(a), kop])
    np.testing.assert_allclose(np.linalg.norm(pos - centre, axis=1), R, rtol=1e-9)
    np.testing.assert_allclose(np.einsum("ij,ij->i", pos - centre, tan), 0, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(curv, axis=1), 1 / R, rtol=1e-9)
    # Inclination along the arc rises linearly with MD (constant build rate), not linearly in inc/azi blends.
    inc = np.degrees(np.arccos(tan[:, 2]))
    np.testing.assert_allclose(inc, np.linspace(0, 90, 50), atol=1e-7)


def test_published_reference_well_positions():
    """A real well's planning-package export (tests/data/reference_wells): our TVD matches its minimum-curvature
    TVD to 1e-6 ft and our DLS its DLS to 1e-6 °/100 ft. Its northing/easting are *grid* coordinates, which carry
    the projection's scale factor; after fitting that one factor (expected ≈ 0.9996–1.0004 for UTM-like grids)
    the residual horizontal position error must be below 1 cm."""
    d = pd.read_csv(DATA / "reference_wells" / "well10_head.csv").to_numpy()
    tr = minimum_curvature(Survey(d[:, 0] * 0.3048, d[:, 1], d[:, 2]))
    np.testing.assert_allclose(tr.positions[:, 2] / 0.3048, d[:, 3], atol=1e-6)
    np.testing.assert_allclose(np.degrees(tr.dls) * 30.48, d[1:, 4], atol=1e-6)
    grid = np.column_stack([d[:, 5] - d[0, 5], d[:, 6] - d[0, 6]])
    ours = tr.positions[:, :2]
    scale = np.sum(grid * ours) / np.sum(ours * ours)
    assert 0.9995 < scale < 1.0005
    assert np.max(np.linalg.norm(grid - scale * ours, axis=1)) < 0.01


def test_azimuth_through_north_is_a_short_turn():
    """359° -> 1° at 90° inclination is a 2° turn: dogleg 2°, and the midpoint azimuth is 0°, not 180°."""
    tr = minimum_curvature(Survey([0, 100, 200], [90, 90, 90], [359, 359, 1]))
    assert np.degrees(tr.dogleg[1]) == pytest.approx(2.0, abs=1e-9)
    _, tan, _ = tr.at([150.0])
    azi = np.degrees(np.arctan2(tan[0, 1], tan[0, 0])) % 360
    assert min(azi, 360 - azi) < 1e-9
    np.testing.assert_allclose(wrap_azimuth_difference([2 - 358, 358 - 2, 180, -180]), [4, -4, 180, 180])


def test_tie_in_and_extrapolation_are_reported():
    """A survey starting at 300 m gets a vertical tie-in to MD 0; a bit below the last station extends the last
    tangent (straight line) — both said in the notes."""
    tr = minimum_curvature(Survey([300, 600], [0, 30], [10, 10]), bit_depth=700)
    assert tr.md[0] == 0
    assert any("tied in" in n for n in tr.notes)
    assert any("extended" in n for n in tr.notes)
    pos, tan, curv = tr.at([650.0, 700.0])
    np.testing.assert_allclose(pos[1] - pos[0], 50 * tr.tangents[-1], atol=1e-9)
    np.testing.assert_allclose(curv, 0)


@pytest.mark.parametrize("md,inc,azi,match", [
    ([0, 100, 100], [0, 1, 2], [0, 0, 0], "row 3: MD 100 m is not greater"),
    ([0, 100, 50], [0, 1, 2], [0, 0, 0], "row 3"),
    ([0, 100, 200], [0, 181, 2], [0, 0, 0], "row 2: inclination 181"),
    ([0, 100, 200], [0, -1, 2], [0, 0, 0], "row 2: inclination -1"),
    ([0, 100, 200], [0, np.nan, 2], [0, 0, 0], "row 2: inclination is not a finite"),
    ([0], [0], [0], "at least two stations"),
    ([0, "x"], [0, 1], [0, 1], "not numeric"),
])
def test_bad_surveys_are_refused_naming_the_row(md, inc, azi, match):
    """Each invalid survey raises InputError whose message names the row and the reason."""
    with pytest.raises(InputError, match=match):
        Survey(md, inc, azi)


def test_hole_turning_back_is_refused():
    """Opposite tangents at two stations (0° then 180°) admit no unique arc: refused, naming the row."""
    with pytest.raises(InputError, match="survey row 3: the hole turns back"):
        minimum_curvature(Survey([0, 100, 200], [0, 0, 180], [0, 0, 0]))


def test_dls_beyond_sane_limit_warns():
    """A 30°/30 m dogleg is almost surely a typo: the trajectory is still computed but a note says so."""
    tr = minimum_curvature(Survey([0, 100, 130], [0, 0, 30], [0, 0, 0]))
    assert any("dogleg severity" in n and "130" in n for n in tr.notes)


@st.composite
def surveys(draw):
    n = draw(st.integers(2, 12))
    steps = draw(st.lists(st.floats(1.0, 300.0), min_size=n - 1, max_size=n - 1))
    md = np.concatenate([[0.0], np.cumsum(steps)])
    inc = np.array(draw(st.lists(st.floats(0.0, 180.0), min_size=n, max_size=n)))
    azi = np.array(draw(st.lists(st.floats(0.0, 359.999), min_size=n, max_size=n)))
    return md, inc, azi


@settings(max_examples=60, deadline=None)
@given(surveys())
def test_geometry_invariants(sv):
    """For any survey: tangents are unit vectors; the chord between stations is never longer than the MD
    step; interpolated positions hit the stations; the arc's curvature magnitude is dogleg/ΔMD."""
    md, inc, azi = sv
    t = tangent(np.radians(inc), np.radians(azi))
    assume(np.all(np.einsum("ij,ij->i", t[1:], t[:-1]) > -0.9999))  # reversals are refused (own test)
    tr = minimum_curvature(Survey(md, inc, azi))
    np.testing.assert_allclose(np.linalg.norm(tr.tangents, axis=1), 1, rtol=1e-12)
    chord = np.linalg.norm(np.diff(tr.positions, axis=0), axis=1)
    assert np.all(chord <= np.diff(md) * (1 + 1e-9))
    pos, tan, curv = tr.at(md[:-1])
    np.testing.assert_allclose(pos, tr.positions[:-1], atol=1e-6 * md[-1])
    mid = 0.5 * (md[1:] + md[:-1])
    _, _, curv = tr.at(mid)
    keep = tr.dogleg < np.radians(170)  # near-reversals make sin(β) tiny; curvature there is ill-conditioned
    np.testing.assert_allclose(np.linalg.norm(curv, axis=1)[keep], (tr.dogleg / np.diff(md))[keep],
                               rtol=1e-6, atol=1e-12)
