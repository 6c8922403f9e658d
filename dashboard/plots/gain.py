"""Where the gain comes from, drawn: the friction the tool frees along MD and how often each part of the
string slides, with and without the tool (HoloViews, both backends).
"""
from __future__ import annotations

import holoviews as hv
import numpy as np

from dashboard import units as U
from dashboard.plots.style import ACCENT, BASE, TOOL, frame_options, line_options, options, placeholder, vline


def gain_plot(gain, system="si", backend="bokeh"):
    """Friction released per length (top) and sliding fraction with / without the tool (bottom) along MD."""
    if gain is None:
        return placeholder("Press Run: the DETF run records where the gain comes from.", backend,
                           U.with_unit("MD", "length", system), "friction released")
    x = hv.Dimension("md", label=U.with_unit("MD", "length", system))
    y = hv.Dimension("released", label=U.with_unit("Friction released", "force_per_length", system))
    s = hv.Dimension("sliding", label="Fraction of time sliding", range=(0, 1.05))
    md = U.to_display(gain.md, "length", system)
    rel = U.to_display(gain.released, "force_per_length", system)
    # Zoom on where something happens: the bins that free (or add) more than 2 % of the peak, padded.
    active = np.flatnonzero(np.abs(gain.released) > 0.02 * np.max(np.abs(gain.released)))
    lo = md[max(0, active[0] - 5)] if active.size else md[0]
    xlim = (float(lo), float(U.to_display(gain.bit_md, "length", system)))
    marks = [vline(float(U.to_display(gain.bit_md, "length", system)), backend, "black", "solid")]
    if gain.tool_md:
        a, b = (float(U.to_display(v, "length", system)) for v in gain.tool_md)
        marks.append(hv.VSpan(a, b).opts(**options(backend, dict(color=TOOL, alpha=0.35))))
    top = hv.Overlay([hv.Area((md, rel), x, y, label="friction released").opts(
        **options(backend, dict(color=ACCENT, alpha=0.5))), *marks]).opts(
        **frame_options(backend, title="Friction released by the tool (tool = orange band, bit = black line)",
                        x=x, y=y, xlim=xlim, legend=False))
    bottom = hv.Overlay([
        hv.Curve((md, gain.sliding_tool), x, s, label="with the tool").opts(**line_options(backend, TOOL)),
        hv.Curve((md, gain.sliding_baseline), x, s, label="without").opts(**line_options(backend, BASE, "dashed")),
        *marks]).opts(**frame_options(backend, title="Fraction of time each part slides", x=x, y=s, xlim=xlim,
                                      height=260, legend_position="bottom_left"))
    return hv.Layout([top, bottom]).cols(1)
