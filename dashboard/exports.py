"""Exports for the well plan, as bytes (no server, no browser): each plot as PNG, SVG and standalone HTML,
the data behind it as CSV (display units, units in the column names), and a printable one-page report.

PNG and SVG are drawn by HoloViews' matplotlib backend (headless, Agg); HTML by the bokeh backend with the
JavaScript inlined and no link to a CDN (`standalone_html`), so the file opens offline. `figure(name, session)`
builds the plot a name stands for from a session (anything with `case`, `units`, `trajectory`, `profile`,
`detf`, `placement`, `sweep`).
"""
from __future__ import annotations

import datetime as _dt
import html
import io
import re
import threading
import warnings

import numpy as np
import pandas as pd

from dashboard import budget, tools
from dashboard import units as U
from dashboard.plots.results import placement, static_profile, sweep_curve, wob_series
from dashboard.plots.well import string_diagram, trajectory_frame, trajectory_plots
from dashboard.runs.queue import LOOP_BEAT
from dashboard.sentences import geometry_assumed, human, recommendation, recommended_words, shown_value
from dashboard.state import QUANTITIES, value_of
from engine import csvsafe
from engine.errors import InputError
from engine.wording import err_text, number

PLOTS = {"wob": "WOB time series", "placement": "DETF vs placement", "sweep": "DETF vs parameter",
         "profile": "Static profile", "trajectory": "Trajectory", "string": "String diagram",
         "pressure": "Pressure budget"}
FORMATS = ("png", "svg", "html", "csv")
_MPL_LOCK = threading.Lock()  # matplotlib's font cache and HoloViews' renderer state are shared


# Plot -> the session's result it draws (a results export is refused while the inputs differ from its run).
RESULT_OF = {"wob": "detf", "placement": "placement", "sweep": "sweep"}


def _need(result, what):
    if result is None:
        raise InputError(f"no {what} yet: press Run first")
    return result


def stale_words(session, names=("detf", "placement", "sweep")) -> str:
    """'' if the session's results `names` belong to the inputs on screen, else what changed since their run:
    'the inputs changed since this run (Slide WOB (target) 13.49 → 16 klbf)'."""
    changes = session.stale_changes(names) if hasattr(session, "stale_changes") else []
    return f"the inputs changed since this run ({'; '.join(changes)})" if changes else ""


def _fresh(session, name: str) -> None:
    """Refuse a results export whose run was made for other inputs, saying what changed and what to do."""
    if name in RESULT_OF and getattr(session, RESULT_OF[name], None) is not None:
        words = stale_words(session, (RESULT_OF[name],))
        if words:
            raise InputError(f"{words}: press Run to bring the {PLOTS[name]} up to date, or put the inputs "
                             "back as they were")


def figure(name: str, session, backend: str = "bokeh"):
    """The HoloViews object of plot `name` (one of PLOTS) for the session's current results."""
    system, case = session.units, session.case
    if name == "wob":
        return wob_series(_need(session.detf, "WOB comparison"), system, backend,
                          transient=case.numerics.transient)
    if name == "placement":
        return placement(_need(session.placement, "placement sweep"), system, backend,
                         current=case.oscillator.distance_from_bit)
    if name == "sweep":
        return sweep_curve(_need(session.sweep, "parameter sweep"), system, backend)
    if name == "profile":
        td, c = _profile_of(session)
        return static_profile(td, system, backend, casing_shoe=c.hole.casing_shoe,
                              tool_md=tools.marks(c, "md"))
    if name == "trajectory":
        plan, section, dls = trajectory_plots(session.trajectory, system, backend,
                                              azimuth=getattr(session, "vs_azimuth", None),
                                              bit_depth=case.bit_depth)
        layout = (plan + section + dls).cols(3)
        return layout.opts(**({"sublabel_format": "", "fig_inches": (12, 3.6), "backend": "matplotlib"}
                              if backend == "matplotlib" else {"backend": "bokeh"}))
    if name == "string":
        from engine import study
        return string_diagram(study.segments_of(case, True), system, backend,
                              tools.marks(case))
    if name == "pressure":
        return budget.plot(case, system, backend)
    raise InputError(f"unknown plot {name!r} (one of {', '.join(PLOTS)})")


