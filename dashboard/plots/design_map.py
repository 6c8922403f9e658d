"""The design map and the uncertainty band, drawn: DETF over placement × a second parameter as a heat map
(quarter-wave lines as curves, best cell and robust region marked), and the P10–P90 band around the
placement curve (HoloViews, both backends).
"""
from __future__ import annotations

import holoviews as hv
import numpy as np

from dashboard import units as U
from dashboard.plots.style import (ACCENT, DIP, PEAK, TOOL, frame_options, line_options, options, placeholder,
                                   vline, vspan)
from dashboard.state import QUANTITIES
from dashboard.tools import form_key

PLACEMENT = "oscillator.distance_from_bit"  # the placement: the quarter-wave lines and the MWD zone go along it
SPACING = "spacing"  # a pair map's second axis (engine.study.designmap.SPACING): lower tool's bottom to the upper's


def axis_quantity(key: str) -> tuple[str, str]:
    """(label, dimension) of a map axis: a case key's from QUANTITIES, and a pair map's own axes (the lower
    tool's distance 'oscillators.<i>.distance_from_bit', the spacing to the upper tool)."""
    if key == SPACING:
        return "Spacing to the upper tool", "length"
    if key.startswith("oscillators.") and key.endswith(".distance_from_bit"):
        return "Lower tool distance from bit", "length"
    text, dim, _ = QUANTITIES[form_key(key)]  # another tool input of a case with several tools: as the input
    return text, dim


def _dim(key, system):
    text, dim = axis_quantity(key)
    return hv.Dimension(key.replace(".", "_"), label=text, unit=U.label(dim, system) or None), U.factor(dim, system)


def _pair_lines(dmap, xd, yd, fx, fy, backend) -> list:
    """A pair map's lines inside the grid: the lower tool's own ¼λ peaks / ½λ dips as vertical lines (along
    its distance), and the ¼λ / ½λ spacings (`dmap.spacing`, at the robust cell's lower tool) as horizontal
    lines, each family labelled once."""
    out = []
    xlo, xhi = dmap.x.min() - _half_step(dmap.x), dmap.x.max() + _half_step(dmap.x)
    ylo, yhi = dmap.y.min() - _half_step(dmap.y), dmap.y.max() + _half_step(dmap.y)
    families = []
    if dmap.lines:
        r = dmap.lines[0]
        families += [("x", r["peaks_m"], "lower tool ¼λ peaks", "black", "dashed"),
                     ("x", r["dips_m"], "lower tool ½λ dips", DIP, "dotted")]
    if dmap.spacing:
        families += [("y", dmap.spacing["quarter_m"], "¼λ spacings", PEAK, "dashed"),
                     ("y", dmap.spacing["half_m"], "½λ spacings", ACCENT, "dotted")]
    for axis, values, label, color, dash in families:
        inside = [v for v in values if (xlo <= v <= xhi if axis == "x" else ylo <= v <= yhi)]
        for n, v in enumerate(inside):
            pts = ([(v * fx, ylo * fy), (v * fx, yhi * fy)] if axis == "x"
                   else [(xlo * fx, v * fy), (xhi * fx, v * fy)])
            curve = hv.Curve(pts, xd, yd, **({"label": label} if n == 0 else {}))
            out.append(curve.opts(**line_options(backend, color, dash, 2)))
    return out


