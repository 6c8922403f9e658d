"""What each result plot shows, as plain numbers in display units: the lines, points, labels, title and axis
ranges of the WOB comparison, the placement sweep and a parameter sweep. No plotting library here.

Two drawings read these layouts: HoloViews (`plots.results`, for the exports' PNG/SVG/HTML) and native Bokeh
(`plots.bokeh_figures`, the live page, updated in place), so the page and the exports show the same thing.
A layout of no result has a `hint` instead (what to press).
"""
from __future__ import annotations

from dashboard import units as U
from dashboard.plots.style import ACCENT, BASE, DIP, GREY, PALETTE, PEAK, TOOL, decimate
from engine.wording import err_text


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
            label = f"{text} {U.shown(float(sv), dim, system)}".strip()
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
    sub = f" (λ = {lam * fl:.0f} {lu} at {U.shown(ov.get('frequency_hz', 0), 'frequency', system)})" if lam else ""
    return {**out, "title": out["title"] + sub, "mwd": mwd, "peaks": peaks, "dips": dips, "rec": rec,
            "current": cx, "texts": texts, "families": families(table, sweep, system, fl, ff),
            "y_range": (foot - 0.06 * span, row1 + 0.08 * span)}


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


def trajectory_layout(traj, system="si", azimuth=None, bit_depth=None) -> dict:
    """What the Trajectory tab's three plots show (display units), as `plots.well.trajectory_plots` draws them
    for the exports: the plan view (east, north) and the vertical section (VS, TVD), each with the surveyed
    path, the straight extension to a bit below the last station (a single point when there is none) and the
    bit; and the DLS per survey interval (bar edges at the stations' MD). `azimuth` (degrees) None: towards
    the bit."""
    from dashboard.plots.well import section_azimuth

    lu, fl = U.label("length", system), U.factor("length", system)
    pos = traj.positions
    az = section_azimuth(traj) if azimuth is None else azimuth
    north, east, tvd = pos[:, 0] * fl, pos[:, 1] * fl, pos[:, 2] * fl
    vs = traj.vertical_section(az) * fl
    extended = bit_depth is not None and bit_depth > traj.md[-1] + 1e-6
    if bit_depth is not None:
        bit = traj.at([bit_depth])[0]
        bn, be, bt = bit[0] * fl
        bvs = float(traj.vertical_section(az, bit)[0] * fl)
    else:
        bn, be, bt, bvs = north[-1], east[-1], tvd[-1], vs[-1]

    def path(x, y, bx, by):
        ext = ([x[-1], bx], [y[-1], by]) if extended else ([x[-1]], [y[-1]])
        return {"survey": (x, y), "extension": ext, "bit": ([bx], [by])}

    return {"plan": {"title": "Plan view", "x_label": _label("East", lu), "y_label": _label("North", lu),
                     **path(east, north, be, bn)},
            "section": {"title": "Vertical section", "x_label": _label(f"Vertical section {az:.1f}°", lu),
                        "y_label": _label("TVD", lu), **path(vs, tvd, bvs, bt)},
            "dls": {"title": "Dogleg severity per survey interval", "x_label": _label("MD", lu),
                    "y_label": _label("DLS", U.label("dls", system)), "edges": traj.md * fl,
                    "values": traj.dls * U.factor("dls", system)}}
