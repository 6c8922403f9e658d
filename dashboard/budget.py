"""The standpipe pressure budget for the well plan's report and exports, in display units: the parts (surface
lines, string bore, each tool's mean drop, motor, bit nozzles, annulus) against the pump's limit as a table, a bar
chart and CSV, with the warnings (pump pressure and flow-rate limits, the flow-rate window, the MWD's telemetry
band and placement limit) in the driller's words.

The numbers are the engine's (`engine.well.pressure.budget`, `detf pressure`; each formula's source is there);
this module only groups and words them. Tools are listed one row each (kind "tool" in the budget), so a string
with several tools gets a row per tool.
"""
from __future__ import annotations

import re

import pandas as pd

from dashboard import units as U
from dashboard.sentences import for_driller

P = "pump_pressure"
PSI = 6894.757293168  # Pa (the engine's own figure, engine.well.pressure.PSI)
# The budget's parts in the mud's order, as the report names them (a kind the engine adds later keeps its own).
PARTS = {"surface": "Surface lines", "bore": "String bore", "tool": "Tool (mean drop)", "motor": "Mud motor",
         "bit": "Bit nozzles", "annulus": "Annulus"}


def of(case):
    """The case's budget at its flow rate (engine.well.pressure.Budget); InputError when it cannot be made."""
    from engine.well.pressure import budget

    return budget(case)


def parts(b) -> list[tuple[str, str, float, str]]:
    """(part, kind, Pa, what it is) in the mud's order: the bore and annulus sections summed, each tool a row
    of its own ("Tool 1 (mean drop)", … when there are several), every other term as the engine gives it."""
    tools = [t for t in b.terms if t.kind == "tool"]
    out, summed = [], {}
    for t in b.terms:
        if t.kind in ("bore", "annulus"):
            if t.kind not in summed:
                summed[t.kind] = len(out)
                out.append([PARTS[t.kind], t.kind, 0.0, 0])
            row = out[summed[t.kind]]
            row[2] += t.pressure
            row[3] += 1
            continue
        name = PARTS.get(t.kind, t.label)
        if t.kind == "tool" and len(tools) > 1:
            name = f"Tool {tools.index(t) + 1} (mean drop)"
        out.append([name, t.kind, t.pressure, t.label])
    return [(name, kind, p, f"{what} sections" if isinstance(what, int) else what) for name, kind, p, what in out]


_BAR_PSI = re.compile(r"(\d[\d,]*(?:\.\d+)?) bar \((\d[\d,]*(?:\.\d+)?) psi\)")  # the engine gives both
_AREA_MM2 = re.compile(r"(\d[\d,]*(?:\.\d+)?) mm²")
_PAIR_MM = re.compile(r"(\d[\d,]*(?:\.\d+)?) × (\d[\d,]*(?:\.\d+)?) mm\b")
_MM = re.compile(r"(\d[\d,]*(?:\.\d+)?) mm\b")
_M = re.compile(r"(\d[\d,]*(?:\.\d+)?) m\b")
_LPS = re.compile(r"(\d[\d,]*(?:\.\d+)?) L/s\b")


def in_display(text: str, system: str) -> str:
    """An engine sentence or label (worded in SI: m, mm, L/s, 'bar (psi)') in the display units of `system`,
    each number by its quantity's rounding rule, and the case keys as the inputs' labels."""
    num = lambda m, i=1: float(m.group(i).replace(",", ""))  # noqa: E731
    if system != "si":
        text = _BAR_PSI.sub(lambda m: U.shown(num(m, 2) * PSI, P, system), text)
        text = _AREA_MM2.sub(lambda m: U.shown(num(m) * 1e-6, "area", system), text)
        text = _PAIR_MM.sub(lambda m: f"{U.shown(num(m) / 1e3, 'diameter', system).split()[0]} × "
                                      f"{U.shown(num(m, 2) / 1e3, 'diameter', system)}", text)
        text = _MM.sub(lambda m: U.shown(num(m) / 1e3, "diameter", system), text)
        text = _M.sub(lambda m: U.shown(num(m), "length", system), text)
        text = _LPS.sub(lambda m: U.shown(num(m) / 1e3, "flow_rate", system), text)
    else:
        text = _BAR_PSI.sub(lambda m: U.shown(num(m) * 1e5, P, system), text)
    return for_driller(text)


def window(case) -> dict:
    """The flow-rate window (engine.well.pressure.flow_window: the tool's range and the pump's limits)."""
    from engine.well.pressure import flow_window

    return flow_window(case)


