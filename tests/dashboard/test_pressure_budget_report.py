"""The standpipe pressure budget in the report and the exports (issue 20, item 5), without a browser: the table
(surface lines, string bore, tool, motor, bit nozzles, annulus, total against the pump's limit) and the bar chart
in the report, the budget as CSV / PNG / SVG / HTML, the pump, flow-rate and MWD warnings in the report, in the
session's display units; a list of tools gets a row per tool.
"""
from __future__ import annotations

import re

import pandas as pd
import pytest

from dashboard import budget, exports
from dashboard import units as U
from dashboard.app import App
from engine.well.pressure import Budget, Term
from engine.well.pressure import budget as engine_budget


@pytest.fixture
def app():
    return App()


def _section(page: str) -> str:
    start = page.index("<h2>Pressure budget")
    return page[start:page.index("<section>", start)]


def _cells(section: str) -> dict:
    rows = re.findall(r"<tr><td>(?:<b>)?([^<]+)(?:</b>)?</td><td class='num'>(?:<b>)?([^<]+)(?:</b>)?</td>", section)
    # "String bore (5 sections)" -> "String bore": the part, without its count of sections
    return {re.sub(r" \(\d+ sections\)$", "", name): float(v.replace(",", "")) for name, v in rows}


@pytest.mark.parametrize("system", ["si", "field"])
def test_the_report_carries_the_budget_table_and_bar_chart_in_display_units(app, system):
    """Each part of the engine's budget is a row in the display unit (bar / psi), the bore and annulus sections
    summed, the rows add up to the total, the total is the engine's, and a bar chart (SVG) sits in the section."""
    s = app.session
    s.units = system
    b = engine_budget(s.case)
    section = _section(exports.report_html(s).decode())
    cells = _cells(section)
    assert set(cells) == {"Surface lines", "String bore", "Tool (mean drop)", "Bit nozzles", "Annulus",
                          "Total (standpipe)"}
    f = U.factor("pump_pressure", system)
    assert cells["Total (standpipe)"] == pytest.approx(b.total * f, abs=0.6)
    for part, kind in (("String bore", "bore"), ("Annulus", "annulus"), ("Bit nozzles", "bit")):
        assert cells[part] == pytest.approx(b.by_kind()[kind] * f, abs=0.6), part
    parts = sum(v for k, v in cells.items() if not k.startswith("Total"))
    assert parts == pytest.approx(cells["Total (standpipe)"], abs=len(cells) * 0.6)
    assert f"Δp ({U.label('pump_pressure', system)})" in section and "<svg" in section
    assert "Pump pressure limit</td><td colspan='2'>none given" in section
    if system == "field":
        assert not re.search(r"\d (bar|L/s|mm)\b", section.split("<svg")[0]), section


def test_the_report_warns_of_the_pump_limit_the_flow_rate_and_the_mwd_band(app):
    """A pump limit below the standpipe pressure, a flow rate above the pumps' rate and a tool frequency in the
    MWD's telemetry band are each a red warning in the report's budget, in field units when the session is."""
    s = app.session
    assert s.update({"rig.max_pump_pressure": "2000 psi", "rig.max_flow_rate": "400 gpm",
                     "mwd.pulse_frequency_band": "10:20"}), s.alert
    s.units = "field"
    section = _section(exports.report_html(s).decode())
    warnings = re.findall(r"<p class='stale'>Warning: ([^<]+)</p>", section)
    assert any("above the pump pressure limit 2000 psi" in w for w in warnings), warnings
    assert any("flow rate 476 gpm is above the pump flow-rate limit 400 gpm" in w for w in warnings), warnings
    assert any("telemetry band 10–20 Hz" in w for w in warnings), warnings
    assert "ABOVE the limit" in section
    assert s.update({"rig.max_pump_pressure": "5000 psi", "rig.max_flow_rate": "800 gpm",
                     "mwd.pulse_frequency_band": "0.5:3"}), s.alert
    section = _section(exports.report_html(s).decode())
    assert "Warning:" not in section and "No pump, flow-rate or MWD warning." in section
    assert re.search(r"Pump pressure limit</td><td colspan='2'>5000 psi — \d+ % of it", section)


