"""The dashboard's Torque & drag tab without a browser: buckling profile, broomstick, upload → fit → use.

The engine's tests judge the physics; these check that the tab shows the engine's answers, exports them,
refuses a bad file naming the line (keeping the previous data) and puts the fitted factors into the case.
"""
from __future__ import annotations

import holoviews as hv
import pytest

from dashboard.app import App


@pytest.fixture(scope="module")
def app():
    return App()


def _kinds(obj):
    return [type(el).__name__ for el in obj]


def test_buckling_profile_shows_the_study_case_intervals(app):
    """The study case's profile shades its helical interval (a red VSpan), draws −F_s and −F_h and marks the
    bit and the oscillator; the summary names the interval."""
    obj = app.torque_drag._profile_obj()
    assert isinstance(obj, hv.Overlay)
    assert "VSpan" in _kinds(obj) and _kinds(obj).count("VLine") >= 3
    labels = [el.label for el in obj]
    assert "helical buckling load (compression)" in labels and "sinusoidal buckling load (compression)" in labels
    assert "helical from 1773 to 2449 m" in app.torque_drag.summary.object


def test_broomstick_upload_fit_and_use(app):
    """Draw the broomstick at μ 0.2/0.3/0.4; upload hookloads made from the chart's μ = 0.3 curve (kN);
    Fit recovers 0.3; 'Use these friction factors' sets it in the case. A bad upload is refused naming the
    line, and the previous points stay."""
    view = app.torque_drag
    view.step = 500.0
    assert view.draw(), app.session.alert
    chart = view.chart
    deep = chart[(chart["friction_open"] == 0.3) & (chart["bit_depth"] > 2500)]
    rows = ["Bit depth (m),Hookload (kN),Mode"]
    rows += [f"{float(r['bit_depth'])!r},{float(r[m]) / 1e3!r},{m}" for _, r in deep.iterrows()
             for m in ("pickup", "slackoff")]
    assert view.load_measured(("\n".join(rows) + "\n").encode(), "rig.csv")
    n = len(view.measured)
    assert not view.load_measured(b"Bit depth (m),Hookload (kN),Mode\n3000,12x,PU\n", "bad.csv")
    assert "line 2" in app.session.alert and len(view.measured) == n
    assert view.calibrate(), app.session.alert
    assert view.fit.values["friction_open"] == pytest.approx(0.3, abs=1e-3)
    assert "Scatter" in _kinds(view._broom_obj())
    assert view.use_fit()
    assert app.session.case.hole.friction_open == pytest.approx(view.fit.values["friction_open"])
    assert view.chart is not None and set(view.chart["friction_open"]) == {0.2, 0.3, 0.4}


def test_td_exports(app):
    """Each plot of the tab exports as PNG (headless matplotlib) and CSV with units in the column names."""
    view = app.torque_drag
    png = view.export("buckling", "png")
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    csv = view.export("buckling", "csv").decode()
    assert csv.splitlines()[0].startswith("MD (m),tension (kN),sinusoidal buckling load (kN)")
    if view.chart is None:
        view.step = 1000.0
        view.draw()
    assert view.export("broomstick", "svg").lstrip().startswith(b"<")


def test_lockup_limits_name_both_limits_and_what_helical_contact_would_change(app):
    """Lock-up limits (a job on the tab's runner): the summary names the highest reachable WOB and the WOB where
    dWOB/dS falls below 0.1, and, the study's helical contact being off, both with it on and by how much — the
    engine's own figures (engine.td.wob_transfer.lockup_limits)."""
    from dashboard.units import shown
    from engine.td import wob_transfer

    view = app.torque_drag
    assert "press *Lock-up limits*" in view.summary.object
    assert view.lockup(blocking=True)
    expected = wob_transfer.lockup_limits(app.session.case)
    text = view.summary.object
    kn = lambda v: shown(v, "force", "si")  # noqa: E731  (the force's rounding rule, kN to 0.01)
    assert f"highest reachable WOB {kn(expected.wob_max)}" in text
    assert f"falls below 0.1 (a project choice) {kn(expected.wob_practical)}" in text
    on = expected.with_helical
    d = on.wob_max - expected.wob_max
    assert f"highest reachable WOB {kn(on.wob_max)} ({'+' if d >= 0 else ''}{kn(d)})" in text
    assert f"from {kn(on.wob_practical)}" in text and "hookload " in text
