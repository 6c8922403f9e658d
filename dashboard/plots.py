"""Plots as pure functions: engine results in, HoloViews objects out (no widgets, no session).

Every function takes the unit system ("si" / "field") and the backend: "bokeh" for the app and the HTML
exports, "matplotlib" for the PNG/SVG exports (rendered headless, no browser). Values are converted to
display units here; the engine's results stay SI. A function given no result returns a placeholder with a
hint, so a DynamicMap can show it before the first run.
"""
from __future__ import annotations

import holoviews as hv
import holoviews.plotting.bokeh  # noqa: F401  (registers the bokeh options)
import numpy as np

from dashboard import units as U
from dashboard.wording import err_text

TOOL, BASE, ACCENT, PEAK, DIP, GREY = "#d95f02", "#1b9e77", "#7570b3", "#1a9850", "#d73027", "#999999"
PALETTE = ["#d95f02", "#7570b3", "#1b9e77", "#e7298a", "#66a61e", "#e6ab02"]
STRING_COLORS = ["#4c72b0", "#8da0cb", "#66c2a5", "#a6d854", "#b3b3b3", "#e5c494", "#80b1d3"]
HEIGHT = 340


def _opts(backend, common=None, bokeh=None, mpl=None):
    kw = dict(common or {})
    kw.update((bokeh if backend == "bokeh" else mpl) or {})
    kw["backend"] = backend
    return kw


def _axis_label(dim) -> str:
    if isinstance(dim, str):
        return dim
    return dim.pprint_label


def _frame_opts(backend, title="", framewise=True, height=HEIGHT, legend=True, x=None, y=None,
                legend_position="top_right", **extra):
    """Figure-level options of an overlay; x, y: dimensions naming the axes (the first element of an
    overlay, often a span or a text, would otherwise name them)."""
    if x is not None:
        extra["xlabel"] = _axis_label(x)
    if y is not None:
        extra["ylabel"] = _axis_label(y)
    return _opts(backend, dict(title=title, show_grid=True, **extra),
                 bokeh=dict(responsive=True, height=height, framewise=framewise, toolbar="above",
                            active_tools=["box_zoom"], **({"legend_position": legend_position} if legend else {})),
                 mpl=dict(fig_inches=(9, 4.2), aspect=2.1, fontscale=1.1,
                          **({"legend_position": "right" if legend_position == "right" else "best"} if legend else {})))


def _line(backend, color, dash="solid", width=2, alpha=1.0):
    return _opts(backend, dict(color=color, alpha=alpha),
                 bokeh=dict(line_width=width, line_dash=dash),
                 mpl=dict(linewidth=width * 0.7, linestyle={"solid": "-", "dashed": "--", "dotted": ":",
                                                           "dashdot": "-."}[dash]))


def _vline(x, backend, color, dash="dashed", width=1.5, alpha=0.8):
    return hv.VLine(x).opts(**_line(backend, color, dash, width, alpha))


def _span(lo, hi, backend, color=GREY, alpha=0.15):
    return hv.VSpan(lo, hi).opts(**_opts(backend, dict(alpha=alpha), bokeh=dict(color=color, line_alpha=0),
                                         mpl=dict(facecolor=color, edgecolor="none")))


def _text(x, y, text, backend, color="black", size=10, halign="left", valign="bottom"):
    return hv.Text(x, y, text, halign=halign, valign=valign).opts(
        **_opts(backend, dict(color=color), bokeh=dict(text_font_size=f"{size}pt"), mpl=dict(fontsize=size)))


def placeholder(hint: str, backend="bokeh", x="x", y="y", title=""):
    """An empty plot with a hint in the middle (before the first run)."""
    return (hv.Curve([], x, y) * _text(0.5, 0.5, hint, backend, color=GREY, size=12, halign="center",
                                       valign="center")).opts(**_frame_opts(backend, title, legend=False, x=x, y=y))


def decimate(x, y, max_points: int):
    """Min-max decimation: keeps each bucket's extremes (in time order), so peaks of an oscillating WOB
    survive; returns the arrays unchanged when they are short enough."""
    x, y = np.asarray(x), np.asarray(y)
    n = len(x)
    if n <= max_points or max_points < 4:
        return x, y
    buckets = max_points // 2
    edges = np.linspace(0, n, buckets + 1).astype(int)
    idx = []
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        seg = y[a:b]
        i, j = a + int(np.argmin(seg)), a + int(np.argmax(seg))
        idx.extend(sorted((i, j)))
    idx = np.unique(idx)
    return x[idx], y[idx]