def window_text(win: dict, system: str) -> str:
    """'Flow rate that keeps the tool in its range and the pump within its limits: 400 to 446 gpm (upper end:
    Pump pressure limit)', '' when neither the tool nor the pump bounds it."""
    if win["high"] is None and win["tool_min"] is None:
        return ""
    high = "no upper limit" if win["high"] is None else U.shown(win["high"], "flow_rate", system)
    text = (f"Flow rate that keeps the tool in its range and the pump within its limits: "
            f"{U.shown(win['low'], 'flow_rate', system)} to {high}")
    if win["limits"]["high"]:
        text += f" (upper end: {win['limits']['high']})"
    return for_driller(text + ".")


def warnings(case, b=None, win=None, system: str = "si") -> list[str]:
    """What the driller must know about the hydraulics, in `system`'s units and the inputs' labels: the
    standpipe pressure above the pump's limit, the flow rate above the pumps' rate, no flow rate inside the
    tool's range and the pump's limits, the tool's pulses in the MWD's telemetry band, the tool too near the
    bit or below the MWD (the engine's sentences, `in_display`)."""
    from engine.well import mwd
    from engine.well.pressure import window_warnings

    b = b or of(case)
    out = []
    if b.max_pump_pressure is not None and b.total > b.max_pump_pressure:
        out.append(f"standpipe pressure {U.shown(b.total, P, system)} at {U.shown(b.flow_rate, 'flow_rate', system)} "
                   f"is above the pump pressure limit {U.shown(b.max_pump_pressure, P, system)}: lower the flow rate, "
                   "or choose a tool, motor or nozzles with less pressure drop")
    if b.max_flow_rate is not None and b.flow_rate > b.max_flow_rate * (1 + 1e-12):
        out.append(f"flow rate {U.shown(b.flow_rate, 'flow_rate', system)} is above the pump flow-rate limit "
                   f"{U.shown(b.max_flow_rate, 'flow_rate', system)}")
    out += [in_display(w, system) for w in window_warnings(win or window(case)) + mwd.mwd_warnings(case)]
    return out


def frame(case, system: str) -> pd.DataFrame:
    """The budget as CSV rows, in display units, no blank cell: every term the engine computed (each bore and
    annulus section with its length, each tool), its share of the total, flow regime ('lumped' for the tool,
    motor and bit), whether its figure is typical, and its source; then the total and, when the case gives
    one, the pump's limit (its share: the limit as a percentage of the total)."""
    b = of(case)
    total = b.total
    p_col = U.with_unit("pressure drop", P, system)
    rows = []
    for t in b.terms:
        term = in_display(t.label, system)
        if t.length is not None and t.kind in ("bore", "annulus", "surface"):
            term += f", {U.shown(t.length, 'length', system)}"
        rows.append({"part": PARTS.get(t.kind, t.kind), "term": term, p_col: U.to_display(t.pressure, P, system),
                     "share of total (%)": 100.0 * t.pressure / total if total else 0.0,
                     "regime": t.regime or "lumped", "typical figure": "yes" if t.typical else "no",
                     "source": t.source or "engine.well.pressure"})
    rows.append({"part": "Total", "term": f"standpipe pressure at {U.shown(b.flow_rate, 'flow_rate', system)}",
                 p_col: U.to_display(total, P, system), "share of total (%)": 100.0, "regime": "sum",
                 "typical figure": "yes" if any(t.typical for t in b.terms) else "no",
                 "source": "sum of the terms"})
    if b.max_pump_pressure is not None:
        rows.append({"part": "Pump limit", "term": "Pump pressure limit", p_col: U.to_display(b.max_pump_pressure, P,
                                                                                             system),
                     "share of total (%)": 100.0 * b.max_pump_pressure / total if total else 0.0,
                     "regime": "limit", "typical figure": "no", "source": "the case (rig.max_pump_pressure)"})
    return pd.DataFrame(rows)


