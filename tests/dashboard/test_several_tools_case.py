"""Opening a case with several tools in the dashboard, which runs one tool."""
from __future__ import annotations

from conftest import REPO
from dashboard.app import App


def test_a_case_with_several_tools_is_refused_with_where_to_run_it():
    """The dashboard runs one tool: a case file with an `oscillators` list is refused by what it has and where
    the set runs (the command line; a pair of one tool on the Design map tab), and the study case stays."""
    app = App()
    before = app.session.case.key
    data = (REPO / "data" / "cases" / "study_two_tools.json").read_bytes()
    assert not app.session.load_case_bytes(data, "study_two_tools.json")
    alert = app.session.alert
    assert "2 tools" in alert and "detf simulate" in alert and "no oscillator block" not in alert, alert
    assert app.session.case.key == before
