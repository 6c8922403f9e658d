"""The torque & drag plots: the buckling profile along MD and the broomstick chart with measured hookloads
and the fitted curve (HoloViews, both backends; display units from the unit system given).
"""
from __future__ import annotations

import holoviews as hv
import numpy as np

from dashboard import units as U
from dashboard.plots.style import (ACCENT, BASE, DIP, GREY, PALETTE, TOOL, decimate, frame_options, line_options,
                                   options, placeholder, vline, vspan)

SIN_COLOR, HEL_COLOR = "#e6ab02", "#d73027"
MODE_DASH = {"pickup": "solid", "rotating": "dotted", "slackoff": "dashed"}
MODE_MARKER = {"pickup": "triangle", "slackoff": "inverted_triangle", "rotating": "circle"}
MPL_MARKER = {"pickup": "^", "slackoff": "v", "rotating": "o"}
MAX_POINTS = 1200  # per curve on screen


def buckling_profile(td, system="si", backend="bokeh", tool_md=None, casing_shoe=None):
    """Tension along MD with the sinusoidal and helical critical loads drawn on the compression side
    (as −F_s, −F_h), buckled intervals shaded, the oscillator (dash-dot) and the bit (solid) marked."""
    lu, fu = U.label("length", system), U.label("force", system)
    md = hv.Dimension("md", label="MD", unit=lu)
    force = hv.Dimension("force", label="Axial force (+ tension)", unit=fu)
    if td is None or td.helical_load is None:
        return placeholder("No static profile", backend, md, force)
    fl, ff = U.factor("length", system), U.factor("force", system)
    x = td.md * fl

    def curve(values, label, color, dash="solid"):
        # Min-max decimation keeps each curve's extremes; ~1 m grid points are more than a page shows.
        xs, ys = decimate(x, values * ff, MAX_POINTS)
        return hv.Curve((xs, ys), md, force, label=label).opts(**line_options(backend, color, dash))

    parts = []
    for top, bottom, state in td.intervals:
        parts.append(vspan(top * fl, bottom * fl, backend, SIN_COLOR if state == "sinusoidal" else HEL_COLOR, 0.18))
    parts += [
        curve(td.tension, "tension", ACCENT),
        curve(-td.sinusoidal_load, "sinusoidal buckling load (compression)", SIN_COLOR, "dashed"),
        curve(-td.helical_load, "helical buckling load (compression)", HEL_COLOR, "dashed"),
        hv.HLine(0).opts(**line_options(backend, GREY, "dotted", 1)),
        vline(td.md[-1] * fl, backend, "black", "solid", 2),
    ]
    for md_tool in ([] if tool_md is None else tool_md if isinstance(tool_md, (list, tuple)) else [tool_md]):
        parts.append(vline(md_tool * fl, backend, TOOL, "dashdot", 2))  # every tool (a list with several)
    if casing_shoe is not None:
        parts.append(vline(casing_shoe * fl, backend, GREY, "dashed"))
    lengths = td.buckled_lengths
    lo, hi = force_range(td)
    length = lambda v: U.shown(v, "length", system)  # noqa: E731  (the quantities' rounding rules)
    title = (f"{td.mode} at WOB {U.shown(td.wob, 'force', system)}: helical {length(lengths['helical'])}, "
             f"sinusoidal {length(lengths['sinusoidal'])}"
             + (f"; LOCK-UP at {length(td.lockup_md)}" if td.locked else ""))
    # The legend below the axes, in columns: inside (bottom left) it covered the curves of the build section.
    legend = options(backend, {}, bokeh=dict(legend_position="bottom", legend_cols=3),
                     mpl=dict(legend_position="bottom", legend_cols=2))
    return hv.Overlay(parts).opts(**frame_options(backend, title, legend=False, x=md, y=force,
                                                  ylim=(lo * ff, hi * ff), xlim=(0.0, float(td.md[-1] * fl)))
                                  ).opts(**legend)


