"""The Torque & drag tab's work runs on the tab's own runner (a compute slot, progress, Cancel), without a
browser: a chart beyond the limit is refused by its box's name before anything starts, progress names the bit
depths, Cancel stops a chart within a bit depth and keeps the previous one, and a result computed for a case the
user has since changed is not shown."""
from __future__ import annotations

import numpy as np
import pytest

from dashboard.app import App
from engine.limits import MAX_BROOMSTICK_POINTS
from engine.td import broomstick


@pytest.fixture(scope="module")
def app():
    return App()


def test_a_chart_beyond_the_limit_is_refused_by_name_before_it_starts(app):
    view = app.torque_drag
    view.step = 100.0
    view.frictions = ", ".join(f"{f:.3f}" for f in np.linspace(0.1, 0.7, 60))
    assert not view.draw()
    assert app.session.alert.startswith("Broomstick not drawn: open-hole friction factors: 60 friction factor(s) x "
                                        f"42 bit depths is 2,520 points")
    assert f"the limit is {MAX_BROOMSTICK_POINTS:,}" in app.session.alert
    assert not view.runner.running and view.chart is None


def test_progress_names_the_bit_depths_and_cancel_stops_the_chart(app, monkeypatch):
    view = app.torque_drag
    view.step, view.frictions = 1000.0, "0.2, 0.3"
    assert view.draw()
    first = view.chart
    assert view.runner.status.startswith("Done in")
    statuses, calls = [], []
    real = broomstick.soft_string

    def counted(*args, **kwargs):  # the user presses Cancel during the fourth hookload
        calls.append(1)
        statuses.append(view.runner.status)
        if len(calls) == 4:
            view.runner.cancel()
        return real(*args, **kwargs)
    monkeypatch.setattr(broomstick, "soft_string", counted)
    view.runner._last_post = 0.0  # the progress post is throttled (0.15 s): let the first one through
    view.frictions = "0.2, 0.3, 0.4"
    assert not view.draw()
    assert len(calls) == 6  # the bit depth under way finishes its three modes, then nothing more
    assert any("1 of 15 bit depths (3 friction factors x 5)" in s for s in statuses), statuses
    assert view.runner.status == "Run cancelled: previous results kept."
    assert view.chart is first


def test_a_result_for_a_case_changed_meanwhile_is_not_shown(app):
    view = app.torque_drag
    case = app.session.case
    view.show({"chart": "a chart of another case"}, case.with_value("hole.friction_open", 0.31))
    assert view.chart is not None and not isinstance(view.chart, str)
    assert "The case changed while the torque & drag ran" in app.session.alert


def test_a_fit_result_replaces_only_the_fitted_curve_on_the_page(app):
    """Applying a fit's result (on the event loop) sends its fitted curve, not the broomstick's unchanged curves
    again (21 factors x 3 modes were regrouped and re-sent: the slow round trip at the end of a 200-depth fit);
    a unit switch still redraws everything."""
    view = app.torque_drag
    view.step, view.frictions = 1000.0, "0.2, 0.3"
    assert view.draw()
    chart = view.chart
    rows = ["Bit depth (m),Hookload (kN),Mode"] + [
        f"{float(r['bit_depth'])!r},{float(r['pickup']) / 1e3!r},pickup"
        for _, r in chart[chart["friction_open"] == 0.3].iterrows()]
    assert view.load_measured(("\n".join(rows) + "\n").encode(), "rig.csv")
    fig = view.broom_fig
    curves = {m: src.data for m, src in fig.curves.items()}
    measured = {m: src.data for m, src in fig.measured.items()}
    fitted = {m: src.data for m, src in fig.fitted.items()}
    assert view.calibrate()
    assert all(fig.curves[m].data is curves[m] for m in curves)  # the chart: not sent again
    assert all(fig.measured[m].data is measured[m] for m in measured)
    assert all(fig.fitted[m].data is not fitted[m] and len(fig.fitted[m].data["x"]) for m in fitted)
    app.session.units = "field"
    assert all(fig.curves[m].data is not curves[m] for m in curves)
    app.session.units = "si"
