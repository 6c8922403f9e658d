"""The result tabs: Results (the WOB comparison and DETF against placement), Parameter sweep (DETF against
another parameter) and Static profile, each plot with an export bar.

The WOB, placement and sweep plots are native Bokeh figures (`plots.bokeh_figures`) whose data is replaced in
place; they draw a run's results as they arrive (the runner's `partial`: the WOB comparison first, then each
sweep point), and the session's results when it ends. The static profile is a DynamicMap fed by a Pipe."""
from __future__ import annotations

import holoviews as hv
import panel as pn

from dashboard import sentences, tools
from dashboard.common import ExportBar, Text, framewise
from dashboard.text import plain
from dashboard.plots import bokeh_figures
from dashboard.plots.layouts import placement_layout, sweep_layout, wob_layout
from dashboard.plots.results import static_profile


class _Live:
    """A DynamicMap drawing `builder(payload)` through a Pipe, for plots whose parts never change."""

    def __init__(self, builder, payload):
        self.pipe = hv.streams.Pipe(data=payload)
        self.dmap = hv.DynamicMap(lambda data: framewise(builder(data)), streams=[self.pipe])

    def send(self, payload):
        self.pipe.send(payload)


class _Drawn:
    """A native figure and the pane that shows it; `draw(key, layout)` redraws only when `key` (what the layout
    is made of, by identity) changed since the last draw."""

    def __init__(self, fig, height):
        self.fig = fig
        self.pane = pn.pane.Bokeh(fig.fig, sizing_mode="stretch_width", height=height + 20)
        self._key = None

    def draw(self, key, make_layout) -> None:
        if self._key is not None and all(a is b or (isinstance(a, (str, float)) and a == b)
                                         for a, b in zip(key, self._key)):
            return  # the same results (by identity), units and marker: nothing to send
        self._key = key
        self.fig.show(make_layout())


def _partial(runner, name):
    """The result `name` of the run in progress so far (None if it has none yet, or without a runner)."""
    return None if runner is None else runner.partial.get(name)


class ResultsView(pn.viewable.Viewer):
    """WOB time series with and without the tool, and DETF versus placement with the recommendation."""

    def __init__(self, session, runner=None, **params):
        super().__init__(**params)
        self.session, self.runner = session, runner
        self.wob = _Drawn(bokeh_figures.WobFigure(), 340)
        self.place = _Drawn(bokeh_figures.CurveFigure("placement"), 340)
        self.summary = Text(self._summary(), sizing_mode="stretch_width", margin=(0, 10))
        self.apply_button = pn.widgets.Button(label="Apply recommended", color="primary", disabled=True, width=200,
                                              description="Move the tool to the recommended placement, at the "
                                                          "nearest connection", css_classes=["detf-apply-rec"])
        self.apply_button.on_click(lambda e: session.apply_recommended())
        self._refresh()
        session.param.watch(self._refresh, ["detf", "placement", "shares", "units", "case"])
        if runner is not None:
            runner.param.watch(self._refresh, ["partial"])

    def _shown(self):
        """(detf, its case, placement sweep) on screen: the running run's so far, else the session's."""
        s = self.session
        d = _partial(self.runner, "detf")
        if d is not None:
            return d, self.runner.partial["case"], _partial(self.runner, "placement") or s.placement
        return s.detf, s.result_cases.get("detf"), _partial(self.runner, "placement") or s.placement

    def _summary(self) -> str:
        s, system = self.session, self.session.units
        detf, detf_case, placement = self._shown()
        lines = []
        if detf is not None:
            lines.append(sentences.detf_line(detf, detf_case, system))
            shares = _partial(self.runner, "shares") or s.shares
            if detf_case is not None and len(detf_case.oscillators) > 1:
                if shares is not None and (s.result_cases.get("shares") is detf_case or
                                           _partial(self.runner, "shares") is not None):
                    each = tools.shares_lines(shares, detf_case, system)
                    lines.append("**What each tool adds** (over the set without it; the shares need not sum to "
                                 "the set's DETF: the tools interact through the string):\n\n"
                                 + "\n".join(f"- {t}" for t in each))
                else:
                    lines.append("*What each tool adds: comes after the WOB comparison (a run of the set "
                                 "without each tool).*")
        if placement is not None and placement.recommendation:
            head, text = sentences.recommendation(placement.recommendation, system, placement)
            lines.append(f"**{head}.** {text}")
            if tools.count(s.case) > 1:  # the sweep moved the lowest tool, the others where the case has them
                lines.append(f"*With {tools.count(s.case)} tools the placement sweep moves the lowest, "
                             f"{tools.word(tools.lowest(s.case))}; the others stay where they are.*")
            words = self._recommended(placement)
            if words is not None:
                lines.append(f"There the tool's lower end is {words['text']}; **Apply recommended** puts it at "
                             f"that connection ({sentences.q(words['snapped_m'], 'length', system, '.1f')} from "
                             "the bit).")
        changes = s.stale_changes(("detf", "placement", "shares"))
        if changes:
            lines.append(f"*The inputs changed since this run ({plain('; '.join(changes))}): press Run to update "
                         "(the report and the results exports say so too).*")
        return "\n\n".join(lines) or "Press **Run** to simulate the case: WOB with and without the tool, and the " \
                                     "placement sweep."

    def _refresh(self, *events):
        s = self.session
        detf, detf_case, placement = self._shown()
        transient = detf_case.numerics.transient if detf_case is not None else None
        # No pn.io.hold here: from a callback a run thread posted, it lost whole updates of a second session.
        self.wob.draw((detf, s.units), lambda: wob_layout(detf, s.units, transient))
        # An edit (a new case) changes this plot only through the 'current' marker.
        current = s.case.oscillator.distance_from_bit if placement is not None else None
        self.place.draw((placement, s.units, current), lambda: placement_layout(placement, s.units, current))
        self.summary.object = self._summary()
        self.apply_button.disabled = not self._can_apply(placement)

    def _recommended(self, placement):
        """`sentences.recommended_words` for the recommendation on screen, computed once per case, units and
        sweep (it lays the string out twice: ≈ 50 ms, and every edit refreshes this view)."""
        s = self.session
        key = getattr(self, "_words_key", (None, None, None))
        if not (key[0] is placement and key[1:] == (s.case.key, s.units)):
            self._words_key = (placement, s.case.key, s.units)
            self._words = sentences.recommended_words(s.case, placement.recommendation, s.units)
        return self._words

    def _can_apply(self, placement) -> bool:
        """A recommendation to go to, and the tool not at its connection already."""
        if placement is None or not placement.recommendation:
            return False
        words = self._recommended(placement)
        return words is not None and abs(words["snapped_m"] - self.session.case.oscillator.distance_from_bit) > 1e-6

    def __panel__(self):
        return pn.Column(
            self.summary, pn.Row(self.apply_button, margin=(0, 10)),
            pn.Row(pn.pane.Markdown("#### DETF versus placement", margin=(0, 10)), pn.HSpacer(),
                   ExportBar("placement", self.session)),
            self.place.pane,
            pn.Row(pn.pane.Markdown("#### WOB with and without the tool", margin=(0, 10)), pn.HSpacer(),
                   ExportBar("wob", self.session)),
            self.wob.pane,
            sizing_mode="stretch_width")


