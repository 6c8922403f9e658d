"""The live result plots of the page as native Bokeh figures, drawn from the layouts in `plots.layouts` (the
exports draw the same layouts with HoloViews, `plots.results`).

A figure is built once with a fixed set of renderers; `show(layout)` only replaces its data sources' columns
and a few scalar properties (title, axis labels, ranges, shaded spans). Nothing in a figure's model graph
changes, so an update is a few small websocket messages: no HoloViews re-render on the server and no new
Bokeh models in the browser (a HoloViews DynamicMap update of the WOB and placement plots took about half a
second of the server's event loop per plot, and a new model graph made Bokeh re-walk the whole document).
Any number of curves fits the same renderers: one multi-line, points and error bars coloured by column, the
legend grouped by a label column in the browser.
"""
from __future__ import annotations

import numpy as np
from bokeh.models import BoxAnnotation, ColumnDataSource, HoverTool, Legend, LegendItem, Range1d
from bokeh.core.properties import field
from bokeh.plotting import figure

from dashboard.plots.style import ACCENT, BASE, DIP, GREY, HEIGHT, PEAK, TOOL

_TEXT = ("x", "y", "text", "color", "size", "align", "baseline")
_LINES = ("x0", "y0", "x1", "y1", "color", "dash", "width", "alpha")
_FAR = 1e3  # vertical lines reach this many plot heights beyond the y range (they look infinite when panned)


def _columns(names, rows):
    cols = list(zip(*rows)) if rows else [()] * len(names)
    return {n: list(c) for n, c in zip(names, cols)}


def _pad(lo, hi, frac=0.03):
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    return lo - frac * span, hi + frac * span


class _Figure:
    """A Bokeh figure with text labels and straight lines (both from data sources), ranges set per layout."""

    def __init__(self, height=HEIGHT, legend=True):
        self.x_range, self.y_range = Range1d(0, 1), Range1d(0, 1)
        self.fig = figure(height=height, sizing_mode="stretch_width", x_range=self.x_range, y_range=self.y_range,
                          toolbar_location="above", tools="pan,box_zoom,wheel_zoom,reset,save",
                          active_drag="box_zoom")
        self.fig.title.text_font_size = "11pt"
        self.zone = BoxAnnotation(left=0, right=0, fill_alpha=0.15, fill_color=GREY, line_alpha=0, visible=False)
        self.fig.add_layout(self.zone)
        self.lines = ColumnDataSource(_columns(_LINES, []))
        self.fig.segment("x0", "y0", "x1", "y1", source=self.lines, line_color="color", line_dash="dash",
                         line_width="width", line_alpha="alpha")
        self.texts = ColumnDataSource(_columns(_TEXT, []))
        self.legend = Legend(items=[], location="top_left", click_policy="hide") if legend else None
        if legend:
            self.fig.add_layout(self.legend, "right")

    def _add_texts(self):
        # Last, so labels sit over the curves.
        self.fig.text("x", "y", text="text", source=self.texts, text_color="color", text_font_size="size",
                      text_align="align", text_baseline="baseline")

    def _frame(self, lay, x_range, y_range, texts, lines=()):
        """The scalar part of a frame: title, labels, ranges (also what Reset returns to), labels and lines."""
        f = self.fig
        f.title.text, f.xaxis.axis_label, f.yaxis.axis_label = lay["title"], lay["x_label"], lay["y_label"]
        for rng, (lo, hi) in ((self.x_range, x_range), (self.y_range, y_range)):
            rng.update(start=lo, end=hi, reset_start=lo, reset_end=hi)
        self.texts.data = _columns(_TEXT, [(x, y, t, c, f"{s}pt", a, b) for x, y, t, c, s, a, b in texts])
        self.lines.data = _columns(_LINES, list(lines))

    def _hint(self, lay) -> bool:
        """Show the layout's hint (no result yet) on empty axes; True if there was one."""
        if "hint" not in lay:
            return False
        self._frame(lay, (0, 1), (0, 1), [(0.5, 0.5, lay["hint"], GREY, 12, "center", "middle")])
        self.zone.visible = False
        if self.legend is not None:
            self.legend.visible = False
        return True

    def vlines(self, xs, y_range, color, dash, width=1.5, alpha=0.8):
        lo, hi = y_range
        far = _FAR * (hi - lo)
        return [(x, lo - far, x, hi + far, color, dash, width, alpha) for x in xs]


