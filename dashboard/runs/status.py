"""A run's progress bar and status text as ONE pane, so a progress report is one Bokeh change.

A progress bar widget beside a status pane made every report two changes, each serialised and sent on its
own over the session's websocket, from the shared event loop (≈ 48 ms per report on this machine under
load: 1.7 s of a 2.8 s Run's loop time went to 35 reports). Here the bar is an HTML `<progress>` element in
the status pane's text, redrawn with it.
"""
from __future__ import annotations

from contextlib import contextmanager

from dashboard.common import Text
from dashboard.text import plain


def status_html(progress: int, status: str) -> str:
    """The bar at `progress` percent (0-100) above the status text (escaped: it may quote user input)."""
    if not status:
        return ""  # idle and nothing to say (an upload box before its first file): no empty bar
    value = max(0, min(100, int(progress)))
    return (f'<progress class="detf-progress" value="{value}" max="100" aria-label="Run progress" '
            f'style="width:100%;height:14px;display:block;margin:4px 0">{value} %</progress>\n\n{plain(status)}')


def progress_line(runner, **params) -> Text:
    """A pane showing `runner`'s progress and status, updated in one change per report (`Runner.progress`
    and `Runner.status` change together in `param.update`, so the watcher runs once for both)."""
    pane = Text(status_html(runner.progress, runner.status), **params)

    def show(*events):
        pane.object = status_html(runner.progress, runner.status)
    runner.param.watch(show, ["progress", "status"])
    return pane


@contextmanager
def batched(doc=None):
    """Context for one user action that changes many views (a unit switch, an edit, a tab catching up): their
    Bokeh changes go to the browser as one message (Panel's hold), and the document's set of models is walked
    once at the end, and only if a model was added or replaced.

    Without it every view that replaces a model (a HoloViews plot redrawn, a pane's new figure) made Bokeh
    walk the whole document again (`DocumentModelManager.recompute`, 0.1-1 s each with every tab drawn): 20
    walks for one unit switch. Panel's `hold(freeze=True)` defers the walk but always makes one, even for an
    edit that replaced nothing; here the walk happens only when Bokeh asked for one meanwhile, before the held
    events go out. Without a server document it only holds. Not for a change of well (upload, open, reset):
    batched, it left the result figures' text glyphs without a font size in the browser (a page error per
    figure; cause not found), so those go unbatched."""
    import panel as pn

    doc = doc or pn.state.curdoc
    models = getattr(doc, "models", None)
    if models is None or "invalidate" in vars(models):  # no document, or an outer batch already freezes
        with pn.io.hold(doc):
            yield
        return
    asked = []
    with pn.io.hold(doc):
        models.invalidate = lambda: asked.append(True)  # Bokeh's "the model graph changed" while we hold
        models.recompute = lambda: asked.append(True)  # an inner freeze ending (Panel's freeze_doc) asks too
        try:
            yield
        finally:
            del models.invalidate, models.recompute
            if asked:
                models.recompute()  # new models attached before the held events go out, as without a batch