def _profile_of(session):
    """(static profile, the case it belongs to) of the session's current case: computed now if the session's
    own is still on its way (an export must not mix a profile with another case's marker)."""
    from engine import study

    case = session.case
    c = getattr(session, "profile_case", None) or case
    if c.key == case.key or session.profile is None:
        return session.profile, c
    return study.torque_drag(case), case


def load_matplotlib():
    """Ready HoloViews' matplotlib backend (headless, Agg) with bokeh kept as the current backend. Call it before
    building a figure for a PNG or SVG export: the figure's matplotlib options must exist by then."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import holoviews as hv
    import holoviews.plotting.mpl  # noqa: F401

    hv.Store.set_current_backend("bokeh")  # importing the mpl plotting must not switch the app's backend


def render(obj, fmt: str) -> bytes:
    """PNG / SVG (matplotlib) or standalone HTML (bokeh, inline JS) bytes of a HoloViews object."""
    import holoviews as hv

    # Off the loop (common.OffLoop) this holds Python's GIL for seconds (matplotlib is mostly Python): between
    # figures it lets the server's event loop catch up first when that is behind (runs.queue.LoopBeat).
    LOOP_BEAT.give_way()
    buf = io.BytesIO()
    if fmt in ("png", "svg"):
        with _MPL_LOCK, warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # matplotlib's notes on span colours
            load_matplotlib()
            hv.save(obj, buf, fmt=fmt, backend="matplotlib", **({"dpi": 150} if fmt == "png" else {}))
    elif fmt == "html":
        return standalone_html(obj)
    else:
        raise InputError(f"unknown image format {fmt!r}")
    return buf.getvalue()


def standalone_html(obj, title: str = "DETF plot") -> bytes:
    """A standalone HTML page of a HoloViews object that needs no network: the bokeh figure with BokehJS
    inlined. Not `hv.save(..., fmt="html")` nor bokeh's `file_html`: with Panel imported both add Panel's CSS
    (loading.css, themes, bootstrap) and scripts (es-module-shims, MathJax) linked from CDNs or the server's
    /static route, which fail in a file opened on a rig site. A plot is plain bokeh models, so BokehJS core
    (with WebGL) is all it needs."""
    import holoviews as hv
    from bokeh.embed import components
    from bokeh.resources import Resources

    model = hv.render(obj, backend="bokeh")
    script, div = components(model)
    js = "\n".join(f"<script>{code}</script>" for code in
                   Resources(mode="inline", components=["bokeh", "bokeh-gl"]).js_raw)
    page = (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>\n"
            f"<style>html, body {{ margin: 0; padding: 8px; font-family: sans-serif; }}</style>\n{js}\n{script}\n"
            f"</head><body>\n{div}\n</body></html>\n")
    return page.encode()


def export(name: str, fmt: str, session) -> bytes:
    """Bytes of plot `name` in `fmt` (png, svg, html, csv); a results plot only while its run matches the inputs."""
    _fresh(session, name)
    if fmt == "csv":
        return csv_bytes(data_frame(name, session))
    if fmt in ("png", "svg"):
        load_matplotlib()
        return render(figure(name, session, "matplotlib"), fmt)
    if fmt == "html":
        return render(figure(name, session, "bokeh"), fmt)
    raise InputError(f"unknown export format {fmt!r} (one of {', '.join(FORMATS)})")


def csv_bytes(frame: pd.DataFrame) -> bytes:
    """`frame` as CSV bytes (UTF-8, no index), text cells that start like a spreadsheet formula quoted
    (`engine.csvsafe`: a component named '=HYPERLINK(...)' must open as text). Every CSV export of the
    dashboard should come through here."""
    return csvsafe.to_csv(frame).encode()


def filename(name: str, fmt: str, session) -> str:
    stem = re.sub(r"[^A-Za-z0-9]+", "_", session.case.name).strip("_")[:40] or "case"
    return f"detf_{name}_{stem}.{fmt}"


# ------------------------------------------------------------------------------------------------ data
def _col(text, dim, system):
    return U.with_unit(text, dim, system)


def data_frame(name: str, session) -> pd.DataFrame:
    """The data behind plot `name`, in display units, with the units in the column names."""
    s = session.units
    if name == "wob":
        d = _need(session.detf, "WOB comparison")
        f = U.factor("force", s)
        n = min(len(d.tool.time), len(d.baseline.time))
        return pd.DataFrame({"time (s)": d.tool.time[:n], _col("WOB with tool", "force", s): d.tool.wob[:n] * f,
                             _col("WOB without tool", "force", s): d.baseline.wob[:n] * f})
    if name in ("placement", "sweep"):
        sw = _need(session.placement if name == "placement" else session.sweep, name.replace("sweep", "parameter sweep"))
        text, dim, _ = QUANTITIES[sw.key]
        t = sw.table
        out = {_col(text, dim, s): U.to_display(t["value"].to_numpy(), dim, s)}
        if "series" in t:
            st, sd, _ = QUANTITIES[sw.series_key]
            out[_col(st, sd, s)] = U.to_display(t["series"].to_numpy(), sd, s)
        f = U.factor("force", s)
        out.update({_col("DETF", "force", s): t["detf_N"] * f, _col("DETF standard error", "force", s): t["detf_err_N"] * f,
                    _col("mean WOB with tool", "force", s): t["wob_tool_N"] * f,
                    _col("mean WOB without tool", "force", s): t["wob_baseline_N"] * f,
                    _col("ROP with tool", "speed", s): t["rop_tool_m_s"] * U.factor("speed", s),
                    _col("ROP without tool", "speed", s): t["rop_baseline_m_s"] * U.factor("speed", s)})
        return pd.DataFrame(out)
    if name == "profile":
        td = _profile_of(session)[0]
        return pd.DataFrame({_col("MD", "length", s): td.md * U.factor("length", s),
                             _col("tension", "force", s): td.tension * U.factor("force", s),
                             _col("contact force", "force_per_length", s): td.contact * U.factor("force_per_length", s),
                             _col("friction force", "force_per_length", s): td.friction * U.factor("force_per_length", s),
                             "inclination (deg)": np.degrees(td.inc)})
    if name == "trajectory":
        return trajectory_frame(session.trajectory, s, getattr(session, "vs_azimuth", None))
    if name == "string":
        return string_frame(session.case, s)
    if name == "pressure":
        return budget.frame(session.case, s)
    raise InputError(f"unknown plot {name!r} (one of {', '.join(PLOTS)})")


def string_frame(case, system: str) -> pd.DataFrame:
    """The laid-out string with the tool in place, from the bit up."""
    from engine import study

    rows = []
    g = 9.80665
    for seg in study.segments_of(case, True):
        c = seg.component
        rows.append({"component": c.name, "kind": c.kind,
                     _col("from bit", "length", system): U.to_display(seg.bottom, "length", system),
                     _col("to", "length", system): U.to_display(seg.top, "length", system),
                     _col("length", "length", system): U.to_display(seg.length, "length", system),
                     _col("OD", "diameter", system): U.to_display(c.od, "diameter", system),
                     _col("ID", "diameter", system): U.to_display(c.id, "diameter", system),
                     _col("linear mass", "linear_mass", system): U.to_display(c.linear_mass, "linear_mass", system),
                     _col("weight in air", "force", system): U.to_display(c.linear_mass * seg.length * g, "force",
                                                                          system)})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------------------------ report
def _svg_inline(obj) -> str:
    svg = render(obj, "svg").decode()
    svg = re.sub(r"<\?xml[^>]*\?>", "", svg)
    svg = re.sub(r"<!DOCTYPE[^>]*>", "", svg)
    # Scale with the page: drop the fixed size, keep the viewBox.
    svg = re.sub(r'(<svg[^>]*?)\swidth="[^"]*"\s+height="[^"]*"', r"\1", svg, count=1)
    return svg.strip()


# What an input left blank means (the engine's defaults), for the report's case table.
BLANK = {"numerics.damping": "from mud", "numerics.element_length": "auto (λ/80 at the tool's frequency)",
         "numerics.duration": "accuracy-controlled", "numerics.transient": "detected (MSER)",
         "rig.max_pump_pressure": "not checked", "rig.max_flow_rate": "not checked",
         "bit.tfa": "from the nozzles (none given: typical 3 × 14/32 in)", "mwd.distance_from_bit": "not given"}


def _fmt(v, dim, system, key=""):
    """An input as the case table shows it: as its box does (`sentences.shown_value`, the quantity's one
    rounding rule: 10.43 ppg, 555 gpm), 'from mud' and the like for a blank."""
    if v is None:
        return BLANK.get(key, "default")
    return shown_value(v, dim, system, key)


# The string table's columns (string_frame) -> their display dimension, for the rounding rule of each.
STRING_DIMS = {"from bit": "length", "to": "length", "length": "length", "OD": "diameter", "ID": "diameter",
               "linear mass": "linear_mass", "weight in air": "force"}


def _cell(v, column: str, system: str) -> str:
    """A string-table cell for people: by its quantity's rounding rule (pipe sizes to 3 decimals in inches,
    0.1 mm in SI; lengths to 0.1 ft or m), thousands separated, never an exponent."""
    if isinstance(v, str):
        return v
    dim = STRING_DIMS.get(column.split(" (")[0])
    places = None if dim is None else U.decimals(dim, system)
    return human(v) if places is None else number(v, places)


REPORT_CSS = """
@page { size: A4; margin: 12mm; }
body { font-family: -apple-system, Segoe UI, Helvetica, Arial, sans-serif; font-size: 10pt; color: #222;
       max-width: 186mm; margin: 0 auto; padding: 6mm; }
