"""Where the gain comes from: the wall friction the tool frees along the string, and how often each part slides.

DETF is large next to the tool's force (≈ 34 kN from a 20 kN tool on the study case) because, in a Coulomb
model, the tool frees the wall friction wherever its wave's velocity beats the ROP: this view shows that
along MD (friction released = mean wall friction without the tool minus with it, per length), with the
sliding fraction of each part of the string, the tool and the bit marked, and the force budget that closes
on the DETF. It reads the session's DETF result (its runs record the per-node friction means).
"""
from __future__ import annotations

import holoviews as hv
import numpy as np
import panel as pn

from dashboard import plots
from dashboard import units as U
from dashboard.text import plain
from dashboard.common import Text
from engine import study


def gain_plot(gain, system="si", backend="bokeh"):
    """Friction released per length (top) and sliding fraction with / without the tool (bottom) along MD."""
    if gain is None:
        return plots.placeholder("Press Run: the DETF run records where the gain comes from.", backend,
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
    marks = [plots._vline(float(U.to_display(gain.bit_md, "length", system)), backend, "black", "solid")]
    if gain.tool_md:
        a, b = (float(U.to_display(v, "length", system)) for v in gain.tool_md)
        marks.append(hv.VSpan(a, b).opts(**plots._opts(backend, dict(color=plots.TOOL, alpha=0.35))))
    top = hv.Overlay([hv.Area((md, rel), x, y, label="friction released").opts(
        **plots._opts(backend, dict(color=plots.ACCENT, alpha=0.5))), *marks]).opts(
        **plots._frame_opts(backend, title="Friction released by the tool (tool = orange band, bit = black line)",
                            x=x, y=y, xlim=xlim, legend=False))
    bottom = hv.Overlay([
        hv.Curve((md, gain.sliding_tool), x, s, label="with the tool").opts(**plots._line(backend, plots.TOOL)),
        hv.Curve((md, gain.sliding_baseline), x, s, label="without").opts(**plots._line(backend, plots.BASE, "dashed")),
        *marks]).opts(**plots._frame_opts(backend, title="Fraction of time each part slides", x=x, y=s, xlim=xlim,
                                          height=260, legend_position="bottom_left"))
    return hv.Layout([top, bottom]).cols(1)


def gain_text(gain, case, system="si") -> str:
    """The budget in words: friction freed, the hookload change, and the placement in the driller's words."""
    if gain is None or case is None:
        return ""
    b = gain.budget
    fu = U.label("force", system)

    def f(key):
        return f"{U.to_display(b[key], 'force', system):,.1f} {fu}"

    basis = case.detf_basis
    lines = [f"**DETF {f('detf_N')}** = friction freed along the string {f('released_total_N')}"
             + (f" + the driller's extra slack-off {U.to_display(-b['hookload_change_N'], 'force', system):,.1f} {fu}"
                " (each run holds the hookload of the target WOB; the heavier tool string needs less)"
                if basis == "static_wob" else " (the tool run keeps the baseline's hookload)")
             + f"; the rest (tool weight along the hole, mud drag, pulser mean) is "
               f"{U.to_display(b['detf_N'] - b['released_total_N'] + b['hookload_change_N'], 'force', system):,.2f} {fu}.",
             f"DETF basis: **{basis}**. Placement: {plain(study.placement_words(case, system)['text'])}."]
    return "\n\n".join(lines)


class GainView(pn.viewable.Viewer):
    """The 'where the gain comes from' tab: updates when the session's DETF result or the units change."""

    def __init__(self, session, **params):
        super().__init__(**params)
        self.session = session
        self.plot = pn.pane.HoloViews(gain_plot(None, session.units), sizing_mode="stretch_width")
        self.text = Text("", sizing_mode="stretch_width", margin=(0, 10))
        self._shown = None  # (detf result, units) on screen: a re-published cached result is not redrawn
        session.param.watch(lambda *e: self._refresh(), ["detf", "units"])
        self._refresh()

    def gain(self):
        d = self.session.detf
        if d is None or d.tool.friction is None or d.baseline.friction is None:
            return None
        return study.friction_release(d)

    def _refresh(self):
        s = self.session
        if self._shown is not None and self._shown[0] is s.detf and self._shown[1] == s.units:
            return
        self._shown = (s.detf, s.units)
        g = self.gain()
        self.plot.object = gain_plot(g, s.units)
        self.text.object = gain_text(g, s.result_cases.get("detf"), s.units)

    def __panel__(self):
        return pn.Column(pn.pane.Markdown("#### Where the gain comes from", margin=(0, 10)), self.text, self.plot,
                         sizing_mode="stretch_width")
