"""The Torque & drag tab in field units and plots that fit their data (issue 21, items 5 and 6), without a
browser: the bit-depth step box and the fit's RMS follow the SI/field switch, the tab's texts carry no SI
figure in field mode, the buckling plot's force range holds the critical loads over the whole string with its
legend outside the axes, and the profile plots' MD range follows the bit after it moves."""
from __future__ import annotations

import re

import holoviews as hv
import numpy as np
import pytest
from bokeh.document import Document

from dashboard.app import App
from dashboard.units import shown


@pytest.fixture
def app():
    return App()


def test_the_step_box_follows_the_unit_switch_and_a_typed_step_is_read_in_its_unit(app):
    view = app.torque_drag
    box = view.step_box
    assert box.label == "Bit-depth step (m)" and box.value == 100.0
    app.session.units = "field"
    assert box.label == "Bit-depth step (ft)" and box.value == 328.1  # 100 m, by the length's rule (0.1 ft)
    assert view.step == 100.0  # showing it in ft does not change it
    box.value = 500.0  # ft
    assert view.step == pytest.approx(152.4)
    app.session.units = "si"
    assert box.label == "Bit-depth step (m)" and box.value == 152.4


def _fit(view):
    view.step = 500.0
    assert view.draw()
    chart = view.chart
    deep = chart[(chart["friction_open"] == 0.3) & (chart["bit_depth"] > 2500)]
    rows = ["Bit depth (m),Hookload (kN),Mode"]
    rows += [f"{float(r['bit_depth'])!r},{float(r[m]) / 1e3 * 1.01!r},{m}" for _, r in deep.iterrows()
             for m in ("pickup", "slackoff")]  # 1 % off the curve: a residual to show
    assert view.load_measured(("\n".join(rows) + "\n").encode(), "rig.csv")
    assert view.calibrate()
    return view.fit


def test_the_fit_rms_is_shown_in_the_display_unit_and_again_on_a_unit_switch(app):
    view = app.torque_drag
    fit = _fit(view)
    assert fit.rms > 100.0  # N: a residual worth showing
    words = lambda: view.fit_text.object.replace("\\", "")  # noqa: E731  (shown as text: markdown escaped)
    assert f"RMS residual {shown(fit.rms, 'force', 'si')} over" in words()
    app.session.units = "field"
    text = words()
    assert f"RMS residual {shown(fit.rms, 'force', 'field')} over" in text and "klbf" in text, text
    assert " kN" not in text


def test_the_tab_texts_carry_no_si_figure_in_field_units(app):
    """Field mode, the string locked up (helical contact on, 150 kN): the buckled intervals, the margin, the
    lock-up limits (the engine's reason for a lock-up quotes its MD in m: re-shown in ft) and the buckling
    plot's title are in ft and klbf."""
    from dataclasses import replace

    view = app.torque_drag
    assert app.session.update({"numerics.helical_contact": True, "drilling.wob": 150e3}), app.session.alert
    assert view.lockup(blocking=True)
    limits, on, off = view.limits
    view.limits = (replace(limits, max_reason="lock-up at MD 1420 m"), on, off)  # the engine's words for one
    app.session.units = "field"
    text = view.summary.object
    assert re.findall(r"\d (?:m|kN)\b", text) == [], text
    assert "lock-up at MD 4658.8 ft" in text and " klbf" in text, text
    title = view._profile_obj().opts.get("plot").kwargs["title"]
    assert app.session.profile.locked and "LOCK-UP at" in title
    assert re.findall(r"\d (?:m|kN)\b", title) == [] and "klbf" in title and " ft" in title, title


def test_the_buckling_range_holds_the_critical_loads_and_the_legend_covers_no_curve(app):
    """The study case's lateral: −F_h reaches about −1963 kN while the tension spans −275…519 kN; the y range
    holds both (it was the tension's only), and the legend sits below the axes, not on them."""
    td = app.session.profile
    fig = hv.render(app.torque_drag._profile_obj())
    lows = [np.nanmin(td.tension), np.nanmin(-td.sinusoidal_load), np.nanmin(-td.helical_load)]
    assert fig.y_range.start <= min(lows) / 1e3 and fig.y_range.end >= np.nanmax(td.tension) / 1e3
    assert fig.y_range.start > 1.2 * min(lows) / 1e3  # fitted to the data, not arbitrarily wide
    legends = [type(r).__name__ for r in fig.center]
    assert "Legend" not in legends and any(type(r).__name__ == "Legend" for r in fig.below + fig.right)


def _x_ends(root):
    """The right end of every figure's MD (x) range in a rendered pane."""
    from bokeh.models import Range1d

    return [m.end for m in root.select({"type": Range1d}) if getattr(m, "end", None) is not None]


@pytest.mark.parametrize("tab", ["profile", "torque_drag"])
def test_the_profile_md_range_follows_the_bit_after_it_moves(app, tab):
    """Rendered (live figures), the bit moved 4134 → 2691 m: the static profile's and the buckling plot's MD
    axes end at 2691 m (the linked layout kept 0–4134 m before)."""
    view = getattr(app, tab)
    root = view.__panel__().get_root(Document())
    assert 4134.0 in _x_ends(root)
    assert app.session.update({"bit_depth": 2691.0}), app.session.alert
    ends = _x_ends(root)
    assert 2691.0 in ends and 4134.0 not in ends, ends


def test_a_fit_warning_quotes_its_forces_in_the_display_unit(app):
    """Hookloads a third above any curve (a wrong unit, say): the fit warns that its RMS residual is a large
    share of the measured hookload. The engine words it in kN; in field units the tab and the message say klbf."""
    view = app.torque_drag
    view.step = 500.0
    assert view.draw()
    chart = view.chart
    deep = chart[(chart["friction_open"] == 0.3) & (chart["bit_depth"] > 2500)]
    rows = ["Bit depth (m),Hookload (kN),Mode"]
    rows += [f"{float(r['bit_depth'])!r},{float(r[m]) / 1e3 * (1.6 if m == 'pickup' else 0.7)!r},{m}"
             for _, r in deep.iterrows() for m in ("pickup", "slackoff")]
    assert view.load_measured(("\n".join(rows) + "\n").encode(), "rig.csv")
    app.session.units = "field"
    assert view.calibrate()
    assert any("RMS residual" in w and " kN" in w for w in view.fit.warnings), view.fit.warnings  # the engine's
    text = view.fit_text.object.replace("\\", "")
    assert "Warning: the RMS residual" in text and " kN" not in text and "klbf" in text, text
    assert app.session.alert.startswith("Fitted, but:") and " kN" not in app.session.alert, app.session.alert
    app.session.units = "si"
    assert " kN" in view.fit_text.object
