"""Default numerics against the converged answer (the accuracy the default mesh and run length promise), slow.

Converged = element 1 m, 120 s fixed duration averaged after 10 s (docs/benchmarks.md: the mesh is converged to < 0.1 %
below 4 m, and 110 s of averaging pins the mean to ~0.01 kN). The default numerics (element length from the
wavelength and the tool, accuracy-controlled run length) must put every DETF within 1 % or 0.3 kN of it
(whichever is larger) — on the study's placement sweep (75–450 m every 25 m at 26 kN, 18 Hz), at the
default tool settings (201 m, 20 kN, 15 Hz), and on a second, synthetic well.
"""
import sys

import numpy as np
import pytest

from engine import study
from engine.case import parse_case

from conftest import short_lateral_document

pytestmark = pytest.mark.slow

CONVERGED = {"numerics.element_length": 1.0, "numerics.duration": 120.0, "numerics.transient": 10.0}
PLACEMENTS = list(np.arange(75.0, 451.0, 25.0))


def within(default, converged):
    """The accuracy the defaults promise: within 1 % or 0.3 kN of the converged DETF."""
    return abs(default - converged) <= max(0.01 * abs(converged), 300.0)


def compare(case, key, values):
    fast = study.sweep(case, key, values)
    ref = study.sweep(case.with_values(CONVERGED), key, values)
    for v, d, r in zip(values, fast.table["detf_N"], ref.table["detf_N"]):
        print(f"{key}={v:g}: default {d / 1e3:.3f} kN, converged {r / 1e3:.3f} kN, "
              f"diff {(d - r) / 1e3:+.3f} kN")
    return fast, ref


def test_study_placement_sweep_within_tolerance_of_converged(study_case):
    """Every placement 75–450 m (26 kN, 18 Hz) with default numerics within 1 % or 0.3 kN of converged: on
    the machine's workers, and on one worker, where the tool runs share one mesh (the union of their tool
    nodes) and all but the first are warm started from it."""
    case = study_case.with_values({"oscillator.force_amplitude": 26e3, "oscillator.frequency": 18.0})
    fast, ref = compare(case, "oscillator.distance_from_bit", PLACEMENTS)
    bad = [(v, d, r) for v, d, r in zip(PLACEMENTS, fast.table["detf_N"], ref.table["detf_N"]) if not within(d, r)]
    assert not bad
    one = study.sweep(case, "oscillator.distance_from_bit", PLACEMENTS, workers=1)
    assert sum(n.startswith("warm started") for n in one.notes) == 1
    assert all(within(d, r) for d, r in zip(one.table["detf_N"], ref.table["detf_N"]))
    # The default run is the cheaper one, by far.
    assert fast.simulated_time < 0.5 * ref.simulated_time


def test_study_default_tool_within_tolerance_of_converged(study_case):
    """The study case's own tool settings (201 m, 20 kN, 15 Hz): DETF within 1 % or 0.3 kN of converged, and
    the numerical-error estimate (coarse companion runs) covers the actual distance to the converged answer
    beyond the sampling error (it is an honest bound, not an empty error bar)."""
    d = study.detf(study_case)
    r = study.detf(study_case.with_values(CONVERGED))
    print(f"default {d.value / 1e3:.3f} ± {d.error / 1e3:.3f} (sampling) ± {d.numerical_error / 1e3:.3f} "
          f"(numerical) kN in {d.simulated_time:.1f} s; converged {r.value / 1e3:.3f} kN")
    assert within(d.value, r.value)
    assert abs(d.value - r.value) <= d.numerical_error + 2 * d.error


def test_second_well_within_tolerance_of_converged(monkeypatch):
    """A synthetic short lateral (tests/conftest.py): placements 75–300 m, default numerics within 1 % or
    0.3 kN of converged; also with the placements in one batch (one worker), all but the first warm started."""
    case = parse_case(short_lateral_document())
    values = [75.0, 150.0, 225.0, 300.0]
    fast, ref = compare(case, "oscillator.distance_from_bit", values)
    assert all(within(d, r) for d, r in zip(fast.table["detf_N"], ref.table["detf_N"]))
    monkeypatch.setattr(sys.modules["engine.study.sweeps"], "WARM_BATCH_RUNS", 1)
    warm = study.sweep(case, "oscillator.distance_from_bit", values, workers=1)
    assert sum(n.startswith("warm started") for n in warm.notes) == 1
    assert all(within(d, r) for d, r in zip(warm.table["detf_N"], ref.table["detf_N"]))

