"""The well drawn: the trajectory's plan view, vertical section and dogleg severity, the station table in
display units, and the string laid out from the bit with the oscillator marked (HoloViews, both backends).
"""
from __future__ import annotations

import holoviews as hv
import numpy as np
import pandas as pd

from dashboard import units as U
from dashboard.plots.style import ACCENT, STRING_COLORS, TOOL, line_options, options, text_at, vline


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
        parts.append(hv.Curve(ex, xd, yd, label="straight extension to the bit (no survey), if any").opts(
            **line_options(backend, TOOL, "dashed")))
        parts.append(hv.Scatter([(bx, by)], xd, yd, label="bit").opts(
            **options(backend, dict(color=TOOL), bokeh=dict(size=8), mpl=dict(s=30))))
        return parts

    # Legends outside the axes (right): they never cover the path.
    plan = hv.Overlay(path(east, north, bit_e, bit_n, ed, nd)).opts(
        **options(backend, dict(title="Plan view", show_grid=True, show_legend=True),
                  bokeh=dict(responsive=True, height=320, framewise=framewise, legend_position="right"),
                  mpl=dict(aspect="equal", legend_position="right")))
    section = hv.Overlay(path(vs, tvd, bit_vs, bit_t, vsd, tvdd)).opts(
        **options(backend, dict(title="Vertical section", show_grid=True, invert_yaxis=True, show_legend=True),
                  bokeh=dict(responsive=True, height=300, framewise=framewise, legend_position="right"),
                  mpl=dict(aspect="equal", legend_position="right")))
    dls = traj.dls * U.factor("dls", system)
    dls_plot = hv.Histogram((traj.md * fl, dls), kdims=[hv.Dimension("md", label="MD", unit=lu)],
                            vdims=[hv.Dimension("dls", label="DLS", unit=du)]).opts(
        **options(backend, dict(title="Dogleg severity per survey interval", show_grid=True, color=TOOL, alpha=0.7),
                  bokeh=dict(responsive=True, height=220, framewise=framewise, line_alpha=0, tools=["hover"]),
                  mpl=dict(aspect=2.5, edgecolor="none")))
    return plan, section, dls_plot


def string_diagram(segments, system="si", backend="bokeh", osc_distance=None, framewise=True):
    """The string laid out from the bit (x = distance from bit), one coloured band per component, with the
    oscillator's position marked. Zoom in near the bit: the BHA is short beside the drill pipe."""
    lu = U.label("length", system)
    fl = U.factor("length", system)
    colors = {}
    rects = []
    for s in segments:
        name = s.component.name
        if name not in colors:
            colors[name] = STRING_COLORS[len(colors) % len(STRING_COLORS)] if s.component.kind != "oscillator" else TOOL
        od_mm = s.component.od * 1000
        rects.append((s.bottom * fl, -od_mm / 2, s.top * fl, od_mm / 2, name, f"{s.length * fl:.1f} {lu}"))
    x = hv.Dimension("x0", label="Distance from bit", unit=lu)
    r = hv.Rectangles(rects, kdims=[x, "y0", "x1", "y1"], vdims=["component", "length"]).opts(
        **options(backend, dict(color="component", cmap=colors),
                  bokeh=dict(tools=["hover"], line_width=0.5, line_color="white"), mpl=dict(edgecolor="white")))
    parts = [r]
    if osc_distance is not None:
        parts.append(vline(osc_distance * fl, backend, TOOL, "solid", 2, 0.9))
        parts.append(text_at(osc_distance * fl, 95, f" oscillator {osc_distance * fl:.0f} {lu} from bit", backend,
                             color=TOOL, size=10, valign="top"))
    top = segments[-1].top * fl
    view = min(top, max(600 * fl, (osc_distance or 0) * fl * 2.0))
    return hv.Overlay(parts).opts(**options(
        backend, dict(title="String from the bit up (zoom/pan along the string)", ylabel="OD (mm)",
                      xlim=(-0.01 * view, view), ylim=(-100, 100)),
        bokeh=dict(responsive=True, height=200, framewise=framewise, show_legend=False, yaxis=None,
                   active_tools=["xpan"], tools=["xwheel_zoom", "xpan"]),
        mpl=dict(fig_inches=(9, 2.5), aspect=4, show_legend=False)))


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