def heat_map(dmap, system="si", backend="bokeh", framewise=True):
    """DETF on the grid (colour), with the ¼λ peak and ½λ dip lines of each row joined into curves (λ = c/f of
    that row), the best cell (star) and the best robust region (box). A pair map (y: the spacing) draws the
    lower tool's ¼λ/½λ placement lines and the ¼λ/½λ spacing lines instead (`_pair_lines`)."""
    fu = U.label("force", system)
    if dmap is None:
        return placeholder("Press Run map", backend, "x", "y", "DETF design map")
    xd, fx = _dim(dmap.x_key, system)
    yd, fy = _dim(dmap.y_key, system)
    zd = hv.Dimension("detf", label="DETF", unit=fu)
    x, y, z = dmap.x * fx, dmap.y * fy, dmap.detf * U.factor("force", system)
    parts = [hv.QuadMesh((x, y, z), [xd, yd], zd).opts(**options(
        backend, dict(cmap="viridis", colorbar=True), bokeh=dict(tools=["hover"]), mpl=dict()))]
    if dmap.y_key == SPACING:
        parts += _pair_lines(dmap, xd, yd, fx, fy, backend)
    elif dmap.lines:
        on_x = form_key(dmap.x_key) == PLACEMENT  # the lowest tool's distance, with several tools
        fl = U.factor("length", system)
        for name, color, dash in (("peaks_m", PEAK, "dashed"), ("dips_m", DIP, "dotted")):
            for n in range(max(len(r[name]) for r in dmap.lines)):
                along = dmap.x if on_x else dmap.y  # the lines only where the grid is (not stretching its axes)
                lo, hi = along.min() - _half_step(along), along.max() + _half_step(along)
                pts = [(r[name][n] * fl, r["value"] * (fy if on_x else fx)) for r in dmap.lines
                       if len(r[name]) > n and lo <= r[name][n] <= hi]
                pts = pts if on_x else [(b, a) for a, b in pts]
                label = ("¼λ peaks (odd quarter waves)" if name == "peaks_m" else "½λ dips") if n == 0 else None
                curve = hv.Curve(pts, xd, yd, **({"label": label} if label else {}))
                parts.append(curve.opts(**line_options(backend, "black" if name == "peaks_m" else color, dash, 2)))
    b, r = dmap.best, dmap.robust
    parts.append(hv.Scatter([(b["x"] * fx, b["y"] * fy)], xd, yd, label="best cell").opts(**options(
        backend, dict(color="#e7298a", marker="*"), bokeh=dict(size=22), mpl=dict(s=300))))
    sx, sy = _half_step(dmap.x) * fx, _half_step(dmap.y) * fy
    box = (r["x_range"][0] * fx - sx, r["y_range"][0] * fy - sy, r["x_range"][1] * fx + sx, r["y_range"][1] * fy + sy)
    parts.append(hv.Bounds(box).opts(**line_options(backend, "#ff7f00", "solid", 3)))
    parts.append(hv.Scatter([(r["x"] * fx, r["y"] * fy)], xd, yd, label="robust region (centre)").opts(
        **options(backend, dict(color="#ff7f00", marker="s"), bokeh=dict(size=12), mpl=dict(s=80))))
    # Numbers by each quantity's one rounding rule (units.shown), as the summary and the boxes give them.
    title = (f"DETF design map — best {U.shown(b['detf_N'], 'force', system)}; robust region ≥ "
             f"{U.shown(r['region_min_N'], 'force', system)}")
    # matplotlib: the legend below the axes, or it collides with the colour bar on the right; and a square
    # axes, because with a numeric aspect HoloViews draws the colour bar inside the axes.
    opts = frame_options(backend, title, framewise, x=xd, y=yd, height=420,
                         legend_position="right" if backend == "bokeh" else "bottom")
    if backend == "matplotlib":
        opts.update(aspect="square", fig_inches=(8, 6))
    return hv.Overlay(parts).opts(**opts)


def _half_step(v):
    return float(np.min(np.diff(v))) / 2 if len(v) > 1 else 0.5


def band(unc, system="si", backend="bokeh", framewise=True):
    """P10–P90 band of DETF around the placement curve of the case itself, the P50 line, and the robust
    placement (best P10, ≥ 75 m, plateau rule)."""
    fu = U.label("force", system)
    y_dim = hv.Dimension("detf", label="DETF", unit=fu)
    if unc is None:
        return placeholder("Press Run uncertainty", backend, "distance", y_dim, "DETF uncertainty band")
    x_dim, fx = _dim(unc.param, system)
    ff = U.factor("force", system)
    x = unc.values * fx
    parts = []
    if unc.param == PLACEMENT:
        from engine.study import MIN_DISTANCE_FROM_BIT

        parts.append(vspan(0, MIN_DISTANCE_FROM_BIT * fx, backend, color=DIP, alpha=0.08))
    parts.append(hv.Area((x, unc.p10 * ff, unc.p90 * ff), x_dim, [y_dim, "p90"],
                         label=f"P10–P90 over {len(unc.inputs)} samples").opts(**options(
                             backend, dict(color=ACCENT, alpha=0.25), bokeh=dict(line_alpha=0),
                             mpl=dict(edgecolor="none"))))
    parts.append(hv.Curve((x, unc.p50 * ff), x_dim, y_dim, label="P50").opts(
        **line_options(backend, ACCENT, "dashed", 2)))
    if unc.nominal is not None:
        parts.append(hv.Curve((x, unc.nominal * ff), x_dim, y_dim, label="this case").opts(
            **line_options(backend, TOOL, "solid", 2.5)))
        parts.append(hv.Scatter((x, unc.nominal * ff), x_dim, y_dim, label="this case").opts(
            **options(backend, dict(color=TOOL), bokeh=dict(size=6), mpl=dict(s=20))))
    title = "DETF uncertainty band"
    rec = unc.recommendation
    if rec:
        rx = rec["distance_m"] * fx
        parts.append(vline(rx, backend, ACCENT, "solid", 3, 0.5))
        parts.append(hv.Scatter([(rx, rec["p10_N"] * ff)], x_dim, y_dim, label="robust placement (best P10)").opts(
            **options(backend, dict(color=ACCENT, marker="*"), bokeh=dict(size=22), mpl=dict(s=300))))
        title += (f" — robust placement {U.shown(rec['distance_m'], 'length', system)} "
                  f"(P10 {U.shown(rec['p10_N'], 'force', system)})")
    return hv.Overlay(parts).opts(**frame_options(backend, title, framewise, x=x_dim, y=y_dim,
                                                  legend_position="right"))