class WobFigure(_Figure):
    """WOB with and without the tool, their means (dashed), the DETF arrow and the start-up zone."""

    def __init__(self):
        super().__init__()
        self.base = ColumnDataSource({"x": [], "y": []})
        self.tool = ColumnDataSource({"x": [], "y": []}, name="detf-wob-tool")
        base = self.fig.line("x", "y", source=self.base, line_color=BASE, line_width=1.2)
        tool = self.fig.line("x", "y", source=self.tool, line_color=TOOL, line_width=1.2, line_alpha=0.85)
        self.legend.items = [LegendItem(label="without tool", renderers=[base]),
                             LegendItem(label="with tool", renderers=[tool])]
        self._add_texts()

    def show(self, lay) -> None:
        if self._hint(lay):
            self.base.data = self.tool.data = {"x": [], "y": []}
            return
        (bt, bw), (tt, tw) = lay["base"], lay["tool"]
        self.base.data, self.tool.data = {"x": bt, "y": bw}, {"x": tt, "y": tw}
        far = _FAR * (lay["x_range"][1] - lay["x_range"][0] + 1.0)
        lines = [(-far, m, far, m, c, "dashed", 2.5, 1.0) for m, c in zip(lay["means"], (BASE, TOOL))]
        lines.append((*lay["arrow"], ACCENT, "solid", 3, 1.0))
        self._frame(lay, lay["x_range"], lay["y_range"], lay["texts"], lines)
        t = lay["transient"]
        self.zone.update(left=0, right=t or 0, visible=bool(t))
        self.legend.visible = True


class CurveFigure(_Figure):
    """DETF curves with error bars against a swept parameter; for a placement layout also the MWD zone, the
    ¼λ / ½λ lines, the recommended point and the current placement."""

    def __init__(self, name: str, height=HEIGHT):
        super().__init__(height)
        self.zone.update(fill_color=DIP, fill_alpha=0.08)
        self.bars = ColumnDataSource({"x0": [], "y0": [], "x1": [], "y1": [], "color": []})
        self.fig.segment("x0", "y0", "x1", "y1", source=self.bars, line_color="color", line_width=1.5)
        self.curves = ColumnDataSource({"xs": [], "ys": [], "color": []})
        self.fig.multi_line("xs", "ys", source=self.curves, line_color="color", line_width=2.5)
        # Named, so a browser test can count the points on screen (detf-placement-points, detf-sweep-points).
        self.points = ColumnDataSource({"x": [], "y": [], "e": [], "color": [], "label": []},
                                       name=f"detf-{name}-points")
        pts = self.fig.scatter("x", "y", source=self.points, color="color", size=7)
        self.fig.add_tools(HoverTool(renderers=[pts], tooltips=[("x", "@x{0.[00]}"), ("DETF", "@y{0.00} ± @e{0.00}"),
                                                                ("curve", "@label")]))
        self.star = ColumnDataSource({"x": [], "y": [], "label": []})
        star = self.fig.scatter("x", "y", source=self.star, color=ACCENT, marker="star", size=22)
        # Labels from a column: the browser makes one legend entry per distinct label (any number of curves).
        self.legend.items = [LegendItem(label=field("label"), renderers=[pts]),
                             LegendItem(label=field("label"), renderers=[star])]
        self._add_texts()

    def show(self, lay) -> None:
        if self._hint(lay):
            self.bars.data = {k: [] for k in self.bars.data}
            self.curves.data = {k: [] for k in self.curves.data}
            self.points.data = {k: [] for k in self.points.data}
            self.star.data = {k: [] for k in self.star.data}
            return
        fams = lay["families"]
        cat = (lambda key: np.concatenate([f[key] for f in fams]) if fams else np.zeros(0))
        x, y, e = cat("x"), cat("y"), cat("e")
        color = [f["color"] for f in fams for _ in f["x"]]
        label = [f["label"] for f in fams for _ in f["x"]]
        self.points.data = {"x": x, "y": y, "e": e, "color": color, "label": label}
        self.curves.data = {"xs": [f["x"] for f in fams], "ys": [f["y"] for f in fams],
                            "color": [f["color"] for f in fams]}
        x_lo, x_hi = (float(x.min()), float(x.max())) if x.size else (0.0, 1.0)
        cap = 0.006 * max(x_hi - x_lo, 1e-9)
        bars = [(xi, yi - ei, xi, yi + ei) for xi, yi, ei in zip(x, y, e)]
        bars += [(xi - cap, yi + s * ei, xi + cap, yi + s * ei) for xi, yi, ei in zip(x, y, e) for s in (-1, 1)]
        bar_color = color + [c for c in color for _ in (-1, 1)]
        self.bars.data = {**_columns(("x0", "y0", "x1", "y1"), bars), "color": bar_color}
        if "mwd" in lay:  # a placement sweep
            y_range = lay["y_range"]
            lines = self.vlines(lay["peaks"], y_range, PEAK, "dashed") + self.vlines(lay["dips"], y_range, DIP, "dotted")
            rec = lay["rec"]
            self.star.data = ({"x": [rec[0]], "y": [rec[1]], "label": [rec[2]]} if rec else
                              {"x": [], "y": [], "label": []})
            if rec:
                lines += self.vlines([rec[0]], y_range, ACCENT, "solid", 3, 0.5)
            if lay["current"] is not None:
                lines += self.vlines([lay["current"]], y_range, "black", "dashdot", 1.5, 0.6)
                x_hi = max(x_hi, lay["current"])
            x_lo = min(x_lo, 0.0)
            self.zone.update(left=0, right=lay["mwd"], visible=True)
            texts = lay["texts"]
        else:
            lo, hi = (float((y - e).min()), float((y + e).max())) if y.size else (0.0, 1.0)
            y_range = _pad(min(lo, 0.0), max(hi, 0.0), 0.08)
            far = _FAR * (x_hi - x_lo + 1.0)
            lines = [(x_lo - far, 0.0, x_hi + far, 0.0, GREY, "dotted", 1, 1.0)]
            texts = []
            self.zone.visible = False
        self._frame(lay, _pad(x_lo, x_hi), y_range, texts, lines)
        self.legend.visible = True


