"""The app: a session model, its views (one per tab, `dashboard.views`), the runner, and the template that
lays them out.

    App()             build everything for one session (no server needed; tests use this)
    App().run()       the Run button: DETF at the current placement + placement sweep + parameter sweep
    App().run_sweep() the Sweep button: the parameter sweep only
    build()           the servable template (what `dashboard/main.py` serves)
"""
from __future__ import annotations

import io
import time

import panel as pn

from dashboard import exports, panel_fix, uploads
from dashboard.common import Note, OffLoop
from dashboard.forms import install_typing_guard
from dashboard.runs.jobs import detf_job, shares_jobs, sweep_job, sweeps_job
from dashboard.runs.runner import Runner, timing_log, warm_up_in_background
from dashboard.runs.status import batched, progress_line
from dashboard.state import QUANTITIES, STUDY_TWO_TOOLS, SWEEPABLE, Session, read_case_upload
from dashboard.sweep_settings import SweepSettings
from dashboard.text import plain, quote
from dashboard.views.design_map import MapView
from dashboard.views.gain import GainView
from dashboard.views.operation import OperationView
from dashboard.views.oscillator import OscillatorView
from dashboard.views.results import ProfileView, ResultsView, SweepView
from dashboard.views.string import StringView
from dashboard.views.rigdata import RigDataView
from dashboard.views.td import TorqueDragView
from dashboard.views.trajectory import TrajectoryView
from engine.case import MAX_CASE_BYTES

panel_fix.install()  # before any session: Panel's direct websocket writes could lose a page's last update

TITLE = "DETF · hydraulic oscillator placement"
RESULTS_TAB = 0


