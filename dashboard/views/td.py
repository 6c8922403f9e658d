"""Torque & drag tab: the buckling profile, the broomstick chart with measured hookloads, and the friction
calibration ("use these friction factors" sets them in the case).

The plots are drawn by `plots.td`; the view keeps its own results (chart, measured points, fit) and exports
each plot as PNG/SVG/HTML/CSV. Drawing and fitting run off the event loop on the tab's own `runs.Runner` (the
one the Run button and the design map use: a compute slot, progress, Cancel), so a large chart or fit never holds
up another user's page; both are bounded by `engine.limits` before any hookload is computed.
"""
from __future__ import annotations

import re

import pandas as pd
import panel as pn
import param

from dashboard import exports, uploads
from dashboard import units as U
from dashboard.common import Live, OnScreen, Text, ViewExportBar
from dashboard.plots.td import BroomFigure, broomstick_plot, buckling_profile
from dashboard.runs.jobs import Job, stoppable
from dashboard.runs.runner import Runner, TabOutbox
from dashboard.text import plain, quote
from engine.errors import InputError

TD_PLOTS = {"buckling": "Buckling profile", "broomstick": "Broomstick chart"}

# The engine's sentences quote forces in kN and depths as "MD … m" (a fit's warning, a lock-up reason):
# re-shown in the display units by the quantities' rounding rules.
ENGINE_FORCE = re.compile(r"(-?\d+(?:\.\d+)?) kN\b")
ENGINE_MD = re.compile(r"MD (\d+(?:\.\d+)?) m\b")


def in_display_units(text: str, system: str) -> str:
    """An engine sentence with its kN and "MD … m" figures in `system`'s units (and rounding)."""
    text = ENGINE_MD.sub(lambda m: f"MD {U.shown(float(m.group(1)), 'length', system)}", text)
    return ENGINE_FORCE.sub(lambda m: U.shown(float(m.group(1)) * 1e3, "force", system), text)


def _tool_md(case):
    from dashboard.tools import marks

    return marks(case, "md")  # every tool (a list with several)


# A fit's evaluations are not known before it ends: the bar assumes five Gauss-Newton iterations (what sound fits
# take, see engine.limits) and, past them, stays just short of the end.
TYPICAL_FIT_ITERATIONS = 5


