"""A grid built from values as a user types them: the design map and the uncertainty study lay their cells
out by value, whatever the order of the values, and refuse a value given twice by name.

Typed as `--x 200,100,300,150` the map's x labels were sorted but its DETF values reshaped in the typed
order, so cell (100 m, 20 Hz) held the 200 m result and the best cell named another cell's value; with
`--x 100,100,200` it ended in 'internal error: cannot reshape'. Runs are short (3 s simulated, 8 m elements):
the point is which value lands in which cell, compared exactly with the same map typed in order.
"""
import numpy as np
import pytest

from conftest import STUDY_CASE
from engine.case import load_case
from engine.errors import InputError
from engine.study.designmap import design_map
from engine.study.uq import uncertainty
from support.cli import detf

QUICK = {"numerics.duration": 3.0, "numerics.transient": 1.0, "numerics.element_length": 8.0}
PLACEMENT, FREQUENCY = "oscillator.distance_from_bit", "oscillator.frequency"


@pytest.fixture(scope="module")
def quick_case():
    return load_case(STUDY_CASE).with_values(QUICK)


@pytest.fixture(scope="module")
def in_order(quick_case):
    return design_map(quick_case, PLACEMENT, [100.0, 150.0, 200.0, 300.0], FREQUENCY, [15.0, 20.0])


def test_map_typed_out_of_order_equals_the_map_typed_in_order(quick_case, in_order):
    """x typed 200,100,300,150 and y 20,15: the same axes (ascending), the same DETF in every cell, the same
    best cell and robust region as the map typed in order (each cell is the same run: exact equality)."""
    shuffled = design_map(quick_case, PLACEMENT, [200.0, 100.0, 300.0, 150.0], FREQUENCY, [20.0, 15.0])
    assert list(shuffled.x) == [100.0, 150.0, 200.0, 300.0] and list(shuffled.y) == [15.0, 20.0]
    assert np.array_equal(shuffled.detf, in_order.detf)
    assert np.array_equal(shuffled.detf_err, in_order.detf_err)
    assert shuffled.best == in_order.best and shuffled.robust == in_order.robust


def test_each_cell_holds_its_own_run(quick_case, in_order):
    """The cell (100 m, 20 Hz) of the map holds the DETF of a sweep of that one placement at 20 Hz."""
    from engine import study

    alone = study.sweep(quick_case.with_value(FREQUENCY, 20.0), PLACEMENT, [100.0, 150.0, 200.0, 300.0])
    row = alone.table.set_index("value")["detf_N"]
    j, i = list(in_order.x).index(100.0), list(in_order.y).index(20.0)
    assert in_order.detf[i, j] == pytest.approx(row[100.0], rel=1e-12)


@pytest.mark.parametrize("xs, ys, flag", [([100.0, 100.0, 200.0], [15.0, 20.0], "--x"),
                                          ([100.0, 200.0], [15.0, 15.0], "--y")])
def test_a_value_given_twice_is_refused_by_name(quick_case, xs, ys, flag):
    with pytest.raises(InputError, match=f"{flag} .*: the value .* is given twice"):
        design_map(quick_case, PLACEMENT, xs, FREQUENCY, ys)


def test_cli_map_with_a_repeated_value_exits_2_with_one_line():
    r = detf("map", STUDY_CASE, "--x", f"{PLACEMENT}=100,100,200", "--y", f"{FREQUENCY}=15Hz,20Hz",
             *[a for k, v in QUICK.items() for a in ("--set", f"{k}={v}")])
    assert r.returncode == 2, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("detf: error: --x oscillator.distance_from_bit: the value 100 (SI) is given twice")
    assert "internal error" not in r.stderr


def test_uncertainty_lays_out_its_placements_by_value(quick_case):
    """The uncertainty study's placements typed out of order come back ascending, each with its own band,
    equal to the study typed in order (same seed: the same samples)."""
    vary = {"hole.friction_open": (0.25, 0.40)}
    a = uncertainty(quick_case, vary, 2, PLACEMENT, [150.0, 75.0, 100.0], seed=3)
    b = uncertainty(quick_case, vary, 2, PLACEMENT, [75.0, 100.0, 150.0], seed=3)
    assert list(a.values) == [75.0, 100.0, 150.0]
    assert np.array_equal(a.detf, b.detf) and np.array_equal(a.p10, b.p10)
    assert a.recommendation == b.recommendation


@pytest.mark.parametrize("seed", range(5))
def test_robust_region_follows_its_rule_in_words(seed):
    """The rule as `ROBUST_RULE` words it, applied by brute force to a random 4 × 10 grid (every cell allowed):
    the highest minimum over each cell's clipped 3 × 3 neighbourhood, among the cells off the edge. Where the
    best such minimum over ALL cells is on the edge, the words must say edge cells are passed over (they did
    not: on a 10 × 4 grid the manual's rule picked another cell)."""
    from engine.study.designmap import ROBUST_RULE, robust_region

    rng = np.random.default_rng(seed)
    detf = rng.normal(30e3, 3e3, (4, 10))
    window = np.array([[detf[max(0, i - 1):i + 2, max(0, j - 1):j + 2].min() for j in range(10)]
                       for i in range(4)])
    inside = window[1:-1, 1:-1]
    i, j = np.unravel_index(int(np.argmax(inside)), inside.shape)
    assert robust_region(detf, np.ones_like(detf, dtype=bool))[:2] == (i + 1, j + 1)
    assert "off the grid's edge" in ROBUST_RULE