h1 { font-size: 15pt; margin: 0 0 2mm; } h2 { font-size: 11.5pt; margin: 4mm 0 1.5mm; border-bottom: 1px solid #ccc; }
.muted { color: #777; } .rec { background: #f2f0f7; border-left: 4px solid #7570b3; padding: 2mm 3mm; }
.rec span { font-size: 9.5pt; }
table { border-collapse: collapse; font-size: 8.5pt; } td, th { padding: 0.5mm 1.6mm; border-bottom: 1px solid #eee;
        text-align: left; vertical-align: top; } td.num, th.num { text-align: right; }
.header td:first-child { color: #555; padding-right: 4mm; }
.cols { display: flex; gap: 6mm; } .figure { break-inside: avoid; page-break-inside: avoid; }
.figure svg { width: 100%; height: auto; max-height: 64mm; display: block; }
.budget-fig { flex: 0 0 58%; } .budget-fig svg { max-height: 42mm; }
h2 { break-after: avoid; page-break-after: avoid; } tr { break-inside: avoid; }
/* Sections may break between their parts (a figure never): a section kept whole left half pages empty. */
.notes li { font-size: 8pt; color: #555; }
.stale { background: #fdecea; border: 2px solid #c0392b; color: #8e1b10; padding: 2mm 3mm; font-weight: bold; }
.stale-mark { display: none; }
@media print { .pagebreak { break-before: page; } body { padding: 0; max-width: none; }
  /* A fixed element prints on every page: a page torn off the report still says it is stale. */
  .stale-mark { display: block; position: fixed; top: 0; left: 0; right: 0; text-align: center;
                font-size: 8.5pt; color: #c0392b; font-weight: bold; } body.stale-report { padding-top: 6mm; } }
"""


def _figure(obj) -> str:
    return f"<div class='figure'>{_svg_inline(obj)}</div>"


def _tool_and_td_html(session, calibration=None) -> str:
    """The report's tool and torque & drag sections: the tool as it runs (catalogue name, flow rate, frequency,
    force, pulse and mean pressure drop) and the static slack-off at the target WOB (hookload with the bit at
    its depth, the smallest margin to helical buckling or lock-up, buckled intervals), with the friction
    factors and, when `calibration` (engine.td.calibrate.Calibration) is given, the fit they came from."""
    esc, s, case = html.escape, session.units, session.case
    t = case.tool
    rows = [("Tool", t.catalogue_name if t is not None and t.catalogue_name else "as given (no catalogue tool)")]
    if t is not None:
        rows += [("Flow rate", U.shown(case.mud.flow_rate, "flow_rate", s)),
                 ("Runs at", f"{U.shown(t.frequency, 'frequency', s)}, {U.shown(t.force_amplitude, 'force', s)}")]
        if t.pressure_drop is not None:
            rows.append(("Pulse (peak to peak)", U.shown(t.pressure_drop, "pump_pressure", s)))
        if t.mean_pressure_drop is not None:
            rows.append(("Mean pressure drop across the tool", U.shown(t.mean_pressure_drop, "pump_pressure", s)))
    else:
        rows.append(("Runs at", f"{U.shown(case.oscillator.frequency, 'frequency', s)}, "
                                f"{U.shown(case.oscillator.force_amplitude, 'force', s)}"))
    td, _ = _profile_of(session)
    td_rows = [("Friction (cased / open hole)", f"{case.hole.friction_cased:.3f} / {case.hole.friction_open:.3f}")]
    if calibration is not None:
        fit = ", ".join(f"μ {k.replace('friction_', '')} {v:.3f} ± {calibration.errors[k]:.3f}"
                        for k, v in calibration.values.items())
        td_rows.append(("Fitted from measured hookloads", f"{fit} (RMS {U.shown(calibration.rms, 'force', s)}, "
                                                          f"{len(calibration.residual)} points)"))
    if td is not None:
        td_rows.append((f"Hookload, slack-off at the target WOB (bit at MD {U.shown(case.bit_depth, 'length', s)})",
                        "lock-up: the string does not reach the bit" if td.locked else U.shown(td.hookload, "force", s)))
        if td.helical_load is not None:
            margin = td.helical_margin
            td_rows.append(("Smallest margin to helical buckling",
                            "none (lock-up)" if td.locked or not np.isfinite(margin) else
                            U.shown(margin, "force", s) + (" (below zero: helically buckled)" if margin < 0 else "")))
            spans = [f"{state} MD {U.shown(a, 'length', s)}–{U.shown(b, 'length', s)}" for a, b, state in td.intervals]
            td_rows.append(("Buckled intervals", "; ".join(spans) or "none"))
    table = lambda rs: "".join(f"<tr><td>{esc(a)}</td><td>{esc(b)}</td></tr>" for a, b in rs)  # noqa: E731
    td_html = f"<section><h2>Torque &amp; drag (static, soft string)</h2><table>{table(td_rows)}</table></section>"
    if tools.count(case) > 1:  # several tools: a row each (tools.frame), the T&D below
        df = tools.frame(session)
        head = "".join(f"<th>{esc(c)}</th>" for c in df.columns)
        body = "".join("<tr>" + "".join(f"<td>{esc(str(v))}</td>" for v in r) + "</tr>"
                       for r in df.itertuples(index=False))
        adds = ("" if df.iloc[:, -1].astype(bool).all() else
                "<p class='muted'>What each tool adds: press Run (a run of the set without each tool).</p>")
        return (f"<section><h2>The tools as they run ({tools.count(case)} tools, "
                f"{esc(U.shown(case.mud.flow_rate, 'flow_rate', s))})</h2><table class='tools'><tr>{head}</tr>"
                f"{body}</table>{adds}</section>{td_html}")
    return f"<div class='cols'><section><h2>The tool as it runs</h2><table>{table(rows)}</table></section>{td_html}</div>"


def report_html(session, calibration=None) -> bytes:
    """A printable report (A4) a driller files with the plan: a header (well / case name, survey source,
    date, units), the recommendation in words with the tool's MD, inclination and joints above the bit, the
    placement curve with its legend, the WOB comparison, the tool as it runs and the static T&D, the standpipe
    pressure budget (table, bar chart, pump / flow-rate / MWD warnings), plan view and vertical section to scale
    (the extension to the bit dashed), the static T&D profile, the string table and the case's inputs."""
    from engine import study

    load_matplotlib()
    case, s = session.case, session.units
    esc = html.escape
    fu = U.label("force", s)
    traj = session.trajectory
    where = f"Oscillator (lower end) {study.placement_words(case, s)['text']}."  # the engine's words, our units
    if tools.count(case) > 1:  # the placement words are the lowest tool's: say which, and where the others are
        low = tools.lowest(case)
        where = (f"Lowest tool ({tools.word(low)}, lower end) {study.placement_words(case, s)['text']}. "
                 + "; ".join(tools.name(case, i, s) for i in range(tools.count(case))) + ".")
    at = ("tools " + ", ".join(U.shown(o.distance_from_bit, 'length', s) for o in case.oscillators)
          if tools.count(case) > 1 else f"tool {U.shown(case.oscillator.distance_from_bit, 'length', s)}")
    rec_html = "<p class='muted'>No placement sweep yet: press Run in the dashboard.</p>"
    placement_fig = wob_fig = "<p class='muted'>not run</p>"
    if session.placement is not None:
        rec = session.placement.recommendation or {}
        if rec:
            head, text = recommendation(rec, s, session.placement)
            words = recommended_words(case, rec, s)
            there = ("" if words is None else
                     f"<br><b>There the tool's lower end is {esc(words['text'])}</b>; set at the connection: "
                     f"{esc(words['snapped']['text'])}.")
            if tools.count(case) > 1:  # the sweep moved the lowest tool
                there += (f"<br>With {tools.count(case)} tools the placement sweep moves the lowest, "
                          f"{tools.word(tools.lowest(case))}; the others stay where they are.")
            rec_html = f"<div class='rec'><b>{esc(head)}</b>.<br><span>{esc(text)}</span>{there}</div>"
        placement_fig = _figure(placement(session.placement, s, "matplotlib",
                                          current=case.oscillator.distance_from_bit))
    wob_rows = ""
    if session.detf is not None:
        d = session.detf
        ff, fs = U.factor("force", s), U.factor("speed", s)
        wob_fig = _figure(wob_series(d, s, "matplotlib", transient=case.numerics.transient))
        row = lambda label, run: (f"<tr><td>{label}</td><td class='num'>{number(run.mean_wob * ff)} ± "  # noqa: E731
                                  f"{err_text(run.mean_wob_err * ff)}</td>"
                                  f"<td class='num'>{number(run.rop * fs, U.decimals('speed', s))}</td></tr>")
        wob_rows = (f"<table><tr><th></th><th class='num'>mean WOB ({fu})</th><th class='num'>ROP "
                    f"({U.label('speed', s)})</th></tr>{row('with tool', d.tool)}{row('without tool', d.baseline)}"
                    f"<tr><td><b>DETF</b></td><td class='num'><b>{number(d.value * ff)} ± "
                    f"{err_text(d.error * ff)}</b></td><td></td></tr></table>")
    plan, section, _ = trajectory_plots(traj, s, "matplotlib", azimuth=getattr(session, "vs_azimuth", None),
                                        bit_depth=case.bit_depth)
    traj_fig = _figure((plan + section).cols(2).opts(sublabel_format="", fig_inches=(11, 4.4),
                                                      backend="matplotlib"))
    profile_fig = _figure(figure("profile", session, "matplotlib"))
    inputs = []
    for key, (text, dim, _) in QUANTITIES.items():
        if key.startswith("numerics.") and key not in ("numerics.duration", "numerics.element_length",
                                                       "numerics.bit_model"):
            continue
        n = tools.count(case) if key.startswith(tools.PREFIX) else 1  # a tool input once per tool (several)
        for i in range(n):
            label = f"Tool {i + 1}: {text}" if n > 1 else text
            value = value_of(case, tools.case_key(case, key, i))
            inputs.append(f"<tr><td>{esc(label)}</td><td>{esc(_fmt(value, dim, s, key))}</td></tr>")
    half = (len(inputs) + 1) // 2
    string_df = string_frame(case, s)
    string_rows = "".join(
        "<tr>" + "".join(f"<td{'' if isinstance(v, str) else ' class=num'}>{esc(_cell(v, c, s))}</td>"
                         for v, c in zip(row, string_df.columns)) + "</tr>"
        for row in string_df.itertuples(index=False))
    string_head = "".join(f"<th>{esc(c)}</th>" for c in string_df.columns)
    survey_notes = list(dict.fromkeys(list(getattr(session, "survey_notes", [])) + list(traj.notes)))
    from engine.well.hydraulics import GEOMETRY_WHY

    # A tool's assumed geometry in the report's units and words (the case's note has its keys and SI).
    notes = [("" if len(case.tools) < 2 else f"Tool {i + 1}: ") + geometry_assumed(t, case.oscillators[i], s)
             for i, t in enumerate(case.tools) if t.geometry_note]
    notes += [tools.in_words(n) for n in dict.fromkeys(list(case.notes) + (list(session.placement.notes)
                                                                           if session.placement else [])
                                                       + budget.notes(case, s))
              if n not in survey_notes and not n.endswith(GEOMETRY_WHY)]
    last = float(case.survey.md[-1])
    ext = case.bit_depth - last
    survey_text = (f"{esc(getattr(session, 'survey_source', '') or 'case file')}: {len(case.survey.md)} stations to "
                   f"MD {U.shown(last, 'length', s)}; bit at MD {U.shown(case.bit_depth, 'length', s)}"
                   + (f", {U.shown(ext, 'length', s)} below the last station (straight "
                      "extension, dashed in the plots)" if ext > 1e-6 else ""))
    units = ("SI (m, kN, mm, kg/m)" if s == "si" else "field (ft, klbf, in, lb/ft)")
    stale = stale_words(session)
    stale_top = stale_mark = ""
    body_class = ""
    if stale:  # the results below are an older run's: said at the top, on every printed page and in each section
        stale_top = (f"<div class='stale'>STALE: {esc(stale)}. The recommendation, the plots and the WOB table "
                     "below are that run's, not these inputs'. Press Run and download the report again.</div>")
        stale_mark = f"<div class='stale-mark'>STALE — {esc(stale)}: press Run</div>"
        body_class = " class='stale-report'"
        rec_html = f"<p class='stale'>Stale: {esc(stale)}.</p>" + rec_html
        wob_rows += f"<p class='stale'>Stale: {esc(stale)}.</p>"
    stamp = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    page = f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>DETF report — {esc(case.name)}</title>
<style>{REPORT_CSS}</style></head><body{body_class}>
{stale_mark}{stale_top}
<h1>Hydraulic oscillator placement — {esc(case.name)}</h1>
<table class="header">
<tr><td>Well / case</td><td><b>{esc(case.name)}</b></td></tr>
<tr><td>Survey:</td><td>{survey_text}</td></tr>
<tr><td>Date</td><td>{stamp}</td></tr>
<tr><td>Units</td><td>{units}</td></tr>
</table>
<p class="muted">DETF = mean WOB with the oscillator − mean WOB without it (transient slide-drilling simulation,
hookload held constant).</p>
<section><h2>Recommendation</h2>{rec_html}<p>{esc(where)}</p></section>
<section><h2>DETF versus placement</h2>{placement_fig}</section>
<section><h2>WOB with and without the tool ({at} from the bit)</h2>
{wob_fig}{wob_rows}</section>
{_tool_and_td_html(session, calibration)}
{budget.report_html(case, s, _figure)}
<section><h2>Trajectory: plan view and vertical section (to scale)</h2>{traj_fig}</section>
<section><h2>Static slack-off profile (soft string)</h2>{profile_fig}</section>
<section><h2>String from the bit up (tool in place)</h2>
<p>{esc(where)}</p><table><tr>{string_head}</tr>{string_rows}</table></section>
<section><h2>Case</h2><div class="cols"><table>{''.join(inputs[:half])}</table><table>{''.join(inputs[half:])}</table></div></section>
<section><h2>Survey: what the reader found</h2><ul class="notes">{''.join(f'<li>{esc(n)}</li>' for n in survey_notes) or '<li>nothing to note</li>'}</ul></section>
<section><h2>Notes</h2><ul class="notes">{''.join(f'<li>{esc(n)}</li>' for n in notes) or '<li>none</li>'}</ul></section>
</body></html>"""
    return page.encode()