class PathFigure:
    """A well path (plan view or vertical section): the surveyed part, the dashed extension to the bit and
    the bit, legend below the axes; the ranges follow the data in the browser (`flip`: TVD down)."""

    def __init__(self, height, flip=False):
        from bokeh.models import DataRange1d

        self.fig = figure(height=height, sizing_mode="stretch_width", min_width=320, toolbar_location="above",
                          x_range=DataRange1d(range_padding=0.06), y_range=DataRange1d(range_padding=0.06,
                                                                                       flipped=flip),
                          tools="pan,box_zoom,wheel_zoom,reset,save", active_drag="box_zoom")
        self.fig.title.text_font_size = "11pt"
        self.survey, self.extension, self.bit = (ColumnDataSource({"x": [], "y": []}) for _ in range(3))
        survey = self.fig.line("x", "y", source=self.survey, line_color=ACCENT, line_width=2)
        ext = self.fig.line("x", "y", source=self.extension, line_color=TOOL, line_width=2, line_dash="dashed")
        bit = self.fig.scatter("x", "y", source=self.bit, color=TOOL, size=8)
        self.fig.add_layout(Legend(items=[LegendItem(label="survey", renderers=[survey]),
                                          LegendItem(label="extension to the bit (no survey)", renderers=[ext]),
                                          LegendItem(label="bit", renderers=[bit])],
                                   orientation="horizontal", click_policy="hide"), "below")

    def show(self, lay) -> None:
        f = self.fig
        f.title.text, f.xaxis.axis_label, f.yaxis.axis_label = lay["title"], lay["x_label"], lay["y_label"]
        for source, key in ((self.survey, "survey"), (self.extension, "extension"), (self.bit, "bit")):
            x, y = lay[key]
            source.data = {"x": np.asarray(x, float), "y": np.asarray(y, float)}


class DlsFigure:
    """The dogleg severity per survey interval, as bars between the stations' MD."""

    def __init__(self, height):
        self.fig = figure(height=height, sizing_mode="stretch_width", toolbar_location="above",
                          tools="pan,box_zoom,wheel_zoom,reset,save", active_drag="box_zoom")
        self.fig.title.text_font_size = "11pt"
        self.bars = ColumnDataSource({"left": [], "right": [], "top": []})
        quads = self.fig.quad(left="left", right="right", bottom=0, top="top", source=self.bars, color=TOOL,
                              fill_alpha=0.7, line_alpha=0)
        self.fig.add_tools(HoverTool(renderers=[quads], tooltips=[("MD", "@left{0,0.0} – @right{0,0.0}"),
                                                                  ("DLS", "@top{0.00}")]))

    def show(self, lay) -> None:
        f = self.fig
        f.title.text, f.xaxis.axis_label, f.yaxis.axis_label = lay["title"], lay["x_label"], lay["y_label"]
        edges = np.asarray(lay["edges"], float)
        self.bars.data = {"left": edges[:-1], "right": edges[1:], "top": np.asarray(lay["values"], float)}