# ------------------------------------------------------------------------------------------------- results
# Each results plot is a layout (plain numbers, lines and labels in display units; no plotting library) and a
# drawing of it: HoloViews here (exports, matplotlib or bokeh), native Bokeh in dashboard/figures.py (the live
# page, updated in place). Both draw the same layout.


def _label(text, unit) -> str:
    return f"{text} ({unit})" if unit else text


def wob_layout(detf, system="si", transient=None, max_points=3000) -> dict:
    """What the WOB comparison shows (display units): both series (decimated), their means, the DETF arrow,
    labels (x, y, text, colour, size pt, horizontal and vertical alignment), title and y range; with no
    result, a `hint`."""
    fu = U.label("force", system)
    out = {"title": "WOB at the bit, with and without the oscillator", "x_label": "Time (s)",
           "y_label": _label("WOB", fu)}
    if detf is None:
        return {**out, "hint": "Press Run to simulate"}
    f = U.factor("force", system)
    base_t, base_w = decimate(detf.baseline.time, detf.baseline.wob * f, max_points)
    tool_t, tool_w = decimate(detf.tool.time, detf.tool.wob * f, max_points)
    m_tool, m_base = detf.tool.mean_wob * f, detf.baseline.mean_wob * f
    value, err = detf.value * f, detf.error * f
    t_end = float(detf.tool.time[-1])
    # Labels go in head- and footroom added above and below the data, never over the WOB band.
    y_max, y_min = float(max(base_w.max(), tool_w.max())), float(min(base_w.min(), tool_w.min()))
    span = max(y_max - y_min, 1e-6)
    top, bottom = y_max + 0.16 * span, y_min - 0.16 * span
    texts = []
    if transient:
        texts.append((transient / 2, top, "start-up (discarded)", GREY, 9, "center", "top"))
    texts += [(t_end, top, f"mean with tool (dashed) {m_tool:.1f} {fu}", TOOL, 10, "right", "top"),
              (t_end, bottom, f"mean without tool (dashed) {m_base:.1f} {fu}", BASE, 10, "right", "bottom")]
    arrow_x = t_end * 0.5 if not transient else transient + (t_end - transient) * 0.5
    texts.append((arrow_x, (m_base + m_tool) / 2, f"  DETF {value:+.2f} ± {err_text(err)} {fu}", ACCENT, 11,
                  "left", "center"))
    return {**out, "title": f"{out['title']}: DETF = {value:.2f} ± {err_text(err)} {fu}",
            "base": (base_t, base_w), "tool": (tool_t, tool_w), "means": (m_base, m_tool), "transient": transient,
            "arrow": (arrow_x, m_base, arrow_x, m_tool), "texts": texts, "x_range": (0.0, t_end),
            "y_range": (bottom - 0.04 * span, top + 0.04 * span)}


def _text_el(t, backend):
    x, y, text, color, size, halign, valign = t
    return _text(x, y, text, backend, color=color, size=size, halign=halign, valign=valign)


def _hint_plot(layout, backend, x, y):
    return placeholder(layout["hint"], backend, x, y, layout["title"])


def wob_series(detf, system="si", backend="bokeh", transient=None, max_points=3000, framewise=True):
    """WOB(t) with and without the tool, their means after the start-up, and the DETF between them."""
    fu = U.label("force", system)
    t_dim, w_dim = hv.Dimension("time", label="Time", unit="s"), hv.Dimension("wob", label="WOB", unit=fu)
    lay = wob_layout(detf, system, transient, max_points)
    if "hint" in lay:
        return _hint_plot(lay, backend, t_dim, w_dim)
    (base_t, base_w), (tool_t, tool_w), (m_base, m_tool) = lay["base"], lay["tool"], lay["means"]
    parts = [_span(0, transient, backend)] if transient else []
    parts += [
        hv.Curve((base_t, base_w), t_dim, w_dim, label="without tool").opts(**_line(backend, BASE, width=1.2)),
        hv.Curve((tool_t, tool_w), t_dim, w_dim, label="with tool").opts(**_line(backend, TOOL, width=1.2, alpha=0.85)),
        hv.HLine(m_base).opts(**_line(backend, BASE, "dashed", 2.5)),
        hv.HLine(m_tool).opts(**_line(backend, TOOL, "dashed", 2.5)),
        hv.Segments([lay["arrow"]]).opts(**_opts(backend, dict(color=ACCENT), bokeh=dict(line_width=3),
                                                 mpl=dict(linewidth=2.5))),
    ]
    parts += [_text_el(t, backend) for t in lay["texts"]]
    return hv.Overlay(parts).opts(**_frame_opts(backend, lay["title"], framewise, legend=True, x=t_dim, y=w_dim,
                                                legend_position="right", ylim=lay["y_range"]))