def test_the_budget_exports_as_csv_png_svg_and_html(app):
    """The budget's CSV has every term the engine computed plus the total and the pump limit (when given), in
    display units, no blank cell (the terms add up to the total); PNG, SVG and HTML are the bar chart with the
    pump limit's line."""
    s = app.session
    assert s.update({"rig.max_pump_pressure": "3000 psi"}), s.alert
    s.units = "field"
    b = engine_budget(s.case)
    frame = pd.read_csv(pd.io.common.BytesIO(exports.export("pressure", "csv", s)))
    col = "pressure drop (psi)"
    terms = frame[~frame["part"].isin(["Total", "Pump limit"])]
    assert len(terms) == len(b.terms)
    assert terms[col].sum() == pytest.approx(frame.loc[frame["part"] == "Total", col].item(), rel=1e-9)
    assert frame.loc[frame["part"] == "Total", col].item() == pytest.approx(b.total / 6894.757293168, rel=1e-9)
    assert frame.loc[frame["part"] == "Pump limit", col].item() == pytest.approx(3000, rel=1e-9)
    assert frame.notna().all().all() and terms["term"].str.contains(r"\d ft$").sum() >= 3  # sections' lengths
    assert exports.export("pressure", "png", s).startswith(b"\x89PNG")
    svg = exports.export("pressure", "svg", s).decode()
    assert "Pressure drop (psi)" in svg and "pump limit 3000 psi" in svg
    assert exports.export("pressure", "html", s).startswith(b"<!DOCTYPE html>")
    assert exports.filename("pressure", "csv", s).startswith("detf_pressure_")
    assert s.update({"rig.max_pump_pressure": None}), s.alert
    assert "Pump limit" not in exports.export("pressure", "csv", s).decode()


def test_a_list_of_tools_gets_a_row_per_tool():
    """The table is written for a set of tools: two tool terms are two rows, each its own drop, beside the
    summed bore and annulus sections."""
    terms = (Term("surface", "surface lines", 1e5), Term("bore", "DP bore", 2e5), Term("tool", "lower tool", 3e5),
             Term("bore", "HWDP bore", 1e5), Term("tool", "upper tool", 4e5), Term("bit", "bit", 5e5),
             Term("annulus", "annulus a", 1e5), Term("annulus", "annulus b", 2e5))
    rows = budget.parts(Budget(0.03, terms))
    assert [(name, p) for name, _, p, _ in rows] == [
        ("Surface lines", 1e5), ("String bore", 3e5), ("Tool 1 (mean drop)", 3e5), ("Tool 2 (mean drop)", 4e5),
        ("Bit nozzles", 5e5), ("Annulus", 3e5)]
    assert rows[1][3] == "2 sections" and rows[2][3] == "lower tool"


def test_the_oscillator_and_operation_tab_exports_the_budget(app):
    """Under the pressure note where the flow rate is set, an Export bar gives the budget (CSV term by term,
    or its bar chart), in the session's units."""
    view = app.operation
    bar = view.pressure_export
    layout = view.__panel__()
    assert any(obj is bar.download for obj in layout.select(type(bar.download)))
    bar.fmt = "csv"
    app.session.units = "field"
    text = bar._bytes().getvalue().decode()
    assert text.splitlines()[0].startswith("part,term,pressure drop (psi)") and "\nTotal," in text
    assert bar.download.filename.startswith("detf_pressure_") and bar.download.filename.endswith(".csv")


def test_the_two_tool_study_case_has_a_row_and_a_warning_per_tool():
    """data/cases/study_two_tools.json (the study's tool twice): the report's table has Tool 1 and Tool 2, each
    the one-tool case's drop; the CSV two tool rows; an MWD band at the tools' 15 Hz warns once per tool."""
    from conftest import REPO, STUDY_CASE
    from engine.case import load_case

    one = load_case(STUDY_CASE)
    two = load_case(REPO / "data" / "cases" / "study_two_tools.json")
    single = [p for _, kind, p, _ in budget.parts(engine_budget(one)) if kind == "tool"]
    rows = [(name, p) for name, kind, p, _ in budget.parts(engine_budget(two)) if kind == "tool"]
    assert [name for name, _ in rows] == ["Tool 1 (mean drop)", "Tool 2 (mean drop)"]
    assert [p for _, p in rows] == pytest.approx(single * 2, rel=1e-12)
    assert (budget.frame(two, "si")["part"] == "Tool (mean drop)").sum() == 2
    banded = two.with_value("mwd.pulse_frequency_band", [14, 16])
    assert len([w for w in budget.warnings(banded) if "telemetry band" in w]) == 2
