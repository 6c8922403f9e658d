"""Where the gain comes from: the wall friction the tool frees along the string, and how often each part slides.

DETF is large next to the tool's force (≈ 34 kN from a 20 kN tool on the study case) because, in a Coulomb
model, the tool frees the wall friction wherever its wave's velocity beats the ROP: this view shows that
along MD (friction released = mean wall friction without the tool minus with it, per length), with the
sliding fraction of each part of the string, the tool and the bit marked, and the force budget that closes
on the DETF. It reads the session's DETF result (its runs record the per-node friction means); the plot is
`plots.gain`.
"""
from __future__ import annotations

import panel as pn

from dashboard import units as U
from dashboard.common import OnScreen, Text
from dashboard.plots.gain import gain_plot
from dashboard.text import plain
from engine import study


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


class GainView(OnScreen, pn.viewable.Viewer):
    """The 'where the gain comes from' tab: updates when the session's DETF result or the units change."""

    def __init__(self, session, **params):
        super().__init__(**params)
        self.session = session
        self.plot = pn.pane.HoloViews(gain_plot(None, session.units), sizing_mode="stretch_width")
        self.text = Text("", sizing_mode="stretch_width", margin=(0, 10))
        self._shown = None  # (detf result, units) on screen: a re-published cached result is not redrawn
        session.param.watch(lambda *e: self.when_shown(self._refresh), ["detf", "units"])  # off screen: later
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