def families(table, sweep, system, fx, ff) -> list[dict]:
    """One curve per series value (or one): label, colour and x, y, error arrays in display units."""
    from dashboard.state import QUANTITIES

    groups = [(None, table)] if "series" not in table else list(table.groupby("series", sort=False))
    out = []
    for i, (sv, g) in enumerate(groups):
        g = g.sort_values("value")
        if sv is None:
            label = "simulated DETF ± 1 s.e."
        else:
            text, dim, _ = QUANTITIES[sweep.series_key]
            shown = U.to_display(float(sv), dim, system)
            label = f"{text} {shown:.4g} {U.label(dim, system)}".strip()
        out.append({"label": label, "color": PALETTE[i % len(PALETTE)], "x": g["value"].to_numpy() * fx,
                    "y": g["detf_N"].to_numpy() * ff, "e": g["detf_err_N"].to_numpy() * ff})
    return out


def placement_layout(sweep, system="si", current=None) -> dict:
    """What the placement plot shows (display units): the MWD zone, ¼λ peaks and ½λ dips (x), the curves, the
    recommended point and the current placement (x), labels (as in `wob_layout`), title and y range; with no
    sweep, a `hint`."""
    from engine.study import MIN_DISTANCE_FROM_BIT

    lu, fu = U.label("length", system), U.label("force", system)
    out = {"title": "DETF versus oscillator placement", "x_label": _label("Distance from bit", lu),
           "y_label": _label("DETF", fu)}
    if sweep is None:
        return {**out, "hint": "Press Run to sweep the placement"}
    fl, ff = U.factor("length", system), U.factor("force", system)
    table = sweep.table
    ov = sweep.overlay or {}
    peaks = [d * fl for d in ov.get("peaks_m", [])]
    dips = [d * fl for d in ov.get("dips_m", [])]
    y_top = float((table["detf_N"] + table["detf_err_N"]).max() * ff)
    y_bot = float((table["detf_N"] - table["detf_err_N"]).min() * ff)
    span = max(y_top - y_bot, 1e-6)
    x_max = float(max(table["value"].max() * fl, current * fl if current is not None else 0.0))
    # Rows of labels in headroom above the data (recommended on top, current and the MWD limit below it)
    # and footroom below it (the ¼λ / ½λ names), so no label sits on a curve or a marker.
    row1, row2, foot = y_top + 0.30 * span, y_top + 0.14 * span, y_bot - 0.12 * span

    def side(x):  # labels near the right edge extend to the left, so they are not cut off
        return ("right", "{} ") if x > 0.75 * x_max else ("left", " {}")

    mwd = MIN_DISTANCE_FROM_BIT * fl
    texts = [(d, foot, f" {2 * n + 1}/4 λ", PEAK, 9, "left", "center") for n, d in enumerate(peaks)]
    for n, d in enumerate(dips):
        half = n + 1  # dips at whole multiples of ½λ: ½λ, λ, 3/2 λ, 2λ ...
        label = "1/2 λ" if half == 1 else (f"{half // 2} λ" if half % 2 == 0 else f"{half}/2 λ")
        texts.append((d, foot, f" {label.replace('1 λ', 'λ')}", DIP, 9, "left", "center"))
    texts.append((mwd, row2, f" ≥ {mwd:.0f} {lu} (MWD)", DIP, 9, "left", "center"))
    rec = None
    if sweep.recommendation:
        r = sweep.recommendation
        rec = (r["distance_m"] * fl, r["detf_N"] * ff, "recommended (first curve)" if "series" in table
               else "recommended")
        h, f = side(rec[0])
        texts.append((rec[0], row1, f.format(f"recommended {rec[0]:.0f} {lu}"), ACCENT, 11, h, "center"))
    cx = None
    if current is not None:
        cx = current * fl
        h, f = side(cx)
        if abs(cx - mwd) < 0.12 * x_max and h == "left":
            h, f = "right", "{} "  # do not write over the MWD label
        texts.append((cx, row2, f.format(f"current {cx:.0f} {lu}"), "black", 9, h, "center"))
    lam = ov.get("wavelength_m")
    sub = f" (λ = {lam * fl:.0f} {lu} at {ov.get('frequency_hz', 0):g} Hz)" if lam else ""
    return {**out, "title": out["title"] + sub, "mwd": mwd, "peaks": peaks, "dips": dips, "rec": rec,
            "current": cx, "texts": texts, "families": families(table, sweep, system, fl, ff),
            "y_range": (foot - 0.06 * span, row1 + 0.08 * span)}


