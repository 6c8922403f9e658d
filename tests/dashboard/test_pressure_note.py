"""The pressure note where the flow rate is set (the operation form): the standpipe pressure and the flow-rate
window, in the session's units, and red when a pump limit is passed."""
from dashboard.app import App
from dashboard.runs.cache import RESULTS


def test_the_note_follows_the_case_and_turns_red_beyond_the_pump_limit():
    """The study case: a note with the standpipe pressure in bar, not red. A 3000 psi pump (the budget is
    ~3300 psi) and the catalogue's 6¾ in tool: the note names the pump pressure limit by its label, shows the flow-rate window
    and is red; in field units the figures are in psi and gpm; a 6000 psi pump: no longer red."""
    RESULTS.clear()
    app = App()
    note = app.operation.pressure_note
    assert "Standpipe pressure" in note.object and "bar" in note.object and not note.styles
    assert app.session.update({"rig.max_pump_pressure": "3000 psi", "oscillator.catalogue": "osc-675"})
    assert "Pump pressure limit" in note.object and "keeps the tool in its range" in note.object
    assert "rig.max_pump_pressure" not in note.object  # the input's label, not the case file's key
    assert note.styles.get("color")
    app.session.units = "field"
    assert "psi" in note.object and "gpm" in note.object
    assert app.session.update({"rig.max_pump_pressure": "6000 psi"})
    assert not note.styles and "Warning" not in note.object


def test_the_mwd_limit_note_follows_the_setting():
    """With mwd.placement_limit 250 m the study's tool at 201 m is inside the limit: the yellow note names
    250 m (with the default 75 m it is outside: no note)."""
    RESULTS.clear()
    app = App()
    assert app.session.alert == ""
    assert app.session.update({"mwd.placement_limit": 250.0})
    assert app.session.alert_kind == "warning" and "inside the 250 m MWD limit" in app.session.alert
