"""Helpers that several views share (each view imports state, forms, plots and this module, not its
siblings): the export bar under each plot and the off-loop download behind it (`OffLoop`, the report's too),
the DynamicMap option that lets a new frame set the axis ranges, the live plot fed through a Pipe, the
Tabulator option that wraps column titles, text panes whose updates send only their text, and views that
redraw only on screen (`OnScreen`)."""
from __future__ import annotations

import io

import holoviews as hv
import panel as pn
import param

from dashboard import exports
from engine.errors import InputError

HEADER_WRAP = {"columnDefaults": {"headerWordWrap": True}}  # Tabulator option: titles wrap, not cut


class _TextOnly:
    """A text pane whose new `object` sends its text, not its stylesheets again.

    Panel 1.9.4 recomputes a pane's stylesheets on every update with the design's own theme sheets
    (bootstrap.min.css, …) that the first render inside the template leaves out, so the first update of each
    pane swapped its stylesheets in the browser: ~400 ms of style recalculation and re-rendering on the first
    edit of a session (the converted value waited for it). The pane keeps the stylesheets it was drawn with;
    a change of its `stylesheets` parameter still goes through Panel's own path. Only the new object's own
    properties are computed (`_transform_object`): the whole set (`_get_properties`) built the design's
    stylesheet models again to be dropped, ≈ 2 ms a pane, 60 ms of a unit switch."""

    def _update(self, ref, model):
        model.update(**self._process_param_change({"object": self.object}))


class Text(_TextOnly, pn.pane.Markdown):
    """Markdown updated in place (see _TextOnly)."""


class Html(_TextOnly, pn.pane.HTML):
    """HTML updated in place (see _TextOnly): e.g. the unit beside a number box."""


class Note(_TextOnly, pn.pane.Alert):
    """An alert box updated in place (see _TextOnly)."""


class OnScreen:
    """A view that redraws only while its tab is shown. The app tells it (`on_screen`, on every tab switch);
    off screen, `when_shown(redraw)` keeps the redraw until the tab is shown again (once, however many
    changes came meanwhile). Without an app (tests, notebooks) a view counts as shown and redraws at once.
    Why: a unit switch or a new well redrew every tab's plots, also of tabs not yet opened (≈ 0.1 s of the
    event loop per switch, and the browser's work for the hidden ones)."""

    _shown_now = True
    _waiting = None  # the redraws kept while hidden, in order (a dict: each once)

    def on_screen(self, shown: bool) -> None:
        self._shown_now = shown
        if shown and self._waiting:
            waiting, self._waiting = self._waiting, None
            for redraw in waiting:
                redraw()

    def when_shown(self, redraw) -> None:
        """Run `redraw()` now if the tab is shown, else when it is (a bound method: kept once)."""
        if self._shown_now:
            redraw()
            return
        self._waiting = {**(self._waiting or {}), redraw: None}


class OffLoop:
    """A FileDownload's callback that makes its file off the event loop, on a `runs.Runner` of its own (the
    thread and hand-back the Torque & drag tab's broomstick runs on, not a second job system): the click
    starts `make()` in the runner's thread and the download arrives when it is done; meanwhile every session's
    event loop stays free (a report or a large plot took seconds of matplotlib and HoloViews there). The
    Runner's outbox is this object (`case`, `notify`, `set_results`). `deliver(made)`, on the loop, turns
    what `make` returned into the file object (default: `made` itself). Without a server (tests, notebooks)
    `make()` runs at once. Give `download` as the FileDownload's callback."""

    def __init__(self, session, make, deliver=None, label: str = "Export"):
        from dashboard.runs.runner import Runner

        self.session, self.make, self.deliver, self.label = session, make, deliver or (lambda made: made), label
        self._pending = None  # the future the running click (and any click meanwhile) waits for
        self.runner = Runner(self)
        self.runner.status = ""

    # ------------------------------------------------------------------ the Runner's outbox
    @property
    def case(self):
        return self.session.case

    def notify(self, kind: str, text: str) -> None:
        """A run that did not end with a file (cancelled: the tab was closed): the click gets a note instead."""
        if self._pending is not None and not self._pending.done():
            self._pending.set_result(io.BytesIO(f"Not made: {text}\n".encode()))
        self.session.notify(kind, text)

    def set_results(self, results: dict, case) -> None:
        if self._pending is not None and not self._pending.done():
            self._pending.set_result(self.deliver(results["file"]))

    # ------------------------------------------------------------------ the callback
    async def download(self):
        """The FileDownload's callback (a coroutine function, so Panel awaits it on the loop)."""
        import asyncio

        from dashboard.runs.jobs import Job

        if not self.runner.served:
            return self.deliver(self.make())
        if self._pending is None or self._pending.done():
            self._pending = asyncio.get_running_loop().create_future()
            # runs=0: no compute slot (those are the simulations'); rendering shares the cores with them.
            job = Job(self.label, "file", lambda progress, cancel: self.make(), 0, seconds=1.0)
            if not self.runner.start([job]):
                self._pending.set_result(io.BytesIO(b"An export is in progress: wait for it.\n"))
        return await asyncio.shield(self._pending)