def _families(fams, backend, x_dim, y_dim):
    """HoloViews parts of `families(...)`: error bars, curve and points of each."""
    out = []
    for fam in fams:
        x, y, e, color, label = fam["x"], fam["y"], fam["e"], fam["color"], fam["label"]
        out.append(hv.ErrorBars((x, y, e), x_dim, [y_dim, "err"]).opts(
            **_opts(backend, dict(color=color), bokeh=dict(line_width=1.5), mpl=dict(linewidth=1.2))))
        out.append(hv.Curve((x, y), x_dim, y_dim, label=label).opts(**_line(backend, color, width=2.5)))
        out.append(hv.Scatter((x, y), x_dim, y_dim, label=label).opts(
            **_opts(backend, dict(color=color), bokeh=dict(size=7, tools=["hover"]), mpl=dict(s=25))))
    return out


def placement(sweep, system="si", backend="bokeh", framewise=True, current=None):
    """DETF versus distance from bit with error bars, ¼λ/½λ lines, the 75 m limit and the recommendation."""
    lu, fu = U.label("length", system), U.label("force", system)
    x_dim = hv.Dimension("distance", label="Distance from bit", unit=lu)
    y_dim = hv.Dimension("detf", label="DETF", unit=fu)
    lay = placement_layout(sweep, system, current)
    if "hint" in lay:
        return _hint_plot(lay, backend, x_dim, y_dim)
    parts = [_span(0, lay["mwd"], backend, color=DIP, alpha=0.08)]
    parts += [_vline(d, backend, PEAK, "dashed") for d in lay["peaks"]]
    parts += [_vline(d, backend, DIP, "dotted") for d in lay["dips"]]
    texts = [_text_el(t, backend) for t in lay["texts"]]
    n_marks = len(lay["peaks"]) + len(lay["dips"]) + 1  # the λ labels and the MWD label go under the curves
    parts += texts[:n_marks] + _families(lay["families"], backend, x_dim, y_dim)
    if lay["rec"]:
        rx, ry, label = lay["rec"]
        parts.append(_vline(rx, backend, ACCENT, "solid", 3, 0.5))
        parts.append(hv.Scatter([(rx, ry)], x_dim, y_dim, label=label).opts(
            **_opts(backend, dict(color=ACCENT, marker="*"), bokeh=dict(size=22), mpl=dict(s=300))))
    if lay["current"] is not None:
        parts.append(_vline(lay["current"], backend, "black", "dashdot", 1.5, 0.6))
    parts += texts[n_marks:]
    return hv.Overlay(parts).opts(**_frame_opts(backend, lay["title"], framewise, x=x_dim, y=y_dim,
                                                legend_position="right", ylim=lay["y_range"]))


def sweep_layout(sweep, system="si") -> dict:
    """What the parameter-sweep plot shows (a sweep that is not a placement sweep): curves, title, axes."""
    from dashboard.state import QUANTITIES

    fu = U.label("force", system)
    out = {"title": "DETF versus a parameter", "x_label": "value", "y_label": _label("DETF", fu)}
    if sweep is None:
        return {**out, "hint": "Press Run (or Sweep) to sweep a parameter"}
    text, dim, _ = QUANTITIES[sweep.key]
    return {**out, "title": f"DETF versus {text.lower()}", "x_label": _label(text, U.label(dim, system)),
            "families": families(sweep.table, sweep, system, U.factor(dim, system), U.factor("force", system))}


def sweep_curve(sweep, system="si", backend="bokeh", framewise=True):
    """DETF versus any swept parameter, one curve per value of an optional second parameter."""
    from dashboard.state import QUANTITIES

    fu = U.label("force", system)
    y_dim = hv.Dimension("detf", label="DETF", unit=fu)
    if sweep is not None and sweep.key == "oscillator.distance_from_bit":
        return placement(sweep, system, backend, framewise)
    lay = sweep_layout(sweep, system)
    if "hint" in lay:
        return _hint_plot(lay, backend, "value", y_dim)
    text, dim, _ = QUANTITIES[sweep.key]
    x_dim = hv.Dimension("value", label=text, unit=U.label(dim, system) or None)
    parts = [hv.HLine(0).opts(**_line(backend, GREY, "dotted", 1))]
    parts += _families(lay["families"], backend, x_dim, y_dim)
    # Legend outside the axes: inside, it hid the last point (22 Hz) of a frequency sweep.
    return hv.Overlay(parts).opts(**_frame_opts(backend, lay["title"], framewise, x=x_dim,
                                                y=y_dim, legend_position="right"))