def plot(case, system: str, backend: str = "bokeh", fig_inches=(10, 3.4)):
    """A bar chart of the budget's parts and the total (display units), the pump's limit as a red line when the
    case gives one. A HoloViews object for the page's exports (PNG/SVG via matplotlib, HTML via bokeh);
    `fig_inches` sizes the matplotlib figure (the report's is smaller)."""
    import holoviews as hv

    b = of(case)
    unit = U.label(P, system)
    rows = [(name, U.to_display(p, P, system)) for name, _, p, _ in parts(b)]
    rows.append(("Total (standpipe)", U.to_display(b.total, P, system)))
    bars = hv.Bars(rows, kdims=[hv.Dimension("part", label="Part")],
                   vdims=[hv.Dimension("dp", label="Pressure drop", unit=unit)])
    title = (f"Standpipe pressure budget at {U.shown(b.flow_rate, 'flow_rate', system)}: "
             f"{U.shown(b.total, P, system)}")
    top = max(v for _, v in rows)
    size = ({"fig_inches": fig_inches, "aspect": fig_inches[0] / fig_inches[1] * 0.85} if backend == "matplotlib"
            else {"height": 340, "responsive": True})
    if b.max_pump_pressure is not None:
        top = max(top, U.to_display(b.max_pump_pressure, P, system))
        title += f" (pump limit {U.shown(b.max_pump_pressure, P, system)}, red line)"
    bars = bars.opts(color="#7570b3", ylim=(0, 1.12 * top), title=title, backend=backend, **size,
                     **({} if backend == "matplotlib" else {"tools": ["hover"]}))
    if b.max_pump_pressure is None:
        return bars
    line = hv.HLine(U.to_display(b.max_pump_pressure, P, system)).opts(
        color="#c0392b", backend=backend, **({"linewidth": 2} if backend == "matplotlib" else {"line_width": 2}))
    return (bars * line).opts(title=title, backend=backend, **size)


def notes(case, system: str) -> list[str]:
    """What the budget assumes and leaves out (for the report's notes), in `system`'s units; [] when it cannot
    be made (the budget's section says why)."""
    from engine.errors import InputError

    try:
        return [f"Pressure budget: {in_display(n, system)}" for n in of(case).notes]
    except InputError:
        return []


def report_html(case, system: str, figure) -> str:
    """The report's pressure-budget section: the warnings in red, the table (part, pressure drop, share) with the
    total against the pump's limit beside the bar chart (`figure(obj)` inlines it as SVG), and the flow-rate
    window. What the budget leaves out goes to the report's notes (`notes`)."""
    import html

    from engine.errors import InputError

    esc = html.escape
    try:
        b = of(case)
    except InputError as exc:
        return (f"<section><h2>Pressure budget</h2><p class='stale'>Not computed: {esc(for_driller(str(exc)))}</p>"
                "</section>")
    total = b.total
    unit = U.label(P, system)
    # Each part's detail (its sections, the tool's source) is in the CSV export: short rows keep the report short.
    rows = "".join(f"<tr><td>{esc(name)}{esc(f' ({what})') if what.endswith(' sections') else ''}</td>"
                   f"<td class='num'>{esc(U.shown(p, P, system).split()[0])}</td>"
                   f"<td class='num'>{100 * p / total if total else 0:.0f} %</td></tr>" for name, _, p, what in parts(b))
    limit = ("none given (not checked)" if b.max_pump_pressure is None else
             f"{U.shown(b.max_pump_pressure, P, system)} — "
             + ("ABOVE the limit" if total > b.max_pump_pressure else
                f"{100 * total / b.max_pump_pressure:.0f} % of it"))
    rows += (f"<tr><td><b>Total (standpipe)</b></td><td class='num'><b>{esc(U.shown(total, P, system).split()[0])}"
             f"</b></td><td class='num'>100 %</td></tr>"
             f"<tr><td>Pump pressure limit</td><td colspan='2'>{esc(limit)}</td></tr>")
    try:
        win = window(case)
        found, advice = warnings(case, b, win, system), window_text(win, system)
    except InputError as exc:
        found, advice = [for_driller(f"the flow-rate window was not computed: {exc}")], ""
    warn = "".join(f"<p class='stale'>Warning: {esc(w)}.</p>" for w in found)
    # Table and chart side by side: the report stays on as few A4 pages as before the budget came in.
    return (f"<section><h2>Pressure budget (standpipe, {esc(U.shown(b.flow_rate, 'flow_rate', system))})</h2>"
            f"{warn or '<p>No pump, flow-rate or MWD warning.</p>'}<div class='cols'>"
            f"<table class='budget'><tr><th>part</th><th class='num'>Δp ({esc(unit)})</th><th class='num'>share</th>"
            f"</tr>{rows}</table>"
            f"<div class='budget-fig'>{figure(plot(case, system, 'matplotlib', fig_inches=(6.5, 2.4)))}</div>"
            f"</div><p class='muted'>{esc((advice + ' What the budget leaves out: see the notes.').strip())}</p>"
            "</section>")
