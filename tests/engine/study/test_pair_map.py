"""The two-tool map (`designmap.pair_map`): the DETF of a pair over (the lower tool's distance from the bit) ×
(the spacing to the upper tool), its best and robust cells, and the ¼λ / ½λ spacing lines."""
import copy

import numpy as np
import pytest

from engine import study
from engine.case import parse_case
from engine.errors import InputError
from engine.study.designmap import SPACING, pair_map, spacing_lines


@pytest.fixture(scope="module")
def pair_case(study_case):
    """The study case (3 s fixed runs) with a second, identical tool 450 m from the bit."""
    case = study_case.with_values({"numerics.duration": 3.0, "numerics.transient": 1.0})
    doc = copy.deepcopy(case.document)
    tool = doc.pop("oscillator")
    doc["oscillators"] = [dict(tool, distance_from_bit=450.0), tool]  # the lower tool listed second
    return parse_case(doc)


@pytest.fixture(scope="module")
def small_map(pair_case):
    return pair_map(pair_case, [50.0, 150.0, 250.0], [60.0, 120.0, 180.0])


def test_each_cell_is_the_detf_of_the_pair_placed_there(pair_case, small_map):
    """Cell (spacing 60 m, lower tool 250 m) is the DETF of the case with the lower tool (listed second:
    oscillators.1) at 250 m and the upper at 310 m, as `study.detf` makes it (to 1e-9: the same runs in
    another batch); the axes are named by the lower tool's key and SPACING, rows are spacings."""
    m = small_map
    assert m.x_key == "oscillators.1.distance_from_bit" and m.y_key == SPACING and m.detf.shape == (3, 3)
    cell = pair_case.with_values({"oscillators.1.distance_from_bit": 250.0, "oscillators.0.distance_from_bit": 310.0})
    assert m.detf[0, 2] == pytest.approx(study.detf(cell).value, rel=1e-9)
    assert len({round(v) for v in m.detf.ravel()}) == 9  # every cell its own run


def test_best_and_robust_cells_keep_the_lower_tool_off_the_mwd(pair_case, small_map):
    """The lower tool at 50 m is closer than the 75 m placement limit: no recommendation names it; the robust
    cell is the grid's only inner one, 150 m × 120 m. With mwd.placement_limit 200 m only the 250 m column is
    allowed: both cells are in it (the robust one taken from the edge, no inner cell being allowed)."""
    m = small_map
    assert m.best["x"] >= 75.0 and m.best["detf_N"] == m.detf[:, 1:].max()
    assert (m.robust["x"], m.robust["y"]) == (150.0, 120.0)
    assert m.robust["region_min_N"] == m.detf.min()
    far = pair_map(pair_case.with_value("mwd.placement_limit", 200.0), [50.0, 150.0, 250.0], [60.0, 120.0, 180.0])
    assert far.best["x"] == far.robust["x"] == 250.0
    assert far.best["detf_N"] == far.detf[:, 2].max()


def test_spacing_lines_are_quarter_and_half_wavelengths_of_the_pipe_above(pair_case):
    """Above a lower tool at 150 m the string is 5" DP for 2 km: the lines are odd ¼λ and whole ½λ of its own
    wave speed sqrt(EA / m) at the tools' 15 Hz, to 1e-9."""
    lines = spacing_lines(pair_case, 150.0, 700.0)
    c = pair_case.string[1].wave_speed
    lam = c / 15.0
    assert lines["quarter_m"] == pytest.approx([(2 * n - 1) * lam / 4 for n in range(1, 6)], rel=1e-9)  # to 673 m
    assert lines["half_m"] == pytest.approx([n * lam / 2 for n in range(1, 5)], rel=1e-9)  # to 598 m
    assert lines["wavelength_m"] == pytest.approx(lam, rel=1e-9)


def test_a_pair_map_is_refused_by_name(pair_case, study_case):
    with pytest.raises(InputError, match=r"^--y spacing: 5 m is shorter than the lower tool \(8 m\)"):
        pair_map(pair_case, [100.0, 200.0], [5.0, 50.0])
    with pytest.raises(InputError, match=r"^map spacing: needs a case with two tools"):
        pair_map(study_case, [100.0, 200.0], [50.0, 100.0])