class TorqueDragView(OnScreen, pn.viewable.Viewer):
    """The Torque & drag tab."""

    frictions = param.String(default="0.2, 0.3, 0.4", doc="Open-hole friction factors of the broomstick curves.")
    step = param.Number(default=100.0, bounds=(10.0, 1000.0), doc="Bit-depth step of the broomstick (m).")
    fit_what = param.Selector(default="friction_open", objects={"open hole": "friction_open",
                                                               "cased and open hole": "friction_cased,friction_open"},
                              doc="Which friction factors the calibration fits.")

    def __init__(self, session, profile=None, **params):
        super().__init__(**params)
        self.session = session
        self.profile_view = profile  # views.results.ProfileView: the profile's runner (progress, Cancel), if given
        self.chart = None        # broomstick table (SI)
        self.measured = None     # engine.readers.hookloads.Measured
        self.fit = None          # engine.td.calibrate.Calibration
        self.fitted = None       # broomstick table at the fitted factors
        self.limits = None       # (LockupLimits, hookload with helical contact or None, hookload) of the case
        # Live: a DynamicMap fed through a Pipe, so an edit of the case updates the figures in place (a new
        # pane object per edit re-renders the whole bokeh figure on every keystroke of every tab).
        self.profile_live = Live(lambda d: buckling_profile(**d), self._profile_payload(), 360)
        # The broomstick on the page is a native Bokeh figure updated in place (a HoloViews redraw of a large chart
        # held the event loop for seconds); the exports draw it with HoloViews (`_broom_obj`).
        self.broom_fig = BroomFigure(400)
        self.broom_fig.show(**self._broom_payload())
        self.broom_pane = pn.pane.Bokeh(self.broom_fig.fig, sizing_mode="stretch_width", height=420)
        self.summary = Text(self._summary_text(), sizing_mode="stretch_width")
        self.fit_text = Text("Upload measured hookloads (CSV/XLSX: bit depth, hookload, mode; units "
                             "in the header), then **Fit**.", sizing_mode="stretch_width")
        self.upload = pn.widgets.FileInput(accept=".csv,.tsv,.txt,.xlsx", sizing_mode="stretch_width",
                                           css_classes=["detf-td-upload"])
        self.upload.param.watch(self._on_upload, "value")
        # The read's progress and Cancel (a Cancel keeps the previous points; the read's late answer is ignored).
        self.upload_task = uploads.UploadTask("Hookloads", on_cancel=self._upload_cancelled)
        self._quiet_cancel = False
        self.draw_button = pn.widgets.Button(label="Draw broomstick", color="primary")
        self.draw_button.on_click(lambda e: self.draw())
        self.fit_button = pn.widgets.Button(label="Fit friction", color="primary")
        self.fit_button.on_click(lambda e: self.calibrate())
        self.use_button = pn.widgets.Button(label="Use these friction factors", color="success", disabled=True)
        self.limits_button = pn.widgets.Button(label="Lock-up limits", color="primary")
        self.limits_button.on_click(lambda e: self.lockup())
        self.use_button.on_click(lambda e: self.use_fit())
        # The bit-depth step in the display unit (the parameter stays SI): relabelled and re-shown on a unit
        # switch, by the length's rounding rule; a typed value is converted back.
        self.step_box = pn.widgets.FloatInput(css_classes=["detf-td-step"], sizing_mode="stretch_width")
        self._show_step()
        self.step_box.param.watch(self._step_typed, "value")
        self.param.watch(lambda e: self._show_step(), "step")
        self.runner = Runner(TabOutbox(self))
        self.runner.status = "Ready: Draw broomstick, or upload hookloads and Fit friction."
        for b in (self.draw_button, self.fit_button, self.limits_button):
            b.disabled = self.runner.param.running
        self.cancel_button = pn.widgets.Button(label="Cancel", color="warning", css_classes=["detf-td-cancel"],
                                               disabled=self.runner.param.running.rx.not_())
        self.cancel_button.on_click(lambda e: self.runner.cancel())
        # Redrawn only while on screen (`OnScreen`): hidden, a new profile waits for the tab to be shown, so an
        # edit on another tab does not pay for this tab's curves (≈ 70 ms of its round trip).
        session.param.watch(self._refresh, ["profile", "units"])
        session.param.watch(self._stale, ["case"])
        session.param.watch(self._new_well, ["case_changed"])
        session.param.watch(self._units, ["units"])

    # ---------------------------------------------------------------- actions
    def _frictions(self):
        from engine.values import parse_values

        return parse_values(self.frictions, "dimensionless", "friction factors")

    def _start(self, job: Job, blocking: bool) -> bool:
        """Run `job` on the tab's runner; blocking (always without a server: tests and notebooks), True only if
        it succeeded."""
        blocking = blocking or not self.runner.served
        return self.runner.start([job], blocking=blocking) and (not blocking or self.runner.progress == 100)

    def draw(self, blocking: bool = False) -> bool:
        """Start drawing the broomstick at the friction factors typed (False if refused: nothing started)."""
        from engine.limits import check_broomstick
        from engine.td import broomstick

        case = self.session.case
        try:
            frictions = self._frictions()
            depths = broomstick.depth_grid(case, None, self.step)
            check_broomstick(len(frictions), len(depths), "open-hole friction factors")  # at once, by its box
        except InputError as exc:
            self.session.notify("danger", f"Broomstick not drawn: {exc}")
            return False

        def compute(progress, cancel):
            tick = stoppable(progress, cancel)
            return broomstick.broomstick(case, frictions, depths, progress=lambda d, n: tick(
                d, n, f"{d} of {n} bit depths ({len(frictions)} friction factors x {len(depths)})")).table
        return self._start(Job("Broomstick", "chart", compute, len(frictions) * len(depths), seconds=1.0), blocking)

    def lockup(self, blocking: bool = False) -> bool:
        """Start computing both lock-up limits of the case sliding in (and, with the helical contact off, what
        it would change): engine.td.wob_transfer.lockup_limits, ≈ 100 soft-string runs."""
        from engine import study
        from engine.td import wob_transfer

        case = self.session.case

        def compute(progress, cancel):
            tick = stoppable(progress, cancel)
            limits = wob_transfer.lockup_limits(case, progress=tick)
            off = study.torque_drag(case).hookload
            on = None if limits.with_helical is None else study.torque_drag(
                case.with_value("numerics.helical_contact", True)).hookload
            return limits, on, off
        return self._start(Job("Lock-up limits", "limits", compute, 4, seconds=1.0), blocking)

    def load_measured(self, data: bytes, filename: str) -> bool:
        """Read measured hookloads here and now and show them; False (previous points kept) if refused.
        The upload widget reads off the event loop instead (`_on_upload`)."""
        from engine.readers.hookloads import read_measured

        try:
            measured = read_measured(data, filename)
        except InputError as exc:
            self._measured_refused(exc)
            return False
        self._measured_read(filename, measured)
        return True

    def _show_step(self) -> None:
        system = self.session.units
        lo, hi = (U.to_display(b, "length", system) for b in self.param.step.bounds)
        shown = round(U.to_display(self.step, "length", system), U.decimals("length", system))
        self._step_shown = shown
        self.step_box.param.update(label=U.with_unit("Bit-depth step", "length", system), value=shown,
                                   start=round(lo, 1), end=round(hi, 1), step=round(U.to_display(10.0, "length",
                                                                                                 system), 1))

    def _step_typed(self, event) -> None:
        if event.new is None or event.new == self._step_shown:
            return  # blank, or our own redraw
        si = U.from_display(float(event.new), "length", self.session.units)
        lo, hi = self.param.step.bounds
        if not lo - 1e-6 <= si <= hi + 1e-6:
            self.session.notify("danger", f"Not applied: Bit-depth step: {U.shown(si, 'length', self.session.units)} "
                                          f"is outside {U.shown(lo, 'length', self.session.units)} to "
                                          f"{U.shown(hi, 'length', self.session.units)}; the step is kept.")
            self._show_step()
            return
        self.step = min(hi, max(lo, si))

    def _on_upload(self, event):
        if not event.new:
            return
        self.read_upload(self.upload.filename or "hookloads.csv", event.new)

    def read_upload(self, filename: str, data: bytes, blocking: bool | None = None) -> None:
        """Read an uploaded hookload file in a worker thread (with a time limit: parsing a large file on the
        loop froze every user's page), shown by `upload_task` with Cancel; the points are applied on the event
        loop unless cancelled meanwhile. `blocking`: as `uploads.off_loop`."""
        from engine.readers.hookloads import read_measured

        self.upload_task.read(filename, lambda: read_measured(data, filename),
                              lambda measured: self._measured_read(filename, measured), self._measured_refused,
                              blocking=blocking)

    def _upload_cancelled(self, name: str) -> None:
        self.upload.param.update(value=None, filename=None)
        if not self._quiet_cancel:
            self.session.notify("warning", f"Hookloads {quote(name, 80)!r}: upload cancelled, previous points kept.")

    def _measured_read(self, filename: str, measured) -> None:
        self.measured, self.fit, self.fitted = measured, None, None
        self.use_button.disabled = True
        self.fit_text.object = plain(f"{len(measured)} measured points from {filename} "
                                     f"({'; '.join(measured.notes)}).")
        self._redraw()

    def _measured_refused(self, exc: Exception) -> None:
        reason = uploads.refusal_reason(exc)
        self.session.notify("danger", f"Measured hookloads not loaded, previous points kept: {reason}")

    def calibrate(self, blocking: bool = False) -> bool:
        """Start the friction fit to the measured hookloads (False if there are none: nothing started)."""
        from engine.td import broomstick
        from engine.td.calibrate import calibrate

        if self.measured is None:
            self.session.notify("warning", "Upload measured hookloads first.")
            return False
        case, measured, fit_what = self.session.case, self.measured, tuple(self.fit_what.split(","))
        # Evaluations expected (bar only): each iteration a Jacobian column per factor and a step, then the
        # final Jacobian, then one more "evaluation" for the fitted curve.
        expected = 1 + (1 + len(fit_what)) * TYPICAL_FIT_ITERATIONS + len(fit_what) + 1

        step = self.step

        def compute(progress, cancel):
            tick = stoppable(progress, cancel)

            def report(e, d, n):
                tick(min(e - 1 + d / n, expected - 0.5), expected, f"model evaluation {e}, bit depth {d} of {n}")
            fit = calibrate(case, measured, fit_what, progress=report)
            fitted_case = fit.case(case)
            depths = broomstick.depth_grid(fitted_case, None, step)
            table = broomstick.hookloads(fitted_case, depths, progress=lambda d, n: tick(
                expected - 1 + d / n, expected, f"the fitted curve, bit depth {d} of {n}"))
            return {"fit": fit, "fitted": pd.DataFrame({"bit_depth": depths, **table})}
        return self._start(Job("Fit friction", None, compute, len(measured) * expected, seconds=1.0), blocking)

    def show(self, results: dict, case) -> None:
        """A finished job's results (on the event loop): shown if they are for the current case."""
        if case is not self.session.case:
            self.session.notify("warning", "The case changed while the torque & drag ran: its result was for the "
                                           "previous case and is not shown (press the button again).")
            return
        if "chart" in results:
            self.chart = results["chart"]
            self._redraw()
        if "limits" in results:
            self.limits = results["limits"]
            self.summary.object = self._summary_text()
        if "fit" in results:
            if results["fit"].measured is not self.measured:
                self.session.notify("warning", "New measured hookloads came while the fit ran: it was for the "
                                               "previous ones and is not shown (press Fit friction again).")
                return
            self._show_fit(results["fit"], results["fitted"])

    def _fit_words(self) -> str:
        """The fit in words, its RMS residual in the display unit (re-shown on a unit switch)."""
        fit = self.fit
        values = ", ".join(f"{k.replace('friction_', 'μ ')} = {v:.3f} ± {fit.errors[k]:.3f}"
                           for k, v in fit.values.items())
        system = self.session.units
        return plain(f"Fit: {values}; RMS residual {U.shown(fit.rms, 'force', system)} over "
                     f"{len(fit.residual)} points."
                     + "".join(f" Warning: {in_display_units(w, system)}." for w in fit.warnings))

    def _show_fit(self, fit, fitted) -> None:
        self.fit, self.fitted = fit, fitted
        self.fit_text.object = self._fit_words()
        if fit.warnings:
            self.session.notify("warning", "Fitted, but: " + "; ".join(in_display_units(w, self.session.units)
                                                                        for w in fit.warnings) + ".")
        self.use_button.disabled = False
        self._redraw()

    def use_fit(self, blocking: bool = False) -> bool:
        if self.fit is None:
            return False
        values = dict(self.fit.values)
        ok = self.session.update({f"hole.{k}": float(v) for k, v in values.items()})
        if ok:
            self.session.notify("success", "Friction factors from the calibration set in the case: "
                                + ", ".join(f"{k} {v:.3f}" for k, v in values.items()))
            self.draw(blocking)  # the chart at the case's new friction factors
        return ok

    # ---------------------------------------------------------------- display
    def _profile_payload(self):
        s = self.session
        return {"td": s.profile, "system": s.units, "tool_md": _tool_md(s.case), "casing_shoe": s.case.hole.casing_shoe}

    def _broom_payload(self):
        return {"table": self.chart, "measured": self.measured, "fitted": self.fitted, "system": self.session.units}

    def _profile_obj(self, backend="bokeh"):
        return buckling_profile(backend=backend, **self._profile_payload())

    def _broom_obj(self, backend="bokeh"):
        return broomstick_plot(backend=backend, **self._broom_payload())

    def _summary_text(self):
        td, system = self.session.profile, self.session.units
        if td is None or td.helical_load is None:
            return ""
        length = lambda v: U.shown(v, "length", system)  # noqa: E731  (the length's rounding rule)
        rows = [f"- {state} from {U.fmt_number(U.to_display(a, 'length', system), decimals=U.decimals('length', system))}"
                f" to {length(b)}" for a, b, state in td.intervals] or ["- none"]
        margin = "lock-up" if td.locked else U.shown(td.helical_margin, "force", system)
        mode = "on" if td.helical_contact else "off (numerics.helical_contact)"
        return ("**Buckled intervals** (static slack-off at the target WOB)\n\n" + "\n".join(rows)
                + f"\n\nSmallest margin to helical buckling: {margin}. Helical contact force in T&D and the "
                  f"dynamics: {mode}.\n\n" + self._limits_text(system))

    def _limits_text(self, system):
        """Both lock-up limits (and what helical contact would change), once computed for this case, in the
        display units by their rounding rule (the engine's reason quotes a lock-up MD in m: re-shown)."""
        if self.limits is None:
            return ("**Lock-up limits**: press *Lock-up limits* (highest reachable WOB, and where dWOB/dS falls "
                    "below 0.1).")
        force = lambda v: U.shown(v, "force", system)  # noqa: E731
        delta = lambda v: ("+" if v >= 0 else "") + force(v)  # noqa: E731

        def reason(text):
            return in_display_units(text, system)
        lim, on, off = self.limits
        text = (f"**Lock-up limits** (sliding in): highest reachable WOB {force(lim.wob_max)} "
                f"({reason(lim.max_reason)}); "
                f"WOB where dWOB/dS falls below {lim.threshold:g} (a project choice) {force(lim.wob_practical)} "
                f"({reason(lim.practical_reason)}).")
        h = lim.with_helical
        if h is not None:
            text += (f" With the helical contact on (off here): hookload {force(on)} ({delta(on - off)}), "
                     f"highest reachable WOB {force(h.wob_max)} ({delta(h.wob_max - lim.wob_max)}), "
                     f"dWOB/dS below {h.threshold:g} from {force(h.wob_practical)} "
                     f"({delta(h.wob_practical - lim.wob_practical)}).")
        return text

    def _redraw(self):
        self.broom_fig.show(**self._broom_payload())

    def _units(self, *events) -> None:
        """A unit switch: the step box and the fit's words in the new units (drawn or not: they are text)."""
        self._show_step()
        if self.fit is not None:
            self.fit_text.object = self._fit_words()

    def _refresh(self, *events):
        if not self._shown_now:  # hidden: the profile and the broomstick both catch up when shown
            self.when_shown(self._show_profile)
            self.when_shown(self._redraw)
            return
        self._show_profile()
        if any(e.name == "units" for e in events):
            self._redraw()

    def _show_profile(self):
        self.profile_live.send(self._profile_payload())
        self.summary.object = self._summary_text()

    def _stale(self, *events):
        """A new case: the chart and the fit were for the previous one (the measured points stay)."""
        if self.limits is not None:
            self.limits = None
            self.summary.object = self._summary_text()
        if self.chart is not None or self.fitted is not None:
            self.chart, self.fitted = None, None
            self._redraw()

    def _new_well(self, *events):
        """Another well (`Session.case_changed`): its measured points, fit, chart and upload were the old one's."""
        self.chart = self.measured = self.fit = self.fitted = None
        self.use_button.disabled = True
        self.fit_text.object = ("Upload measured hookloads (CSV/XLSX: bit depth, hookload, mode; units in the header), "
                                "then **Fit**.")
        if self.upload_task.running:  # a file of the old well still being read: its points are not this well's
            self._quiet_cancel = True
            try:
                self.upload_task.cancel()
            finally:
                self._quiet_cancel = False
        self.upload.param.update(value=None, filename=None)
        self.upload.clear()
        self._redraw()

    # ---------------------------------------------------------------- exports
    def figure(self, name, backend="bokeh"):
        return {"buckling": self._profile_obj, "broomstick": self._broom_obj}[name](backend)

    def data_frame(self, name) -> pd.DataFrame:
        s = self.session.units
        fl, ff = U.factor("length", s), U.factor("force", s)
        col = lambda text, dim: U.with_unit(text, dim, s)  # noqa: E731
        if name == "buckling":
            td = self.session.profile
            from engine.td.buckling import STATE_NAMES

            return pd.DataFrame({col("MD", "length"): td.md * fl, col("tension", "force"): td.tension * ff,
                                 col("sinusoidal buckling load", "force"): td.sinusoidal_load * ff,
                                 col("helical buckling load", "force"): td.helical_load * ff,
                                 "buckling state": [STATE_NAMES[k] for k in td.buckling_state]})
        if self.chart is None:
            raise InputError("no broomstick yet: press Draw broomstick first")
        t = self.chart
        return pd.DataFrame({"friction_open": t["friction_open"], col("bit depth", "length"): t["bit_depth"] * fl,
                             **{col(m, "force"): t[m] * ff for m in ("pickup", "slackoff", "rotating")}})

    def export(self, name, fmt) -> bytes:
        if fmt == "csv":
            return self.data_frame(name).to_csv(index=False).encode()
        if fmt in ("png", "svg"):
            exports.load_matplotlib()
            return exports.render(self.figure(name, "matplotlib"), fmt)
        return exports.render(self.figure(name, "bokeh"), fmt)

    def __panel__(self):
        controls = pn.Column(
            pn.pane.Markdown("#### Broomstick", margin=(0, 10)),
            pn.widgets.TextInput.from_param(self.param.frictions, name="Open-hole friction factors",
                                            css_classes=["detf-td-frictions"]),
            self.step_box,
            self.draw_button,
            pn.layout.Divider(),
            pn.pane.Markdown("#### Lock-up limits (sliding in)", margin=(0, 10)), self.limits_button,
            pn.layout.Divider(),
            pn.pane.Markdown("#### Calibrate friction from measured hookloads", margin=(0, 10)),
            self.upload, self.upload_task.panel(margin=(0, 0, 4, 0)),
            pn.widgets.RadioButtonGroup.from_param(self.param.fit_what, name="Fit"),
            pn.Row(self.fit_button, self.use_button), self.fit_text,
            pn.layout.Divider(),
            pn.Row(self.cancel_button),
            pn.indicators.Progress(value=self.runner.param.progress, max=100, sizing_mode="stretch_width", height=14),
            # The status quotes user text (a refused run's message): shown as text, never as markup.
            Text(self.runner.param.status.rx.pipe(plain), margin=(0, 10), css_classes=["detf-td-status"]),
            width=380)
        plots_col = pn.Column(
            pn.Row(pn.pane.Markdown("#### Buckling along the string", margin=(0, 10)), pn.HSpacer(),
                   ViewExportBar("buckling", self, TD_PLOTS)),
            *([] if self.profile_view is None else
              [pn.Row(*self.profile_view.status_widgets("detf-td-profile-status"), sizing_mode="stretch_width")]),
            self.profile_live.pane, self.summary,
            pn.Row(pn.HSpacer(), ViewExportBar("broomstick", self, TD_PLOTS)), self.broom_pane, sizing_mode="stretch_width")
        return pn.Row(controls, plots_col, sizing_mode="stretch_width")