def static_profile(td, system="si", backend="bokeh", framewise=True, casing_shoe=None, tool_md=None):
    """Tension and contact force along MD (static slack-off at the target WOB), sharing the MD axis."""
    lu, fu, wu = U.label("length", system), U.label("force", system), U.label("force_per_length", system)
    md = hv.Dimension("md", label="MD", unit=lu)
    if td is None:
        return placeholder("No static profile", backend, md, "tension")
    fl, ff, fw = U.factor("length", system), U.factor("force", system), U.factor("force_per_length", system)
    x = td.md * fl
    tension = hv.Curve((x, td.tension * ff), md, hv.Dimension("tension", label="Tension", unit=fu),
                       label="tension (+ pulls)").opts(**_line(backend, ACCENT))
    contact = hv.Curve((x, td.contact * fw), md, hv.Dimension("contact", label="Contact force", unit=wu),
                       label="contact force").opts(**_line(backend, TOOL))
    zero = hv.HLine(0).opts(**_line(backend, GREY, "dotted", 1))
    marks = []
    if casing_shoe is not None:
        marks.append(_vline(casing_shoe * fl, backend, GREY, "dashed"))
    if tool_md is not None:
        marks.append(_vline(tool_md * fl, backend, TOOL, "dashdot"))
    hook = td.hookload * ff
    top = hv.Overlay([tension, zero] + marks).opts(**_frame_opts(
        backend, f"Static slack-off profile: hookload {hook:.1f} {fu}, WOB {td.wob * ff:.1f} {fu}", framewise,
        height=260, legend=False, x=md, y=tension.vdims[0]))
    bottom = hv.Overlay([contact] + marks).opts(**_frame_opts(
        backend, "Contact force per length (dashed: casing shoe, dash-dot: oscillator)", framewise,
        height=220, legend=False, x=md, y=contact.vdims[0]))
    return (top + bottom).cols(1).opts(**_opts(backend, {}, bokeh=dict(shared_axes=True),
                                              mpl=dict(fig_inches=(9, 7), sublabel_format="")))


# ------------------------------------------------------------------------------------------------- inputs
def section_azimuth(traj) -> float:
    """The default vertical-section azimuth (degrees): from the wellhead towards the bit."""
    end = traj.positions[-1]
    return float(np.degrees(np.arctan2(end[1], end[0])) % 360) if np.hypot(end[0], end[1]) > 1 else 0.0