class SweepView(pn.viewable.Viewer):
    """DETF versus a chosen parameter (frequency, force, stiffness, friction, ROP, WOB or placement), with an
    optional family of curves for a second parameter."""

    def __init__(self, session, settings, sweep_button, runner=None, **params):
        super().__init__(**params)
        self.session, self.settings, self.sweep_button, self.runner = session, settings, sweep_button, runner
        self.live = _Drawn(bokeh_figures.CurveFigure("sweep", 400), 400)
        self._refresh()
        session.param.watch(self._refresh, ["sweep", "units"])
        if runner is not None:
            runner.param.watch(self._refresh, ["partial"])

    def _refresh(self, *events):
        sweep, system = _partial(self.runner, "sweep") or self.session.sweep, self.session.units

        def layout():
            if sweep is not None and sweep.key == "oscillator.distance_from_bit":
                return placement_layout(sweep, system)
            return sweep_layout(sweep, system)
        self.live.draw((sweep, system), layout)

    def __panel__(self):
        return pn.Row(
            pn.Column(pn.pane.Markdown("#### Parameter sweep\nRun sweeps these settings too; **Sweep** re-runs "
                                       "only this one.", margin=(0, 10)),
                      self.settings, self.sweep_button, width=380),
            pn.Column(pn.Row(pn.HSpacer(), ExportBar("sweep", self.session)), self.live.pane,
                      sizing_mode="stretch_width"),
            sizing_mode="stretch_width")


