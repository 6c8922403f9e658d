"""The well drawn: the trajectory's plan view, vertical section and dogleg severity, the station table in
display units, and the string laid out from the bit with the oscillator marked (HoloViews, both backends).
"""
from __future__ import annotations

import holoviews as hv
import numpy as np
import pandas as pd

from dashboard import units as U
from dashboard.plots.style import ACCENT, TOOL, kind_color, line_options, options, text_at, vline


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
        parts = [hv.Curve((x, y), xd, yd, label="survey").opts(**line_options(backend, ACCENT))]
        ex = ([x[-1], bx], [y[-1], by]) if extended else ([x[-1]], [y[-1]])
        parts.append(hv.Curve(ex, xd, yd, label="extension to the bit (no survey)").opts(
            **line_options(backend, TOOL, "dashed")))
        parts.append(hv.Scatter([(bx, by)], xd, yd, label="bit").opts(
            **options(backend, dict(color=TOOL), bokeh=dict(size=8), mpl=dict(s=30))))
        return parts

    # Legends below the axes, in columns: beside them (right) a legend took half of a plot half a page wide
    # (≈ 150 px of path left), and in the export it ran over the next panel. Padding keeps the bit's marker
    # inside the frame when the bit is the path's end.
    legend = dict(bokeh=dict(legend_position="bottom", legend_cols=3), mpl=dict(legend_position="bottom",
                                                                              legend_cols=2))
    plan = hv.Overlay(path(east, north, bit_e, bit_n, ed, nd)).opts(
        **options(backend, dict(title="Plan view", show_grid=True, show_legend=True, padding=0.06),
                  bokeh=dict(responsive=True, height=360, framewise=framewise, min_width=320, **legend["bokeh"]),
                  mpl=dict(aspect="equal", **legend["mpl"])))
    section = hv.Overlay(path(vs, tvd, bit_vs, bit_t, vsd, tvdd)).opts(
        **options(backend, dict(title="Vertical section", show_grid=True, invert_yaxis=True, show_legend=True,
                                padding=0.06),
                  bokeh=dict(responsive=True, height=340, framewise=framewise, min_width=320, **legend["bokeh"]),
                  mpl=dict(aspect="equal", **legend["mpl"])))
    dls = traj.dls * U.factor("dls", system)
    dls_plot = hv.Histogram((traj.md * fl, dls), kdims=[hv.Dimension("md", label="MD", unit=lu)],
                            vdims=[hv.Dimension("dls", label="DLS", unit=du)]).opts(
        **options(backend, dict(title="Dogleg severity per survey interval", show_grid=True, color=TOOL, alpha=0.7),
                  bokeh=dict(responsive=True, height=220, framewise=framewise, line_alpha=0, tools=["hover"]),
                  mpl=dict(aspect=2.5, edgecolor="none")))
    return plan, section, dls_plot


def string_diagram(segments, system="si", backend="bokeh", osc_distance=None, framewise=True):
    """The string laid out from the bit (x = distance from bit), one band per component as wide as its OD (in
    the display unit of a pipe size), coloured by its kind (the same colour whatever the rows' order), with a
    legend of the kinds and the oscillator's position marked (`osc_distance`, m from the bit: one tool's, or a
    list of every tool's, each marked and named 'tool 2 276 m from bit'). Zoom in near the bit: the BHA is short
    beside the drill pipe."""
    lu, du = U.label("length", system), U.label("diameter", system)
    fl = U.factor("length", system)
    rects, kinds = [], []
    for s in segments:
        c = s.component
        od = U.to_display(c.od, "diameter", system)
        rects.append((s.bottom * fl, -od / 2, s.top * fl, od / 2, c.kind, c.name, f"{s.length * fl:.1f} {lu}"))
        if c.kind not in kinds:
            kinds.append(c.kind)
    x = hv.Dimension("x0", label="Distance from bit", unit=lu)
    y = hv.Dimension("y0", label="OD", unit=du)
    vdims = ["kind", "component", "length"]
    colors = {k: kind_color(k) for k in kinds}
    if backend == "bokeh":  # one element: a live figure keeps its parts when a row is added (legend by field)
        parts = [hv.Rectangles(rects, kdims=[x, y, "x1", "y1"], vdims=vdims).opts(
            color="kind", cmap=colors, tools=["hover"], line_width=0.5, line_color="white", show_legend=True,
            backend="bokeh")]
    else:  # matplotlib draws a legend entry per element: one element per kind
        parts = [hv.Rectangles([r for r in rects if r[4] == k], kdims=[x, y, "x1", "y1"], vdims=vdims,
                               label=k).opts(color=colors[k], edgecolor="white", backend="matplotlib")
                 for k in kinds]
    half = max(r[3] for r in rects) * 1.35  # room above the widest part for the oscillator's label
    many = isinstance(osc_distance, (list, tuple))
    distances = list(osc_distance) if many else [] if osc_distance is None else [osc_distance]
    for i, d in enumerate(distances):
        name = f"tool {i + 1}" if many and len(distances) > 1 else "oscillator"
        parts.append(vline(d * fl, backend, TOOL, "solid", 2, 0.9))
        # Several tools: labels one under the other, so tools ¼λ apart do not write over each other.
        parts.append(text_at(d * fl, half * (0.95 - 0.2 * i), f" {name} {d * fl:.0f} {lu} from bit",
                             backend, color=TOOL, size=10, valign="top"))
    top = segments[-1].top * fl
    view = min(top, max(600 * fl, max(distances, default=0) * fl * 2.0))
    return hv.Overlay(parts).opts(**options(
        backend, dict(title="String from the bit up (zoom/pan along the string)", ylabel=f"OD ({du})",
                      xlim=(-0.01 * view, view), ylim=(-half, half)),
        bokeh=dict(responsive=True, height=220, framewise=framewise, show_legend=True, legend_position="right",
                   active_tools=["xpan"], tools=["xwheel_zoom", "xpan"]),
        mpl=dict(fig_inches=(9, 2.8), aspect=3.5, show_legend=True, legend_position="right")))


def trajectory_frame(traj, system: str, azimuth: float | None = None) -> pd.DataFrame:
    """Stations with minimum-curvature positions, the DLS of the interval ending at each and the vertical
    section on `azimuth` (degrees; None: towards the bit, as the plot). Column names do not depend on the
    data (a live table whose columns change raised errors in the page); the azimuth is on the plot's axis."""
    fl = U.factor("length", system)
    az = section_azimuth(traj) if azimuth is None else azimuth
    dls = np.concatenate([[0.0], traj.dls]) * U.factor("dls", system)
    return pd.DataFrame({U.with_unit("MD", "length", system): traj.md * fl, "Inc (deg)": traj.inc_deg,
                         "Azi (deg)": traj.azi_deg, U.with_unit("TVD", "length", system): traj.positions[:, 2] * fl,
                         U.with_unit("North", "length", system): traj.positions[:, 0] * fl,
                         U.with_unit("East", "length", system): traj.positions[:, 1] * fl,
                         U.with_unit("DLS", "dls", system): dls,
                         U.with_unit("Vertical section", "length", system): traj.vertical_section(az) * fl})
