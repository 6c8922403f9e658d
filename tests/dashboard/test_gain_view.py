"""The dashboard's tool picker and its 'where the gain comes from' tab, driven without a server."""
import pytest

from dashboard.runs.jobs import run_detf
from dashboard.app import App


def test_catalogue_pick_makes_the_tool_follow_the_flow_rate():
    """Picking the 6¾" tool (the only one that fits the 8½" hole) drops the explicit frequency and force:
    they follow mud.flow_rate (×1.4 flow → ×1.4 frequency); picking 'none' keeps the tool as it runs, as
    explicit values."""
    app = App()
    o = app.oscillator
    assert list(o.tool_pick.options.values()) == ["", "osc-675"]
    o.tool_pick.value = "osc-675"
    case = app.session.case
    assert case.tool.catalogue == "osc-675" and "hydraulics" in case.tool.sources["frequency"]
    f0 = case.oscillator.frequency
    assert app.session.update({"mud.flow_rate": 1.4 * case.mud.flow_rate})
    assert app.session.case.oscillator.frequency == pytest.approx(1.4 * f0)
    assert o.frequency == pytest.approx(1.4 * f0)
    o.tool_pick.value = ""
    assert app.session.case.tool.catalogue is None
    assert app.session.case.oscillator.frequency == pytest.approx(1.4 * f0)


def test_gain_tab_shows_the_budget_after_a_detf_run():
    app = App()
    assert app.gain.gain() is None and app.gain.text.object == ""
    app.session.update({"numerics.duration": 6.0, "numerics.transient": 2.0})
    d = run_detf(app.session.case)
    app.session.set_result("detf", d, app.session.case)
    g = app.gain.gain()
    assert g is not None and g.budget["balance_N"] == pytest.approx(d.value, rel=1e-6)
    assert "friction freed along the string" in app.gain.text.object
    assert "joint 22" in app.gain.text.object