def force_range(td, pad: float = 0.05) -> tuple[float, float]:
    """The axial-force range (N) of the buckling profile: the tension and both critical loads drawn on the
    compression side (−F_s, −F_h) over the whole string, padded by `pad` of the span. (It once spanned the
    tension only, −210…300 kN on a horizontal well, and hid the lateral's critical loads, 250–1963 kN.)"""
    values = np.concatenate([np.asarray(td.tension, float), -np.asarray(td.sinusoidal_load, float),
                             -np.asarray(td.helical_load, float), [0.0]])
    values = values[np.isfinite(values)]
    lo, hi = float(values.min()), float(values.max())
    span = hi - lo or 1.0
    return lo - pad * span, hi + pad * span


def broomstick_plot(table, measured=None, fitted=None, system="si", backend="bokeh"):
    """Hookload against bit depth: one colour per open-hole friction factor, line style per mode (pickup
    solid, rotating dotted, slack-off dashed); measured points as markers; the fitted curve in black."""
    lu, fu = U.label("length", system), U.label("force", system)
    depth = hv.Dimension("bit_depth", label="Bit depth (MD)", unit=lu)
    hook = hv.Dimension("hookload", label="Hookload", unit=fu)
    if table is None and measured is None:
        return placeholder("Draw the broomstick (or upload measured hookloads)", backend, depth, hook)
    fl, ff = U.factor("length", system), U.factor("force", system)
    parts = []
    if table is not None:
        for k, (mu, rows) in enumerate(table.groupby("friction_open", sort=True)):
            for mode in ("pickup", "rotating", "slackoff"):
                label = f"μ {mu:g}" if mode == "pickup" else None
                parts.append(hv.Curve((rows["bit_depth"] * fl, rows[mode] * ff), depth, hook,
                                      **({"label": label} if label else {})).opts(
                    **line_options(backend, PALETTE[k % len(PALETTE)], MODE_DASH[mode], 1.6)))
    if fitted is not None:
        for mode in ("pickup", "rotating", "slackoff"):
            parts.append(hv.Curve((fitted["bit_depth"] * fl, fitted[mode] * ff), depth, hook,
                                  **({"label": "fit"} if mode == "pickup" else {})).opts(
                **line_options(backend, "black", MODE_DASH[mode], 2.4)))
    if measured is not None:
        for mode in ("pickup", "slackoff", "rotating"):
            sel = np.array([m == mode for m in measured.mode])
            if sel.any():
                parts.append(hv.Scatter((measured.bit_depth[sel] * fl, measured.hookload[sel] * ff), depth, hook,
                                        label=f"measured {mode}").opts(**options(
                    backend, dict(color=DIP if mode == "pickup" else BASE if mode == "slackoff" else GREY),
                    bokeh=dict(size=8, marker=MODE_MARKER[mode]), mpl=dict(s=30, marker=MPL_MARKER[mode]))))
    return hv.Overlay(parts).opts(**frame_options(
        backend, "Broomstick: pickup (solid), rotating off bottom (dotted), slack-off (dashed)", x=depth, y=hook,
        legend_position="top_left"))


