"""The result plots as HoloViews objects: the WOB comparison, DETF against placement and against a swept
parameter (drawn from `plots.layouts`, for the exports: PNG/SVG by matplotlib, HTML by bokeh), and the static
slack-off profile (on the page too, in a DynamicMap).

Every function takes the unit system ("si" / "field") and the backend; values are converted to display units
here, the engine's results stay SI. A function given no result returns a placeholder with a hint.
"""
from __future__ import annotations

import holoviews as hv

from dashboard import units as U
from dashboard.plots.layouts import placement_layout, sweep_layout, wob_layout
from dashboard.plots.style import (ACCENT, BASE, DIP, GREY, PEAK, TOOL, frame_options, line_options, options,
                                   placeholder, text_at, vline, vspan)


def _text_el(t, backend):
    x, y, text, color, size, halign, valign = t
    return text_at(x, y, text, backend, color=color, size=size, halign=halign, valign=valign)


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
    parts = [vspan(0, transient, backend)] if transient else []
    parts += [
        hv.Curve((base_t, base_w), t_dim, w_dim, label="without tool").opts(**line_options(backend, BASE, width=1.2)),
        hv.Curve((tool_t, tool_w), t_dim, w_dim, label="with tool").opts(
            **line_options(backend, TOOL, width=1.2, alpha=0.85)),
        hv.HLine(m_base).opts(**line_options(backend, BASE, "dashed", 2.5)),
        hv.HLine(m_tool).opts(**line_options(backend, TOOL, "dashed", 2.5)),
        hv.Segments([lay["arrow"]]).opts(**options(backend, dict(color=ACCENT), bokeh=dict(line_width=3),
                                                   mpl=dict(linewidth=2.5))),
    ]
    parts += [_text_el(t, backend) for t in lay["texts"]]
    return hv.Overlay(parts).opts(**frame_options(backend, lay["title"], framewise, legend=True, x=t_dim, y=w_dim,
                                                  legend_position="right", ylim=lay["y_range"]))


def _families(fams, backend, x_dim, y_dim):
    """HoloViews parts of `families(...)`: error bars, curve and points of each."""
    out = []
    for fam in fams:
        x, y, e, color, label = fam["x"], fam["y"], fam["e"], fam["color"], fam["label"]
        out.append(hv.ErrorBars((x, y, e), x_dim, [y_dim, "err"]).opts(
            **options(backend, dict(color=color), bokeh=dict(line_width=1.5), mpl=dict(linewidth=1.2))))
        out.append(hv.Curve((x, y), x_dim, y_dim, label=label).opts(**line_options(backend, color, width=2.5)))
        out.append(hv.Scatter((x, y), x_dim, y_dim, label=label).opts(
            **options(backend, dict(color=color), bokeh=dict(size=7, tools=["hover"]), mpl=dict(s=25))))
    return out


def placement(sweep, system="si", backend="bokeh", framewise=True, current=None):
    """DETF versus distance from bit with error bars, ¼λ/½λ lines, the 75 m limit and the recommendation."""
    lu, fu = U.label("length", system), U.label("force", system)
    x_dim = hv.Dimension("distance", label="Distance from bit", unit=lu)
    y_dim = hv.Dimension("detf", label="DETF", unit=fu)
    lay = placement_layout(sweep, system, current)
    if "hint" in lay:
        return _hint_plot(lay, backend, x_dim, y_dim)
    parts = [vspan(0, lay["mwd"], backend, color=DIP, alpha=0.08)]
    parts += [vline(d, backend, PEAK, "dashed") for d in lay["peaks"]]
    parts += [vline(d, backend, DIP, "dotted") for d in lay["dips"]]
    texts = [_text_el(t, backend) for t in lay["texts"]]
    n_marks = len(lay["peaks"]) + len(lay["dips"]) + 1  # the λ labels and the MWD label go under the curves
    parts += texts[:n_marks] + _families(lay["families"], backend, x_dim, y_dim)
    if lay["rec"]:
        rx, ry, label = lay["rec"]
        parts.append(vline(rx, backend, ACCENT, "solid", 3, 0.5))
        parts.append(hv.Scatter([(rx, ry)], x_dim, y_dim, label=label).opts(
            **options(backend, dict(color=ACCENT, marker="*"), bokeh=dict(size=22), mpl=dict(s=300))))
    if lay["current"] is not None:
        parts.append(vline(lay["current"], backend, "black", "dashdot", 1.5, 0.6))
    parts += texts[n_marks:]
    return hv.Overlay(parts).opts(**frame_options(backend, lay["title"], framewise, x=x_dim, y=y_dim,
                                                  legend_position="right", ylim=lay["y_range"]))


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
    parts = [hv.HLine(0).opts(**line_options(backend, GREY, "dotted", 1))]
    parts += _families(lay["families"], backend, x_dim, y_dim)
    # Legend outside the axes: inside, it hid the last point (22 Hz) of a frequency sweep.
    return hv.Overlay(parts).opts(**frame_options(backend, lay["title"], framewise, x=x_dim,
                                                  y=y_dim, legend_position="right"))


def static_profile(td, system="si", backend="bokeh", framewise=True, casing_shoe=None, tool_md=None):
    """Tension and contact force along MD (static slack-off at the target WOB), sharing the MD axis.
    `tool_md`: the tool's MD (m), or a list of every tool's (several tools: a marker each)."""
    lu, fu, wu = U.label("length", system), U.label("force", system), U.label("force_per_length", system)
    md = hv.Dimension("md", label="MD", unit=lu)
    if td is None:
        return placeholder("No static profile", backend, md, "tension")
    fl, ff, fw = U.factor("length", system), U.factor("force", system), U.factor("force_per_length", system)
    x = td.md * fl
    tension = hv.Curve((x, td.tension * ff), md, hv.Dimension("tension", label="Tension", unit=fu),
                       label="tension (+ pulls)").opts(**line_options(backend, ACCENT))
    contact = hv.Curve((x, td.contact * fw), md, hv.Dimension("contact", label="Contact force", unit=wu),
                       label="contact force").opts(**line_options(backend, TOOL))
    zero = hv.HLine(0).opts(**line_options(backend, GREY, "dotted", 1))
    marks = []
    if casing_shoe is not None:
        marks.append(vline(casing_shoe * fl, backend, GREY, "dashed"))
    for md_tool in ([] if tool_md is None else tool_md if isinstance(tool_md, (list, tuple)) else [tool_md]):
        marks.append(vline(md_tool * fl, backend, TOOL, "dashdot"))
    hook = td.hookload * ff
    # The MD range set by each frame: in the page's linked layout a new frame's data did not move the shared
    # axis (it kept 0-4134 m after the bit moved to 2691 m).
    xlim = (float(x[0]), float(x[-1]))
    top = hv.Overlay([tension, zero] + marks).opts(**frame_options(
        backend, f"Static slack-off profile: hookload {U.shown(td.hookload, 'force', system)}, "
                 f"WOB {U.shown(td.wob, 'force', system)}", framewise,
        height=260, legend=False, x=md, y=tension.vdims[0], xlim=xlim))
    bottom = hv.Overlay([contact] + marks).opts(**frame_options(
        backend, "Contact force per length (dashed: casing shoe, dash-dot: oscillator)", framewise,
        height=220, legend=False, x=md, y=contact.vdims[0], xlim=xlim))
    return (top + bottom).cols(1).opts(**options(backend, {}, bokeh=dict(shared_axes=True),
                                                mpl=dict(fig_inches=(9, 7), sublabel_format="")))
