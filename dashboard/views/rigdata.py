"""Rig data tab: a rig's drilling log against the model (engine/rigdata): the rig states in time, the friction
factor over bit depth, the broomstick with the log's off-bottom points, and the model against the log while
sliding; **Use this friction** puts a fitted interval's factor into the case.

The log is read off the event loop (`uploads.off_loop`) and analysed on the tab's own `runs.Runner` (a compute
slot, progress, Cancel), as the Torque & drag tab does. A new well (`Session.case_changed`) drops the log and
everything found in it.
"""
from __future__ import annotations

import pandas as pd
import panel as pn
import param

from dashboard import exports, uploads
from dashboard import units as U
from dashboard.common import OnScreen, Text, ViewExportBar
from dashboard.plots.rigdata import friction_depth, sliding_plot, state_timeline
from dashboard.plots.td import broomstick_plot
from dashboard.runs.jobs import Job, stoppable
from dashboard.runs.runner import Runner, TabOutbox
from dashboard.text import plain
from engine.errors import InputError

PLOTS = {"rig_states": "Rig states", "friction_log": "Friction over depth", "rig_broomstick": "Broomstick with the log",
         "sliding": "Sliding: model against the log"}
HINT = ("Upload a drilling log (CSV/TSV/XLSX, LAS 2/3 or WITSML 1.4.1.1 log: bit depth, hookload, and ideally hole "
        "depth, block position, RPM, WOB; units in the header), then **Analyse**.")