class App(pn.viewable.Viewer):
    """All the parts of one session's dashboard."""

    def __init__(self, case=None, **params):
        super().__init__(**params)
        self.session = s = Session(case)
        self.runner = Runner(s)
        self.trajectory = TrajectoryView(s)
        self.string = StringView(s)
        self.oscillator = OscillatorView(s)
        self.operation = OperationView(s)
        self.placement_settings = SweepSettings(s, ["oscillator.distance_from_bit"], prefix="placement")
        self.sweep_settings = SweepSettings(s, [k for k in SWEEPABLE if k != "oscillator.distance_from_bit"]
                                            + ["oscillator.distance_from_bit"])
        self.results = ResultsView(s, self.runner)
        self.profile = ProfileView(s)
        self.torque_drag = TorqueDragView(s, profile=self.profile)  # shows the profile's progress and Cancel
        self.rig_data = RigDataView(s)
        self.gain = GainView(s)
        self.design = MapView(s)  # design map & uncertainty, here or on a dask cluster

        self.run_button = pn.widgets.Button(label="Run", color="primary", height=44,
                                            sizing_mode="stretch_width", disabled=self.runner.param.running)
        self.sweep_button = pn.widgets.Button(label="Sweep", color="primary",
                                              disabled=self.runner.param.running, width=120)
        self.cancel_button = pn.widgets.Button(label="Cancel", color="warning",
                                               disabled=self.runner.param.running.rx.not_(), height=44, width=110)
        self.run_button.on_click(lambda e: self.run())
        self.sweep_button.on_click(lambda e: self.run_sweep())
        self.cancel_button.on_click(lambda e: self.runner.cancel())
        self.sweeps = SweepView(s, self.sweep_settings, self.sweep_button, self.runner)

        # Chunked and capped on the server too (a 25 MB case in one websocket message dropped the session).
        self.case_task = uploads.UploadTask("Case", on_cancel=self._case_cancelled)  # progress and Cancel
        self.case_upload = uploads.BoundedDropper(
            MAX_CASE_BYTES, on_refused=self._case_too_large, on_chunk=self.case_task.receiving, 
            sizing_mode="stretch_width", height=50, label="Open case (JSON): drop it here or click",
            css_classes=["detf-case-dropper", "detf-open-case"])
        self.case_upload.param.watch(self._on_case_upload, "value")
        self.case_download = pn.widgets.FileDownload(
            callback=self._case_file, filename="detf_case.json", label="Save case (JSON)",
            color="default", sizing_mode="stretch_width", css_classes=["detf-save-case"])
        self.report_download = pn.widgets.FileDownload(
            callback=OffLoop(s, self._report, label="Report").download, filename="detf_report.html",  # off the loop
            label="One-page report (HTML)",
            color="success", sizing_mode="stretch_width")
        self.reset_button = pn.widgets.Button(label="Back to the study case", color="light",
                                              sizing_mode="stretch_width")
        self.reset_button.on_click(lambda e: self.reset())
        self.two_tools_button = pn.widgets.Button(label="Study case with two tools", color="light",
                                                  sizing_mode="stretch_width", css_classes=["detf-two-tools"])
        self.two_tools_button.on_click(lambda e: self.session.reset_to_study(STUDY_TWO_TOOLS))
        s.param.watch(self._on_study_setup, "study_setup")
        s.param.watch(self._on_case_changed, "case_changed")
        self.tabs = None

    # ------------------------------------------------------------------ actions
    def _specs(self):
        try:
            return self.placement_settings.spec(), self.sweep_settings.spec()
        except ValueError as exc:
            self.session.notify("danger", f"Not run: {exc}")
            return None

    def run(self, blocking: bool = False) -> bool:
        """DETF at the current placement, then the placement and parameter sweeps (together)."""
        specs = self._specs()
        if specs is None:
            return False
        place, sweep = specs
        self.session.alert = ""  # a new action: an older message is not about it
        case = self.session.case
        label = QUANTITIES[sweep["key"]][0]
        # The WOB comparison first (a few seconds), then both sweeps through one pool of workers.
        jobs = [detf_job(case), *shares_jobs(case),  # with several tools, what each adds
                sweeps_job(case, [("placement", place), ("sweep", sweep)], f"Placement sweep + {label} sweep")]
        if self.tabs is not None:
            self.tabs.active = RESULTS_TAB
        return self.runner.start(jobs, blocking=blocking)

    def run_sweep(self, blocking: bool = False) -> bool:
        specs = self._specs()
        if specs is None:
            return False
        sweep = specs[1]
        self.session.alert = ""
        label = f"{QUANTITIES[sweep['key']][0]} sweep"
        return self.runner.start([sweep_job(self.session.case, sweep, "sweep", label)], blocking=blocking)

    def set_units(self, system: str) -> None:
        """The SI/field switch: every view's changes in one message and one walk of the document (`batched`)."""
        if system != self.session.units:
            t0 = time.perf_counter()
            with batched():
                self.session.units = system
            timing_log.info("units switch: %.3f s on the server", time.perf_counter() - t0)  # the benchmark's

    def reset(self) -> None:
        """Back to the study case: nothing of the well before stays (`Session.case_changed`)."""
        self.session.reset_to_study()

    def _on_case_changed(self, event) -> None:
        """Another well: a run still going was for the old one, and its results must not land on the new one."""
        if self.runner.running:
            self.runner.cancel()

    def _on_case_upload(self, event):
        for name, data in list((event.new or {}).items()):
            if isinstance(data, str):  # the dropper decodes text/* uploads: the case reader wants bytes
                data = data.encode("utf-8")
            name = name or "case.json"
            # Read and checked in a worker thread (a case of 10 MB is seconds of parsing), applied on the loop.
            self.case_task.read(name, lambda data=data, name=name: read_case_upload(data, name),
                                lambda read, data=data, name=name: self._open_case(data, name, read),
                                lambda exc, data=data, name=name: self._open_case(data, name, exc))
        if event.new:
            event.obj.value = {}  # nothing of the upload kept in the widget

    def _open_case(self, data, name, read) -> None:
        # Not batched: a new well batched into one message (Panel's hold) left the result figures' text
        # glyphs without their font size in the browser ("Could not resolve 'normal undefined helvetica'").
        self.session.load_case_bytes(data, name, read)

    def _case_cancelled(self, name) -> None:
        self.case_upload.drop(name)
        self.session.notify("warning", f"Case {quote(name, 80)!r}: upload cancelled, the case is unchanged.")

    def _case_too_large(self, name, size):
        self.session.notify("danger", f"Case {quote(name, 80)!r} not opened: more than "
                                      f"{MAX_CASE_BYTES // 2**20} MB (the limit).")

    def study_block(self) -> dict:
        """The sweep set-up of both sweeps, as the case file's `study` block (SI)."""
        return {**self.placement_settings.study_block(), **self.sweep_settings.study_block()}

    def _case_file(self):
        s = self.session
        self.case_download.filename = exports.filename("case", "json", s)
        try:
            block = self.study_block()
        except ValueError as exc:
            s.notify("warning", f"Saved without the sweep settings ({exc}).")
            block = None
        return io.BytesIO(s.case_bytes(block))

    def _on_study_setup(self, event):
        if event.new:
            self.placement_settings.apply_study(event.new)
            self.sweep_settings.apply_study(event.new)

    def _report(self):
        self.report_download.filename = exports.filename("report", "html", self.session)
        return io.BytesIO(exports.report_html(self.session, calibration=self.torque_drag.fit))

    # ------------------------------------------------------------------ layout
    def sidebar(self):
        s, r = self.session, self.runner
        units = pn.widgets.RadioButtonGroup(options={"SI (m, kN)": "si", "Field (ft, klbf)": "field"},
                                            value=s.units, color="primary", variant="outline",
                                            sizing_mode="stretch_width", name="Units")
        units.param.watch(lambda e: self.set_units(e.new), "value")
        s.param.watch(lambda e: setattr(units, "value", e.new), "units")
        return [
            pn.pane.Markdown("**Units**", margin=(0, 10)), units,
            pn.Row(self.run_button, self.cancel_button, sizing_mode="stretch_width"),
            # One pane for the bar and the status text: a progress report is one Bokeh change, not two
            # (`runs.status`); a Text: a plain Markdown pane re-sent its stylesheets with every report.
            progress_line(r, sizing_mode="stretch_width", margin=(0, 10), name="status",
                          css_classes=["detf-run-status"]),
            pn.layout.Divider(),
            pn.pane.Markdown("**Case file** (the engine's JSON)", margin=(0, 10)),
            self.case_download, self.case_upload, self.case_task.panel(), self.reset_button, self.two_tools_button,
            pn.layout.Divider(),
            pn.pane.Markdown("**For the well plan**", margin=(0, 10)), self.report_download,
            pn.pane.Markdown("Each plot has its own Export button (PNG, SVG, HTML, CSV).",
                             margin=(0, 10), styles={"font-size": "0.85em", "color": "#666"}),
        ]

    def main(self):
        s = self.session
        alert = Note(plain(s.alert), alert_type=s.alert_kind, visible=bool(s.alert), sizing_mode="stretch_width",
                     name="alert", css_classes=["detf-alert"])

        def show(*events):
            alert.param.update(object=plain(s.alert), alert_type=s.alert_kind, visible=bool(s.alert))
        s.param.watch(show, ["alert", "alert_kind"])
        # dynamic=False: every tab is rendered once, at load. With dynamic tabs Panel re-creates a tab's models
        # on each visit, and models re-created that way (then updated, e.g. by a unit switch) had their
        # stylesheets pointed at cdn.holoviz.org (loading.css, markdown.css: failed requests offline); the
        # re-created export buttons and format pickers were also a window for lost downloads.
        # Lazy tabs: only the first tab is rendered at load; each other tab gets its view the first time it is
        # shown, and keeps it (never re-created, unlike dynamic=True). The page is usable in a fraction of the
        # time it takes to render six tabs of plots and tables.
        tabs = self.tab_list()
        self._tab_views = [view for _, view in tabs]
        self._tab_slots = [pn.Column(view if i == 0 else pn.pane.Markdown("Loading…", margin=(0, 10)),
                                     sizing_mode="stretch_width") for i, (_, view) in enumerate(tabs)]
        self._tab_loaded = {0}
        self.tabs = pn.Tabs(*[(title, slot) for (title, _), slot in zip(tabs, self._tab_slots)], dynamic=False,
                            sizing_mode="stretch_width")
        self.tabs.param.watch(lambda e: self.load_tab(e.new), "active")
        self._tell_on_screen(self.tabs.active)
        return [alert, self.tabs]

    def load_tab(self, index: int) -> None:
        """Put tab `index`'s view in place (once), and tell the views that redraw only on screen which one is."""
        self._tell_on_screen(index)
        if index in self._tab_loaded or not 0 <= index < len(self._tab_slots):
            return
        self._tab_loaded.add(index)
        self._tab_slots[index].objects = [self._tab_views[index]]

    def _tell_on_screen(self, index: int) -> None:
        for i, view in enumerate(self._tab_views):
            if hasattr(view, "on_screen"):
                view.on_screen(i == index)

    def tab_list(self) -> list[tuple[str, object]]:
        """The main area's tabs, in order: (title, view). A new view adds one entry here."""
        placement = pn.Column(pn.pane.Markdown("#### Placement sweep (Run)", margin=(0, 10)),
                              self.placement_settings, sizing_mode="stretch_width")
        return [
            ("Results", self.results),
            ("Trajectory", self.trajectory),
            ("String", self.string),
            ("Oscillator & operation", pn.Row(pn.Column(self.oscillator, placement, width=380),
                                              pn.Column(self.operation, width=420), sizing_mode="stretch_width")),
            ("Parameter sweep", self.sweeps),
            ("Static profile", self.profile),
            ("Torque & drag", self.torque_drag),
            ("Rig data", self.rig_data),
            ("Where the gain comes from", self.gain),
            ("Design map & uncertainty", self.design),
        ]

    def template(self):
        # Bootstrap: every asset is served by Panel itself (the Fast templates fetch a Google font), so the
        # page works on a rig-site laptop with no internet and the console stays clean.
        # One root per area (not one per item): Bokeh re-walks the whole document for every root it adds.
        return pn.template.BootstrapTemplate(
            title=TITLE, sidebar=[pn.Column(*self.sidebar(), sizing_mode="stretch_width")],
            main=[pn.Column(*self.main(), sizing_mode="stretch_width")], sidebar_width=330,
            header_background="#3f3a73")

    def __panel__(self):
        return pn.Row(pn.Column(*self.sidebar(), width=330), pn.Column(*self.main(), sizing_mode="stretch_width"))


def build():
    """The servable app for one session (and, with the first session of a server process, the JIT warm-up)."""
    warm_up_in_background()
    pn.extension("tabulator", "filedropper", sizing_mode="stretch_width", notifications=False)
    app = App()
    app.session.background = app.profile.background if app.profile.runner.served else None  # edits' profiles
    install_typing_guard(pn.state.curdoc)
    return app.template()