class ProfileView(pn.viewable.Viewer):
    """Static soft-string tension and contact force along MD (slack-off at the target WOB), linked in MD.

    Served, the profile of an edit is computed off the event loop on this view's own `runs.Runner` (the one
    mechanism the Torque & drag tab's broomstick and fit use: a thread, progress, Cancel): `background` is the
    session's hook for it. The Torque & drag tab draws the same profile and shows this runner's progress and
    Cancel too. A profile is one soft-string integration, bounded by the case's limits (bit depth at most
    20 km, a survey of at most engine.limits.MAX_SURVEY_STATIONS stations: ≈ 30 000 grid points, ≈ 0.3 s), so
    it takes no compute slot (a Run holding both slots must not hold up an edit's profile)."""

    def __init__(self, session, **params):
        from dashboard.runs.runner import Runner, TabOutbox

        super().__init__(**params)
        self.session = session
        self.top = _Live(lambda d: static_profile(**d)[0], self._payload())
        self.bottom = _Live(lambda d: static_profile(**d)[1], self._payload())
        self.runner = Runner(TabOutbox(self))
        self.runner.status = PROFILE_READY
        self._pending = None    # (compute, apply) of the newest edit while an earlier one still computes
        self._cancelled = None  # (compute, apply) the user cancelled: "Compute again" starts it
        self.cancel_button = pn.widgets.Button(label="Cancel", color="warning", css_classes=["detf-profile-cancel"],
                                               disabled=self.runner.param.running.rx.not_(), width=100)
        self.cancel_button.on_click(lambda e: self.cancel())
        self.again_button = pn.widgets.Button(label="Compute again", color="primary", visible=False, width=140,
                                              css_classes=["detf-profile-again"])  # shown after a Cancel
        self.again_button.on_click(lambda e: self.compute_again())
        self.runner.param.watch(self._next, "running")
        session.param.watch(self._refresh, ["profile", "units"])

    # ---------------------------------------------------------------- the profile's computation
    def background(self, compute, apply, blocking: bool = False) -> None:
        """The session's `background(compute, apply)`: compute() (a static profile) as a job on this view's
        runner, apply(profile) on the event loop when it is done. The newest edit wins: while an earlier
        profile computes (≤ 0.3 s; its result is dropped by `apply` as not the current case's), the newest
        waits and starts when it ends."""
        self._cancelled = None
        self.again_button.visible = False
        if self.runner.running:
            self._pending = (compute, apply)
            return
        self._submit(compute, apply, blocking)

    def _submit(self, compute, apply, blocking=False) -> None:
        from dashboard.runs.jobs import Job, stoppable

        def work(progress, cancel):
            tick = stoppable(progress, cancel)
            tick(0, 2, "the soft string from the bit to surface")
            profile = compute()
            tick(1, 2, "the profile computed, drawing it")  # a Cancel pressed meanwhile drops it here
            return {"profile": profile, "apply": apply}
        self._last = (compute, apply)
        self.runner.wait(1.0)  # a job that has just posted its end may not have returned yet: start refuses then
        self.runner.start([Job("Static profile", None, work, 0, seconds=1.0)], blocking=blocking)

    def _next(self, *events) -> None:
        if self.runner.running:
            return
        if self.runner.status.startswith("Run cancelled") and self._pending is None:
            self._cancelled = self._last
            self.again_button.visible = True
        pending, self._pending = self._pending, None
        if pending is not None:
            self._submit(*pending)

    def cancel(self) -> None:
        """Stop the profile under way: the plots keep the previous one (Compute again starts it anew)."""
        self._pending = None
        self.runner.cancel()

    def compute_again(self, blocking: bool = False) -> bool:
        """Start the profile the user cancelled (False if there is none)."""
        again, self._cancelled = self._cancelled, None
        self.again_button.visible = False
        if again is None:
            return False
        self._submit(*again, blocking=blocking)
        return True

    def show(self, results: dict, case) -> None:
        """A finished profile job (on the event loop): `apply` publishes it if it is still the current case's."""
        results["apply"](results["profile"])

    def status_widgets(self, css_class: str):
        """Progress bar, status and Cancel of the profile's runner (here, and on the Torque & drag tab)."""
        return [self.cancel_button, self.again_button,
                pn.indicators.Progress(value=self.runner.param.progress, max=100, width=160, height=10,
                                       margin=(16, 10)),
                Text(self.runner.param.status.rx.pipe(profile_status).rx.pipe(plain), margin=(0, 10), css_classes=[css_class],
                     sizing_mode="stretch_width")]

    # ---------------------------------------------------------------- display
    def _payload(self):
        s = self.session
        c = s.profile_case or s.case  # the case the profile belongs to: its marker and shoe, never another's
        return {"td": s.profile, "system": s.units, "casing_shoe": c.hole.casing_shoe,
                "tool_md": tools.marks(c, "md")}  # every tool marked (a list with several)

    def _refresh(self, *events):
        p = self._payload()
        self.top.send(p)
        self.bottom.send(p)

    def __panel__(self):
        linked = (self.top.dmap + self.bottom.dmap).cols(1)  # one layout: the MD axes zoom together
        return pn.Column(pn.Row(pn.pane.Markdown("#### Static slack-off profile (soft string)", margin=(0, 10)),
                                pn.HSpacer(), ExportBar("profile", self.session)),
                         pn.Row(*self.status_widgets("detf-profile-status"), sizing_mode="stretch_width"),
                         pn.pane.HoloViews(linked, sizing_mode="stretch_width", height=540),
                         sizing_mode="stretch_width")


PROFILE_READY = "Static profile of the current inputs."


def profile_status(text: str) -> str:
    """The profile runner's status in words for the page: a finished job is "up to date" (the runner words it
    as a run: "Done in 0.0 s (from cache)", since a profile takes no compute slot)."""
    return PROFILE_READY if text.startswith("Done in") else text
