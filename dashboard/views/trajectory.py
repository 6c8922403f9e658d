"""Trajectory: survey upload (CSV/TSV/TXT/XLSX/LAS exports), bit depth, a preview table, plan and
vertical-section plots and the DLS along the hole."""
from __future__ import annotations

import panel as pn
import param

from dashboard import uploads
from dashboard.common import HEADER_WRAP, ExportBar, OnScreen, Text
from dashboard.forms import QuantityForm, TypedBox, quantity
from dashboard.plots.bokeh_figures import DlsFigure, PathFigure
from dashboard.plots.layouts import trajectory_layout
from dashboard.plots.well import section_azimuth, trajectory_frame
from dashboard.text import plain, quote
from engine.readers.surveys import read_survey
from engine.readers.tables import MAX_SURVEY_BYTES

ACCEPTED = [".csv", ".tsv", ".txt", ".xlsx", ".xlsm", ".las"]


class TrajectoryView(OnScreen, QuantityForm):
    """The well's survey and where the bit is."""

    bit_depth = quantity("bit_depth")
    md_unit = param.Selector(default="auto", objects=["auto", "m", "ft", "usft"], label="MD unit if the file has none",
                             doc="Used only when the file states no depth unit (then metres are assumed).")
    vs_azimuth = param.Number(default=None, allow_None=True, softbounds=(0, 360),
                              label="Vertical-section azimuth (°)", doc="Blank: towards the bit.")

    def __init__(self, session, **params):
        super().__init__(session, **params)
        self.upload_box = pn.Column(sizing_mode="stretch_width", margin=0)
        # The upload's progress (parts received, reading, applying) and its Cancel: nothing of a cancelled
        # survey is applied, the previous trajectory stays.
        self.upload_task = uploads.UploadTask("Survey", on_cancel=self._upload_cancelled)
        self._new_dropper()
        self.azimuth_box = TypedBox(label=self.param.vs_azimuth.label, width=200,
                                    description=self.param.vs_azimuth.doc, css_classes=["detf-vs-azimuth"])
        self.azimuth_box.param.watch(self._on_azimuth_text, "value")
        self.table = pn.widgets.Tabulator(trajectory_frame(session.trajectory, session.units), disabled=True,
                                          show_index=False, height=280, sizing_mode="stretch_width",
                                          layout="fit_columns", configuration=HEADER_WRAP, sortable=False, theme="simple",
                                          formatters=self._formatters())
        self.source = Text(self._source_text(), sizing_mode="stretch_width", margin=(0, 10))
        self.export_bar = ExportBar("trajectory", session)
        self.name_box = TypedBox(label="Well / case name", value=session.case.name,
                                 description="Goes into the case file's name, the report and the export file names.",
                                 sizing_mode="stretch_width", css_classes=["detf-case-name"])
        self.name_box.param.watch(self._on_name, "value")
        self.bit_button = pn.widgets.Button(label=self._bit_label(), color="warning", sizing_mode="stretch_width",
                                            disabled=session.suggested_bit_depth is None,
                                            css_classes=["detf-use-last-station"])
        self.bit_button.on_click(lambda e: session.use_last_station_as_bit_depth())
        session.param.watch(self._show_case, ["case", "suggested_bit_depth", "units"])
        # Native Bokeh figures whose data is replaced in place (`plots.bokeh_figures`): a HoloViews redraw of the
        # three plots took ≈ 0.3-0.8 s of the event loop per new survey or unit switch (the exports still draw
        # them with HoloViews, `plots.well`, from the same numbers).
        self.figures = (PathFigure(360), PathFigure(340, flip=True), DlsFigure(220))
        self.panes = [pn.pane.Bokeh(f.fig, sizing_mode="stretch_width", height=h)
                      for f, h in zip(self.figures, (380, 360, 240))]
        self._draw()
        session.param.watch(self._refresh, ["trajectory", "units", "survey_source", "survey_notes"])
        # Another well (opened, reset): the dropper's "Upload complete" of the old well's survey goes with it.
        # Not after this dropper's own survey: it says what it sent, and replacing it mid-answer is not needed.
        self._own_upload = False
        session.param.watch(lambda e: None if self._own_upload else self._new_dropper(), ["case_changed"])
        self._show_azimuth()

    def _new_dropper(self):
        """A fresh, empty dropper (after a refused file the old one would still say 'Upload complete').

        No type filter: browsers give .las/.txt/.tsv no type or text/plain, so a type check refused good
        surveys. The extension is checked here and the engine's reader decides; the size limit is checked in
        the browser and again on the server (`uploads.BoundedDropper`)."""
        self.upload = uploads.BoundedDropper(
            MAX_SURVEY_BYTES, on_refused=self._too_large, on_chunk=self.upload_task.receiving,
            label="Drop a survey export here (CSV, TXT, LAS, XLSX…) or click to browse",
            sizing_mode="stretch_width", height=60, css_classes=["detf-survey-dropper"])
        self._seen = {}
        self.upload.param.watch(self._on_upload, "value")
        self.upload_box.objects = [self.upload]

    def _bit_label(self) -> str:
        from dashboard import units as U

        md = self.session.suggested_bit_depth
        if md is None:
            return "Use the last survey station as the bit depth"
        system = self.session.units
        return (f"Use the last survey station as the bit depth (MD {U.to_display(md, 'length', system):,.1f} "
                f"{U.label('length', system)})")

    def _show_case(self, *events):
        if self.name_box.value != self.session.case.name:
            self.name_box.value = self.session.case.name
        # Enabled/disabled rather than shown/hidden: toggling `visible` while the page lays out raised errors.
        self.bit_button.param.update(label=self._bit_label(), disabled=self.session.suggested_bit_depth is None)

    def _on_name(self, event):
        text = (event.new or "").strip()
        if text == self.session.case.name:
            return
        if not text:
            self.session.notify("danger", "Not applied: the well / case name cannot be empty. Name kept.")
            self.name_box.value = self.session.case.name
            return
        self.session.update({"name": text})

    def _used_azimuth(self) -> float:
        return section_azimuth(self.session.trajectory) if self.vs_azimuth is None else self.vs_azimuth

    def _on_azimuth_text(self, event):
        text = (event.new or "").strip().replace("°", "")
        if text == "":
            self.vs_azimuth = None
            return
        try:
            value = float(text)
            if not 0 <= value <= 360:
                raise ValueError
        except ValueError:
            self.session.notify("danger", f"Vertical-section azimuth {event.new!r} not applied: give degrees "
                                          "from 0 to 360, or leave blank for the direction of the bit.")
            self._show_azimuth()
            return
        self.vs_azimuth = value

    @param.depends("vs_azimuth", watch=True)
    def _share_azimuth(self):
        self.session.vs_azimuth = self.vs_azimuth  # the exports and the report use the same section

    def _show_azimuth(self):
        auto = self.vs_azimuth is None
        self.azimuth_box.placeholder = f"{self._used_azimuth():.1f} (towards the bit)"
        self.azimuth_box.label = ("Vertical-section azimuth (°), blank: towards the bit" if auto
                                 else "Vertical-section azimuth (°)")
        if not auto and self.azimuth_box.value.strip() == "":
            self.azimuth_box.value = f"{self.vs_azimuth:g}"

    def _formatters(self):
        from bokeh.models.widgets.tables import NumberFormatter

        frame = trajectory_frame(self.session.trajectory, self.session.units)
        return {c: NumberFormatter(format="0,0.00") for c in frame.columns}

    def _draw(self) -> None:
        s = self.session
        lay = trajectory_layout(s.trajectory, s.units, self.vs_azimuth, s.case.bit_depth)
        for fig, key in zip(self.figures, ("plan", "section", "dls")):
            fig.show(lay[key])

    @param.depends("vs_azimuth", watch=True)
    def _refresh(self, *events):
        # Off screen the plots and the table wait (`OnScreen`: a unit switch or a new case redrew three
        # HoloViews plots here, ≈ 0.2-0.5 s of the event loop, for a tab nobody looked at).
        self.when_shown(self._redraw)

    def _redraw(self):
        self._draw()
        frame = trajectory_frame(self.session.trajectory, self.session.units, self.vs_azimuth)
        if list(frame.columns) != list(self.table.formatters):  # new formatters are new Bokeh models: only
            self.table.param.update(value=frame, formatters=self._formatters())  # when the columns change
        else:
            self.table.value = frame
        self.source.object = self._source_text()
        self._show_azimuth()

    def _source_text(self) -> str:
        s = self.session
        traj = s.trajectory
        notes = list(dict.fromkeys(list(s.survey_notes) + list(traj.notes)))
        items = "".join(f"\n- {plain(n)}" for n in notes)
        return (f"**Survey:** {plain(s.survey_source)} — {len(traj.md)} stations"
                + (f"\n\n<details><summary>What the reader found ({len(notes)} notes)</summary>\n{items}\n\n</details>"
                   if notes else ""))

    def _on_upload(self, event):
        # The dropper keeps every file it was given (in one dict, changed in place): read only new ones.
        files = {n: d for n, d in (event.new or {}).items() if self._seen.get(n) is not d}
        self._seen = dict(event.new or {})
        refused = False
        for name, data in files.items():
            ext = ("." + name.rsplit(".", 1)[-1].lower()) if "." in name else ""
            if ext not in ACCEPTED:
                self.session.notify("danger", f"Survey {name!r} refused, previous trajectory kept: "
                                              f"{ext or 'no extension'} is not a survey export "
                                              f"(give {', '.join(ACCEPTED)}).")
                refused = True
                continue
            self.read_upload(name, data)
        if refused:
            self._new_dropper()  # clear the dropper's green "Upload complete" next to the red refusal

    def read_upload(self, name: str, data, blocking: bool | None = None) -> None:
        """Read an uploaded survey in a worker thread (with a time limit: a slow file must not hold up other
        users' pages), then apply it on the event loop, unless the upload was cancelled meanwhile
        (`upload_task`). `blocking`: as `uploads.off_loop` (tests pass False to cancel a read under way)."""
        if isinstance(data, str):  # a caller (a test) may give text: the reader takes bytes
            data = data.encode("utf-8")
        md_unit = None if self.md_unit == "auto" else self.md_unit
        self.upload_task.read(name, lambda: read_survey(data, filename=name, md_unit=md_unit),
                              lambda table: self._survey_read(data, name, md_unit, table),
                              lambda exc: self._survey_refused(name, exc), blocking=blocking)

    def _upload_cancelled(self, name: str) -> None:
        self.upload.drop(name)
        self._new_dropper()
        self.session.notify("warning", f"Survey {quote(name, 80)!r}: upload cancelled, previous trajectory kept.")

    def _survey_read(self, data, name, md_unit, table):
        self._own_upload = True
        try:
            # Not batched (`runs.status.batched`): a new well in one held message left the result figures'
            # text glyphs without their font size in the browser.
            ok = self.session.upload_survey(data, name, md_unit=md_unit, table=table)
        finally:
            self._own_upload = False
        if not ok:
            self._new_dropper()

    def _survey_refused(self, name, exc):
        reason = uploads.refusal_reason(exc)
        self.session.notify("danger", f"Survey {quote(name, 80)!r} refused, previous trajectory kept: {reason}")
        self._new_dropper()

    def _too_large(self, name, size):
        self.session.notify("danger", f"Survey {quote(name, 80)!r} refused, previous trajectory kept: more than "
                                      f"{MAX_SURVEY_BYTES // 2**20} MB (the limit).")
        self._new_dropper()

    def __panel__(self):
        help_text = pn.pane.Markdown(
            "Drop a survey export here or click to browse: CSV, TSV, TXT, XLSX or LAS, up to "
            f"{MAX_SURVEY_BYTES // (1024 * 1024)} MB. The header is found (with units such as `MD [m]`, "
            "`Measured Depth ( ft )`, `Incl`, `Azimuth Grid ( deg )`) after any title block.",
            sizing_mode="stretch_width", margin=(0, 10), styles={"font-size": "0.9em"})
        inputs = pn.Column(
            self.name_box,
            pn.pane.Markdown("#### Survey", margin=(0, 10)), help_text, self.upload_box, self.upload_task.panel(),
            pn.Row(pn.widgets.Select.from_param(self.param.md_unit, width=170),
                   self.field("bit_depth", width=230)),
            self.bit_button,
            self.source,
            self.azimuth_box,
            width=400,
        )
        plan, section, dls = self.panes
        return pn.Column(
            pn.Row(inputs, pn.Column(pn.Row(pn.pane.Markdown("#### Stations (minimum curvature)", margin=(0, 10),
                                                             sizing_mode="stretch_width"),
                                            pn.HSpacer(), self.export_bar),
                                     self.table, sizing_mode="stretch_width"), sizing_mode="stretch_width"),
            pn.Row(plan, section, sizing_mode="stretch_width"), dls, sizing_mode="stretch_width")