def trajectory_plots(traj, system="si", backend="bokeh", azimuth=None, bit_depth=None, framewise=True):
    """Plan view (E, N), vertical section (VS, TVD) and DLS along MD of a trajectory. Plan and section are
    drawn to scale in the exports (equal axis scales). With `bit_depth` (m MD) the bit is marked where it
    is, and a bit below the last survey station gets the straight extension to it drawn dashed."""
    lu, du = U.label("length", system), U.label("dls", system)
    fl = U.factor("length", system)
    pos = traj.positions
    if azimuth is None:
        azimuth = section_azimuth(traj)
    bit_pos = None if bit_depth is None else traj.at([bit_depth])[0]
    north, east, tvd = pos[:, 0] * fl, pos[:, 1] * fl, pos[:, 2] * fl
    vs = traj.vertical_section(azimuth) * fl
    extended = bit_depth is not None and bit_depth > traj.md[-1] + 1e-6
    if bit_pos is not None:
        bit_n, bit_e, bit_t = bit_pos[0] * fl
        bit_vs = float(traj.vertical_section(azimuth, bit_pos)[0] * fl)
    else:
        bit_n, bit_e, bit_t, bit_vs = north[-1], east[-1], tvd[-1], vs[-1]
    ed = hv.Dimension("east", label="East", unit=lu)
    nd = hv.Dimension("north", label="North", unit=lu)
    vsd = hv.Dimension("vs", label=f"Vertical section {azimuth:.1f}°", unit=lu)
    tvdd = hv.Dimension("tvd", label="TVD", unit=lu)

    def path(x, y, bx, by, xd, yd):
        # Surveyed part solid; the straight extension below the last station (no survey there) dashed.
        # The extension is always a part (a single point when there is none): the figure keeps the same parts
        # after a new survey and updates in place (replacing a live figure raised errors in the page).
        parts = [hv.Curve((x, y), xd, yd, label="survey").opts(**_line(backend, ACCENT))]
        ex = ([x[-1], bx], [y[-1], by]) if extended else ([x[-1]], [y[-1]])
        parts.append(hv.Curve(ex, xd, yd, label="straight extension to the bit (no survey), if any").opts(
            **_line(backend, TOOL, "dashed")))
        parts.append(hv.Scatter([(bx, by)], xd, yd, label="bit").opts(
            **_opts(backend, dict(color=TOOL), bokeh=dict(size=8), mpl=dict(s=30))))
        return parts

    # Legends outside the axes (right): they never cover the path.
    plan = hv.Overlay(path(east, north, bit_e, bit_n, ed, nd)).opts(
        **_opts(backend, dict(title="Plan view", show_grid=True, show_legend=True),
                bokeh=dict(responsive=True, height=320, framewise=framewise, legend_position="right"),
                mpl=dict(aspect="equal", legend_position="right")))
    section = hv.Overlay(path(vs, tvd, bit_vs, bit_t, vsd, tvdd)).opts(
        **_opts(backend, dict(title="Vertical section", show_grid=True, invert_yaxis=True, show_legend=True),
                bokeh=dict(responsive=True, height=300, framewise=framewise, legend_position="right"),
                mpl=dict(aspect="equal", legend_position="right")))
    dls = traj.dls * U.factor("dls", system)
    dls_plot = hv.Histogram((traj.md * fl, dls), kdims=[hv.Dimension("md", label="MD", unit=lu)],
                            vdims=[hv.Dimension("dls", label="DLS", unit=du)]).opts(
        **_opts(backend, dict(title="Dogleg severity per survey interval", show_grid=True, color=TOOL, alpha=0.7),
                bokeh=dict(responsive=True, height=220, framewise=framewise, line_alpha=0, tools=["hover"]),
                mpl=dict(aspect=2.5, edgecolor="none")))
    return plan, section, dls_plot


def string_diagram(segments, system="si", backend="bokeh", osc_distance=None, framewise=True):
    """The string laid out from the bit (x = distance from bit), one coloured band per component, with the
    oscillator's position marked. Zoom in near the bit: the BHA is short beside the drill pipe."""
    lu = U.label("length", system)
    fl = U.factor("length", system)
    colors = {}
    rects, labels = [], []
    for s in segments:
        name = s.component.name
        if name not in colors:
            colors[name] = STRING_COLORS[len(colors) % len(STRING_COLORS)] if s.component.kind != "oscillator" else TOOL
        od_mm = s.component.od * 1000
        rects.append((s.bottom * fl, -od_mm / 2, s.top * fl, od_mm / 2, name, f"{s.length * fl:.1f} {lu}"))
    x = hv.Dimension("x0", label="Distance from bit", unit=lu)
    r = hv.Rectangles(rects, kdims=[x, "y0", "x1", "y1"], vdims=["component", "length"]).opts(
        **_opts(backend, dict(color="component", cmap=colors),
                bokeh=dict(tools=["hover"], line_width=0.5, line_color="white"), mpl=dict(edgecolor="white")))
    parts = [r]
    if osc_distance is not None:
        parts.append(_vline(osc_distance * fl, backend, TOOL, "solid", 2, 0.9))
        parts.append(_text(osc_distance * fl, 95, f" oscillator {osc_distance * fl:.0f} {lu} from bit", backend,
                           color=TOOL, size=10, valign="top"))
    top = segments[-1].top * fl
    view = min(top, max(600 * fl, (osc_distance or 0) * fl * 2.0))
    return hv.Overlay(parts).opts(**_opts(
        backend, dict(title="String from the bit up (zoom/pan along the string)", ylabel="OD (mm)",
                      xlim=(-0.01 * view, view), ylim=(-100, 100)),
        bokeh=dict(responsive=True, height=200, framewise=framewise, show_legend=False, yaxis=None,
                   active_tools=["xpan"], tools=["xwheel_zoom", "xpan"]),
        mpl=dict(fig_inches=(9, 2.5), aspect=4, show_legend=False)))
