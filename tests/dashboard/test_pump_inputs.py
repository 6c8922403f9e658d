"""The Oscillator & operation tab's pump, bit and MWD inputs (dashboard/views/pump.py): what they put in the case,
what the pressure note then says, and how a bad value is refused."""
from __future__ import annotations

import json

import pytest

from dashboard.app import App
from engine.well.pressure import budget


@pytest.fixture
def app():
    return App()


def _note(app) -> str:
    return app.operation.pressure_note.object


def test_a_pump_limit_below_the_budget_is_a_red_warning_by_its_label_and_a_blank_removes_it(app):
    pump = app.operation.pump
    total_bar = budget(app.session.case).total / 1e5
    assert app.operation.pressure_note.styles == {}
    assert pump.type_text("max_pump_pressure", f"{total_bar * 0.8:.1f}")
    assert app.session.case.document["rig"]["max_pump_pressure"] == pytest.approx(total_bar * 0.8e5, rel=1e-3)
    note = _note(app)
    assert app.operation.pressure_note.styles.get("color") == "#c0392b"
    assert "Pump pressure limit" in note and "rig.max_pump_pressure" not in note, note
    assert pump.type_text("max_pump_pressure", "")
    assert "max_pump_pressure" not in (app.session.case.document.get("rig") or {})
    assert app.operation.pressure_note.styles == {}
    assert "pump limit" not in _note(app)


def test_nozzles_replace_the_typical_bit_and_are_saved_with_the_case(app):
    pump = app.operation.pump
    typical = budget(app.session.case)
    assert "and bit" in _note(app)  # no nozzles: the bit's drop is typical (3 x 14/32 in), and the note says so
    assert pump.type_list("bit.nozzles", "3x12")
    assert app.session.case.document["bit"]["nozzles"] == [12, 12, 12]
    assert pump.lists["bit.nozzles"].value == "12, 12, 12"
    assert "and bit" not in _note(app)
    assert budget(app.session.case).total > typical.total  # smaller nozzles than the typical bit's: more drop
    saved = json.loads(app.session.case_bytes())
    assert saved["bit"]["nozzles"] == [12, 12, 12]


def test_a_bad_nozzle_size_is_refused_by_its_label_and_the_previous_value_stays(app):
    pump = app.operation.pump
    assert pump.type_list("bit.nozzles", "3x14")
    before = app.session.case.key
    assert not pump.type_list("bit.nozzles", "3x4")
    alert = app.session.alert
    assert app.session.alert_kind == "danger"
    assert "Bit nozzles" in alert and "bit.nozzles" not in alert and "previous value" in alert, alert
    assert app.session.case.key == before
    assert pump.lists["bit.nozzles"].value == "14, 14, 14"
    # The total flow area and the nozzles exclude each other: refused by the labels, the nozzles kept.
    assert not pump.type_text("tfa", "0.5 in^2")
    assert "Bit total flow area" in app.session.alert and "bit.tfa" not in app.session.alert
    assert app.session.case.document["bit"] == {"nozzles": [14, 14, 14]}


def test_a_telemetry_band_around_the_tool_frequency_is_a_warning(app):
    pump = app.operation.pump
    f = app.session.case.oscillator.frequency
    assert pump.type_list("mwd.pulse_frequency_band", f"{0.5 * f:g}:{1.5 * f:g} Hz")
    assert app.session.case.document["mwd"]["pulse_frequency_band"] == pytest.approx([0.5 * f, 1.5 * f])
    assert app.operation.pressure_note.styles.get("color") == "#c0392b"
    assert "telemetry band" in _note(app)
    assert pump.type_list("mwd.pulse_frequency_band", "")
    assert "mwd" not in app.session.case.document or not app.session.case.document["mwd"]
    assert "telemetry band" not in _note(app)


def test_the_boxes_follow_the_unit_switch(app):
    pump = app.operation.pump
    assert pump.type_text("max_pump_pressure", "300")  # bar
    app.session.units = "field"
    box, unit = pump.field("max_pump_pressure")  # the box, and its unit beside it
    assert box.label == "Pump pressure limit" and unit.object == "psi"
    assert box.value == "4351"  # 300 bar in psi, by the psi rounding rule (whole psi)
    limit, unit = pump.field("placement_limit")
    assert unit.object == "ft" and limit.value == "246.1"  # the typical 75 m, shown in feet
    app.session.units = "si"
    assert unit.object == "m" and limit.value == "75"