class BroomFigure:
    """The broomstick on the page as a native Bokeh figure, built once: `show(...)` only replaces its data
    sources' columns, axis labels and title. One multi-line per mode holds every friction factor's curve (a
    colour each); the HoloViews chart above (`broomstick_plot`, for the exports) drew 21 factors as 63 curves and
    took ~4 s of the server's event loop to render, every session's page waiting meanwhile."""

    def __init__(self, height=400):
        from bokeh.core.properties import field
        from bokeh.models import ColumnDataSource, Legend, LegendItem
        from bokeh.plotting import figure

        self.fig = figure(height=height, sizing_mode="stretch_width", toolbar_location="above",
                          tools="pan,box_zoom,wheel_zoom,reset,save", active_drag="box_zoom")
        self.fig.title.text_font_size = "11pt"
        self.curves, self.fitted, self.measured, items = {}, {}, {}, []
        for mode in ("pickup", "rotating", "slackoff"):
            self.curves[mode] = src = ColumnDataSource({"xs": [], "ys": [], "color": [], "label": []},
                                                       name=f"detf-broomstick-{mode}")
            r = self.fig.multi_line("xs", "ys", source=src, line_color="color", line_width=1.6,
                                    line_dash=MODE_DASH[mode])
            if mode == "pickup":  # one legend entry per factor (the browser groups by the label column)
                items.append(LegendItem(label=field("label"), renderers=[r]))
        for mode in ("pickup", "rotating", "slackoff"):
            self.fitted[mode] = src = ColumnDataSource({"x": [], "y": []})
            r = self.fig.line("x", "y", source=src, line_color="black", line_width=2.4, line_dash=MODE_DASH[mode])
            if mode == "pickup":
                items.append(LegendItem(label="fit", renderers=[r]))
        for mode in ("pickup", "slackoff", "rotating"):
            self.measured[mode] = src = ColumnDataSource({"x": [], "y": []})
            color = DIP if mode == "pickup" else BASE if mode == "slackoff" else GREY
            r = self.fig.scatter("x", "y", source=src, color=color, size=8, marker=MODE_MARKER[mode])
            items.append(LegendItem(label=f"measured {mode}", renderers=[r]))
        self.legend = Legend(items=items, location="top_left", click_policy="hide")
        self.fig.add_layout(self.legend, "right")
        self._drawn = {}  # part -> (the object drawn, unit system): an unchanged part is not sent again

    def _changed(self, part, obj, system) -> bool:
        """True (and noted) if `part` now shows another object (by identity) or another unit system."""
        old = self._drawn.get(part)
        if old is not None and old[0] is obj and old[1] == system:
            return False
        self._drawn[part] = (obj, system)
        return True

    def show(self, table=None, measured=None, fitted=None, system="si") -> None:
        """Draw these results (as `broomstick_plot` takes them) in display units. Only the parts that changed
        are replaced: a fit's result (its curve) used to re-send the whole chart too, 21 factors x 3 modes,
        regrouped on the event loop, where it made the one slow round trip (0.54 s) at the end of a fit."""
        lu, fu = U.label("length", system), U.label("force", system)
        fl, ff = U.factor("length", system), U.factor("force", system)
        f = self.fig
        f.xaxis.axis_label, f.yaxis.axis_label = f"Bit depth (MD) ({lu})", f"Hookload ({fu})"
        f.title.text = ("Draw the broomstick (or upload measured hookloads)" if table is None and measured is None
                        else "Broomstick: pickup (solid), rotating off bottom (dotted), slack-off (dashed)")
        if self._changed("table", table, system):
            self._show_table(table, fl, ff)
        if self._changed("fitted", fitted, system):
            for mode, src in self.fitted.items():
                src.data = ({"x": [], "y": []} if fitted is None else
                            {"x": fitted["bit_depth"].to_numpy() * fl, "y": fitted[mode].to_numpy() * ff})
        if self._changed("measured", measured, system):
            self._show_measured(measured, fl, ff)

    def _show_table(self, table, fl, ff) -> None:
        groups = [] if table is None else list(table.groupby("friction_open", sort=True))
        colors = [PALETTE[k % len(PALETTE)] for k in range(len(groups))]
        for mode, src in self.curves.items():
            src.data = {"xs": [rows["bit_depth"].to_numpy() * fl for _, rows in groups],
                        "ys": [rows[mode].to_numpy() * ff for _, rows in groups],
                        "color": colors, "label": [f"μ {mu:g}" for mu, _ in groups]}

    def _show_measured(self, measured, fl, ff) -> None:
        for mode, src in self.measured.items():
            sel = np.zeros(0, bool) if measured is None else np.array([m == mode for m in measured.mode], bool)
            src.data = ({"x": [], "y": []} if not sel.any() else
                        {"x": measured.bit_depth[sel] * fl, "y": measured.hookload[sel] * ff})