class ExportBar(pn.viewable.Viewer):
    """Format picker + download button for one plot (PNG, SVG, standalone HTML, or its data as CSV). The file
    is made off the event loop (`OffLoop`); the button is greyed while it is being made."""

    fmt = param.Selector(default="png", objects={"PNG image": "png", "SVG image": "svg",
                                                 "HTML (interactive)": "html", "CSV data": "csv"},
                         doc="Export format.")

    def __init__(self, plot: str, session, **params):
        super().__init__(**params)
        self.plot, self.session = plot, session
        self.maker = OffLoop(session, self._make, self._deliver, label=f"Export of the {self._title()}")
        self.download = pn.widgets.FileDownload(callback=self.maker.download, filename=self._filename(),
                                                label="Export", color="default", width=120,
                                                disabled=self.maker.runner.param.running,
                                                css_classes=[f"detf-export-{plot}"])
        session.param.watch(lambda *e: setattr(self.download, "filename", self._filename()), ["case"])

    def _title(self) -> str:
        return exports.PLOTS.get(self.plot, self.plot)

    def _filename(self):
        return exports.filename(self.plot, self.fmt, self.session)

    @param.depends("fmt", watch=True)
    def _rename(self):
        self.download.filename = self._filename()

    def _render(self, fmt: str) -> bytes:
        """The file's bytes (raises InputError when there is nothing to export)."""
        return exports.export(self.plot, fmt, self.session)

    def _make(self):
        """(bytes, message or None) of the export in the chosen format: in the runner's thread, no widget touched.
        A refusal or a failed render is a file that says so and a message (the click must still be answered)."""
        fmt = self.fmt
        try:
            return self._render(fmt), None
        except InputError as exc:
            return f"Nothing to export: {exc}\n".encode(), ("warning", f"Nothing to export: {exc}")
        except Exception as exc:
            import logging

            logging.getLogger(__name__).exception("export failed")
            return (f"Export failed: {type(exc).__name__}: see the server log.\n".encode(),
                    ("danger", (f"Export of the {self._title()} as {fmt.upper()} failed ({type(exc).__name__}; "
                                "the server log has the details); the plot on screen is unchanged.")))

    def _deliver(self, made):
        """On the event loop: the message, if any, and the file object for the download."""
        data, message = made
        if message is not None:
            self.session.notify(*message)
        self.download.filename = self._filename()
        return io.BytesIO(data)

    def _bytes(self):
        """The export made now, on the caller's thread (tests; the page goes through `OffLoop`)."""
        return self._deliver(self._make())

    def __panel__(self):
        return pn.Row(pn.widgets.Select.from_param(self.param.fmt, label="", width=160), self.download,
                      align="end", margin=0)


class ViewExportBar(ExportBar):
    """The export bar for a plot a view draws itself (the view's `export(plot, fmt)` makes the bytes, not
    `dashboard.exports`); `titles` names its plots in messages."""

    def __init__(self, plot, view, titles: dict, **params):
        self.view, self.titles = view, titles
        super().__init__(plot, view.session, **params)

    def _title(self) -> str:
        return self.titles[self.plot]

    def _render(self, fmt: str) -> bytes:
        return self.view.export(self.plot, fmt)


def framewise(obj):
    """Let every element of `obj` recompute its axis ranges when a new frame arrives (the first frame is a
    placeholder; a new run or a unit switch changes the ranges)."""
    return obj.map(lambda el: el.opts(framewise=True, backend="bokeh"), hv.Element)


def _signature(obj):
    """What the bokeh figure is made of: a new frame with the same parts updates the figure in place."""
    items = obj if isinstance(obj, hv.Overlay) else [obj]
    return tuple((type(el).__name__, el.label) for el in items)


class Live:
    """A plot fed through a Pipe: `send(payload)` redraws `builder(payload)` in the same bokeh figure (zoom
    and pan survive) when the new frame has the same parts; when its parts differ (placeholder -> first
    results, another number of curves or quarter-wave lines) the pane gets a fresh DynamicMap, because
    bokeh cannot add legend items or glyphs to a live figure."""

    def __init__(self, builder, payload, height):
        self.builder = builder
        self._payload, self._obj = payload, framewise(builder(payload))
        self._sig = _signature(self._obj)
        self.pipe = hv.streams.Pipe(data=payload)
        self.dmap = hv.DynamicMap(self._draw, streams=[self.pipe])
        self.pane = pn.pane.HoloViews(self.dmap, sizing_mode="stretch_width", height=height + 20, linked_axes=False)

    def _draw(self, data):
        if data is self._payload:
            return self._obj
        return framewise(self.builder(data))

    def send(self, payload):
        obj = framewise(self.builder(payload))
        sig = _signature(obj)
        self._payload, self._obj = payload, obj
        if sig == self._sig:
            self.pipe.send(payload)
            return
        self._sig = sig
        self.pipe = hv.streams.Pipe(data=payload)
        self.dmap = hv.DynamicMap(self._draw, streams=[self.pipe])
        self.pane.object = self.dmap