class RigDataView(OnScreen, pn.viewable.Viewer):
    """The Rig data tab."""

    interval = param.Number(default=28.5, bounds=(1.0, 1000.0), doc="Bit-depth interval of each friction fit (m).")
    block_weight = param.Number(default=None, allow_None=True, bounds=(0.0, 1e7),
                                doc="Travelling equipment's weight (kN); blank: estimated from the log.")

    def __init__(self, session, **params):
        super().__init__(**params)
        self.session = session
        self.log = self.filename = self.results = None
        self.upload_box = pn.Column(sizing_mode="stretch_width", margin=0)
        self._new_dropper()
        self.analyse_button = pn.widgets.Button(label="Analyse", color="primary", css_classes=["detf-rig-analyse"])
        self.analyse_button.on_click(lambda e: self.analyse())
        self.friction_choice = pn.widgets.Select(label="Interval", options={}, sizing_mode="stretch_width")
        self.use_button = pn.widgets.Button(label="Use this friction", color="success", disabled=True,
                                            css_classes=["detf-rig-use"])
        self.use_button.on_click(lambda e: self.use_friction())
        self.text = Text(HINT, sizing_mode="stretch_width", css_classes=["detf-rig-summary"])
        self.runner = Runner(TabOutbox(self))
        self.runner.status = "Ready."
        self.analyse_button.disabled = self.runner.param.running
        self.cancel_button = pn.widgets.Button(label="Cancel", color="warning",
                                               disabled=self.runner.param.running.rx.not_())
        self.cancel_button.on_click(lambda e: self.runner.cancel())
        self.panes = {name: pn.pane.HoloViews(self.figure(name), sizing_mode="stretch_width") for name in PLOTS}
        session.param.watch(self._new_well, ["case_changed"])
        session.param.watch(lambda *e: self.when_shown(self._redraw), ["units"])  # off screen: later

    # ---------------------------------------------------------------- actions
    def load_log(self, data: bytes, filename: str) -> bool:
        """Read a drilling log here and now (tests, notebooks); False (previous log kept) if refused. The upload
        widget reads off the event loop instead."""
        from engine.readers.logs import read_log

        try:
            log = read_log(data, filename)
        except InputError as exc:
            self._refused(exc)
            return False
        self._read(filename, log)
        return True

    def _new_dropper(self) -> None:
        """A fresh, empty dropper: chunked (a WITSML log of several MB passes the server's 2 MB message limit in
        0.5 MB pieces) and capped at MAX_LOG_BYTES on the server too."""
        from engine.limits import MAX_LOG_BYTES

        self.upload = uploads.BoundedDropper(
            MAX_LOG_BYTES, on_refused=self._too_large, label="Drop a drilling log here (CSV, LAS, WITSML) or click to browse",
            sizing_mode="stretch_width", height=60, css_classes=["detf-rig-upload"])
        self._seen = {}
        self.upload.param.watch(self._on_upload, "value")
        self.upload_box.objects = [self.upload]

    def _too_large(self, name: str, size: int) -> None:
        from engine.limits import MAX_LOG_BYTES

        self.session.notify("danger", f"Drilling log {name[:60]!r} refused, previous log kept: it is over "
                                      f"{MAX_LOG_BYTES // 2**20} MB (thin the log)")

    def _on_upload(self, event):
        from engine.readers.logs import read_log

        # The dropper keeps every file it was given (in one dict, changed in place): read only new ones.
        files = {n: d for n, d in (event.new or {}).items() if self._seen.get(n) is not d}
        self._seen = dict(event.new or {})
        for name, data in files.items():
            if isinstance(data, str):  # a caller (a test) may give text: the reader takes bytes
                data = data.encode("utf-8")
            uploads.off_loop(lambda data=data, name=name: read_log(data, name),
                             lambda log, name=name: self._read(name, log), self._refused)

    def _read(self, filename: str, log) -> None:
        self.log, self.filename, self.results = log, filename, None
        self.use_button.disabled = True
        self.friction_choice.options = {}
        self.text.object = plain(f"{len(log):,} samples from {filename} ({'; '.join(log.notes)}). Press Analyse.")
        self._redraw()

    def _refused(self, exc: Exception) -> None:
        reason = uploads.refusal_reason(exc)
        self.session.notify("danger", f"Drilling log not loaded, previous log kept: {reason}")

    def analyse(self, blocking: bool = False) -> bool:
        """Start the analysis of the log against the case (False if there is no log: nothing started)."""
        from engine.rigdata.friction import friction_log, movements
        from engine.rigdata.sliding import compare
        from engine.rigdata.states import classify
        from engine.td import broomstick

        if self.log is None:
            self.session.notify("warning", "Upload a drilling log first.")
            return False
        case, log, interval = self.session.case, self.log, float(self.interval)
        block = None if self.block_weight is None else float(self.block_weight) * 1e3

        def compute(progress, cancel):
            tick = stoppable(progress, cancel)
            states = classify(log, block_weight=block)
            out = {"states": states, "points": None, "fits": [], "broom": None, "slides": [], "notes": []}
            if log.time is None:
                out["notes"].append("a depth-indexed log: no friction fit (it needs pickups and slack-offs in time)")
                return {"rig": out}
            points = out["points"] = movements(log, states)
            fits = out["fits"] = friction_log(case, points, interval,
                                              progress=lambda d, n: tick(d, n + 2, f"friction interval {d} of {n}"))
            at = case.with_values({"bit_depth": max(float(points.bit_depth.max()), case.bit_depth)}) \
                if points.bit_depth.max() > case.bit_depth else case
            good = [f.friction_open for f in fits if f.friction_open == f.friction_open]
            frictions = sorted({round(case.hole.friction_open, 4), *([round(good[-1], 4)] if good else [])})
            depths = broomstick.depth_grid(at, max(float(points.bit_depth.min()), interval), interval)
            out["broom"] = broomstick.broomstick(at, frictions, depths).table
            tick(len(fits) + 1, len(fits) + 2, "the sliding intervals")
            try:
                out["slides"] = compare(case, log, states, fits)
            except InputError as exc:
                out["notes"].append(str(exc))
            return {"rig": out}
        job = Job("Rig data", None, compute, 1, seconds=1.0)
        blocking = blocking or not self.runner.served
        return self.runner.start([job], blocking=blocking) and (not blocking or self.runner.progress == 100)

    def show(self, results: dict, case) -> None:
        """A finished analysis (on the event loop): shown if it is for the current case."""
        if case is not self.session.case:
            self.session.notify("warning", "The case changed while the log was analysed: press Analyse again.")
            return
        self.results = results["rig"]
        fits = [f for f in self.results["fits"] if f.friction_open == f.friction_open]
        fl, lu = U.factor("length", self.session.units), U.label("length", self.session.units)
        self.friction_choice.options = {
            f"{f.md_from * fl:.0f}–{f.md_to * fl:.0f} {lu}: μ {f.friction_open:.3f} ± {f.friction_open_uncertainty:.3f}":
            f.friction_open for f in fits}
        if fits:
            self.friction_choice.value = fits[-1].friction_open  # the deepest interval
        self.use_button.disabled = not fits
        self.text.object = self._summary()
        self._redraw()

    def use_friction(self) -> bool:
        """The chosen interval's open-hole friction factor into the case."""
        value = self.friction_choice.value
        if value is None:
            return False
        ok = self.session.update({"hole.friction_open": float(value)})
        if ok:
            self.session.notify("success", f"Open-hole friction factor {value:.3f} from the drilling log set in the case.")
        return ok

    def _new_well(self, *events):
        self.log = self.filename = self.results = None
        self.use_button.disabled = True
        self.friction_choice.options = {}
        self.text.object = HINT
        self._new_dropper()
        self.when_shown(self._redraw)

    # ---------------------------------------------------------------- display
    def _summary(self) -> str:
        from engine.rigdata.sliding import agreement

        r, system = self.results, self.session.units
        ff, fu = U.factor("force", system), U.label("force", system)
        counts = r["states"].counts()
        lines = [f"**{len(self.log):,} samples** from {plain(self.filename)}: " + ", ".join(
                 f"{k.replace('_', ' ')} {v:,}" for k, v in counts.items()) + ".",
                 f"Block weight {r['states'].block_weight * ff:.1f} {fu} ({r['states'].block_weight_source})."]
        fits = [f for f in r["fits"] if f.friction_open == f.friction_open]
        if fits:
            lines.append(f"Friction log: {len(fits)} intervals, open-hole μ from {min(f.friction_open for f in fits):.3f} "
                         f"to {max(f.friction_open for f in fits):.3f}; deepest {fits[-1].friction_open:.3f} ± "
                         f"{fits[-1].friction_open_uncertainty:.3f}.")
        if r["slides"]:
            a = agreement(r["slides"])["wob"]
            lines.append(f"Sliding: {a['intervals']} intervals; model − measured WOB {a['mean_difference'] * ff:+.1f} "
                         f"{fu} on average (RMS {a['rms_difference'] * ff:.1f} {fu}).")
        lines += [plain(n) for n in r["notes"]]
        return "\n\n".join(lines)

    def _redraw(self):
        for name, pane in self.panes.items():
            pane.object = self.figure(name)

    def figure(self, name, backend="bokeh"):
        r, system = self.results or {}, self.session.units
        if name == "rig_states":
            return state_timeline(self.log, r.get("states"), system, backend)
        if name == "friction_log":
            return friction_depth(r.get("fits"), system, backend)
        if name == "rig_broomstick":
            return broomstick_plot(r.get("broom"), r.get("points"), None, system, backend)
        return sliding_plot(r.get("slides"), system, backend)

    def data_frame(self, name) -> pd.DataFrame:
        if not self.results:
            raise InputError("no analysis yet: upload a drilling log and press Analyse")
        s, r = self.session.units, self.results
        fl, ff = U.factor("length", s), U.factor("force", s)
        col = lambda text, dim: U.with_unit(text, dim, s)  # noqa: E731
        if name == "rig_states":
            frame = pd.DataFrame({"time_s": self.log.time} if self.log.time is not None else {})
            frame[col("bit depth", "length")] = self.log.channels["bit_depth"] * fl
            frame[col("hookload", "force")] = self.log.channels["hookload"] * ff
            frame["state"] = r["states"].state
            return frame
        if name == "friction_log":
            return pd.DataFrame([{col("MD from", "length"): f.md_from * fl, col("MD to", "length"): f.md_to * fl,
                                  "friction_open": f.friction_open,
                                  "friction_open_uncertainty": f.friction_open_uncertainty, "points": f.points}
                                 for f in r["fits"]])
        if name == "rig_broomstick":
            p = r["points"]
            if p is None:
                raise InputError("no off-bottom points (a depth-indexed log)")
            return pd.DataFrame({col("bit depth", "length"): p.bit_depth * fl, col("hookload", "force"): p.hookload * ff,
                                 "mode": list(p.mode)})
        return pd.DataFrame([{col("bit depth", "length"): x.bit_depth * fl,
                              col("surface weight", "force"): x.surface_weight * ff,
                              col("WOB measured", "force"): x.wob_measured * ff,
                              col("WOB model", "force"): x.wob_model * ff, "friction_open": x.friction_open}
                             for x in r["slides"]])

    def export(self, name, fmt) -> bytes:
        if fmt == "csv":
            return exports.csv_bytes(self.data_frame(name))
        if fmt in ("png", "svg"):
            exports.load_matplotlib()
            return exports.render(self.figure(name, "matplotlib"), fmt)
        return exports.render(self.figure(name, "bokeh"), fmt)

    def __panel__(self):
        controls = pn.Column(
            pn.pane.Markdown("#### Drilling log", margin=(0, 10)), self.upload_box,
            pn.widgets.FloatInput.from_param(self.param.interval, name="Friction interval (m of bit depth)"),
            pn.widgets.FloatInput.from_param(self.param.block_weight, name="Block weight (kN, blank: from the log)"),
            pn.Row(self.analyse_button, self.cancel_button),
            pn.indicators.Progress(value=self.runner.param.progress, max=100, sizing_mode="stretch_width", height=14),
            Text(self.runner.param.status.rx.pipe(plain), margin=(0, 10)),
            pn.layout.Divider(), self.friction_choice, self.use_button, width=380)
        plots = [pn.Row(pn.pane.Markdown(f"#### {title}", margin=(0, 10)), pn.HSpacer(),
                        ViewExportBar(name, self, PLOTS)) for name, title in PLOTS.items()]
        return pn.Row(controls, pn.Column(self.text, *[item for row, name in zip(plots, PLOTS)
                                                       for item in (row, self.panes[name])],
                                          sizing_mode="stretch_width"), sizing_mode="stretch_width")
