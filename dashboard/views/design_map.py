"""The "Design map & uncertainty" tab: DETF over placement × a second parameter (a heat map) and the P10–P90
band around the placement curve, run here or on one of the dask clusters the server's operator configured
(`engine.parallel.clusters.configured`: the page picks a name, never an address, since a dask client unpickles
what its cluster sends). The plots are drawn by `plots.design_map`; this module holds the tab, its runner and
the data behind its exports.
"""
from __future__ import annotations

import os

import pandas as pd
import panel as pn
import param

from dashboard import exports, tools
from dashboard import units as U
from dashboard.common import ExportBar, Live, OnScreen, Text
from dashboard.plots.design_map import PLACEMENT, SPACING, axis_quantity, band, heat_map
from dashboard.runs.jobs import Job
from dashboard.runs.runner import Runner
from dashboard.state import QUANTITIES, SWEEPABLE
from dashboard.sweep_settings import SweepSettings
from dashboard.text import plain
from engine.errors import InputError
from engine.parallel.clusters import THIS_MACHINE

DEFAULT_VARY = "hole.friction_open=0.25:0.40; oscillator.linear_mass=100:200; drilling.rop_ref=3m/h:12m/h"


def map_frame(dmap, system) -> pd.DataFrame:
    """The map's data in display units, one row per cell."""
    f = dmap.frame()
    xlabel, xdim = axis_quantity(dmap.x_key)
    ylabel, ydim = axis_quantity(dmap.y_key)
    ff = U.factor("force", system)
    return pd.DataFrame({U.with_unit(xlabel, xdim, system): f["x"] * U.factor(xdim, system),
                         U.with_unit(ylabel, ydim, system): f["y"] * U.factor(ydim, system),
                         U.with_unit("DETF", "force", system): f["detf_N"] * ff,
                         U.with_unit("DETF s.e.", "force", system): f["detf_err_N"] * ff})


def pair_case(case):
    """The case with two tools for a pair map: its own two when it has two, else its tool and the same tool
    again just above it (pair_map moves both in each cell, so only the tools' settings matter here)."""
    import copy

    from engine.case import parse_case

    if len(case.oscillators) == 2:
        return case
    if len(case.oscillators) != 1:
        raise InputError(f"pair map: needs a case with one tool (repeated) or two, this one has "
                         f"{len(case.oscillators)}", key="oscillators")
    doc = copy.deepcopy(case.document)
    tool = doc.pop("oscillator", None) or doc.pop("oscillators")[0]
    upper = dict(tool, distance_from_bit=case.oscillator.distance_from_bit + case.oscillator.length)
    doc["oscillators"] = [dict(tool), upper]
    return parse_case(doc)


def band_frame(unc, system) -> pd.DataFrame:
    """The band's data in display units, one row per placement: P10, P50, P90 and the case's own DETF."""
    b = unc.bands()
    _, dim, _ = QUANTITIES[unc.param]
    ff = U.factor("force", system)
    out = pd.DataFrame({U.with_unit(QUANTITIES[unc.param][0], dim, system): b["value"] * U.factor(dim, system)})
    for col, name in (("p10_N", "DETF P10"), ("p50_N", "DETF P50"), ("p90_N", "DETF P90"), ("nominal_N", "DETF case")):
        out[U.with_unit(name, "force", system)] = b[col] * ff
    return out


# ------------------------------------------------------------------------------------------- where runs go
def clusters_offered() -> dict:
    """{name: spec} the server's operator allows (read at each session: $DETF_SCHEDULER, $DETF_SCHEDULERS,
    `panel serve dashboard --args --scheduler name=address`)."""
    import sys

    from engine.parallel.clusters import configured

    return configured(os.environ, sys.argv[1:])


def canonical_or_none(spec: str):
    """The canonical form of a configured spec, or None if it does not parse (then it is not offered)."""
    from engine.parallel.clusters import canonical

    try:
        return canonical(spec)
    except InputError:
        return None


def _input_words(key: str) -> str:
    """A varied input as the summary names it: 'friction, open hole'; a tool of several 'tool linear mass of
    tool 2' (not the case's key 'oscillators.1.linear_mass')."""
    label = QUANTITIES.get(tools.form_key(key), (key,))[0].lower()
    i = tools.index_of(key)
    return label if i is None else f"{label} of tool {i + 1}"


class _Results(param.Parameterized):
    """What the map tab's runner publishes into (the session's own results are not touched)."""

    design_map = param.Parameter(default=None, doc="engine.study.designmap.DesignMap of the last map run.")
    uncertainty = param.Parameter(default=None, doc="engine.study.uq.Uncertainty of the last uncertainty run.")

    def __init__(self, session, **params):
        super().__init__(**params)
        self._session = session

    @property
    def case(self):
        return self._session.case

    @property
    def units(self):
        return self._session.units

    def set_results(self, results: dict, case) -> None:
        self.param.update(**results)

    def notify(self, kind: str, text: str) -> None:
        self._session.notify(kind, text)


class MapExportBar(ExportBar):
    """Export bar of a plot of this tab: the same formats, from this tab's results."""

    def __init__(self, plot, session, figure, frame, **params):
        self._figure, self._frame = figure, frame
        super().__init__(plot, session, **params)

    def _render(self, fmt: str) -> bytes:
        if fmt == "csv":
            return exports.csv_bytes(self._frame())
        if fmt in ("png", "svg"):
            exports.load_matplotlib()  # before the figure is built: its matplotlib options must exist
            return exports.render(self._figure("matplotlib"), fmt)
        return exports.render(self._figure("bokeh"), fmt)

    def _title(self) -> str:
        return {"map": "design map", "band": "uncertainty band"}.get(self.plot, self.plot)


class MapView(OnScreen, pn.viewable.Viewer):
    """The "Design map & uncertainty" tab."""

    scheduler = param.Selector(default=THIS_MACHINE, objects=[THIS_MACHINE],
                               doc="Where runs go: this machine's threads, or a dask cluster the server's operator "
                                   "configured (by name). Default: $DETF_SCHEDULER's cluster when it is set.")
    vary = param.String(default=DEFAULT_VARY, doc="Uncertain inputs, KEY=LOW:HIGH separated by ';' (units "
                                                  "allowed; bare numbers SI), each uniform on its range.")
    samples = param.Integer(default=16, bounds=(2, 512), doc="Latin-hypercube samples (each a placement sweep).")
    seed = param.Integer(default=1, bounds=(0, 2**31 - 1), doc="Random seed: the same seed repeats the sample.")
    pair = param.Boolean(default=False, label="Map a pair of tools (the tool repeated)",
                         doc="Map two tools: the lower tool's distance (the placement range) × the spacing to a "
                             "second, identical tool (bottom to bottom), as `detf map --y spacing=...`.")
    spacing_start = param.Number(default=25.0, label="Spacing from", doc="Shortest spacing, display units.")
    spacing_stop = param.Number(default=300.0, label="Spacing to", doc="Longest spacing, display units.")
    spacing_count = param.Integer(default=6, bounds=(2, 40), label="Points", doc="Number of spacings.")

    def __init__(self, session, **params):
        super().__init__(**params)
        self.clusters = {THIS_MACHINE: "threads"}
        self.session = session
        self.results = _Results(session)
        self.runner = Runner(self.results)
        self.x_settings = SweepSettings(session, [PLACEMENT], prefix="map-x")
        self.y_settings = SweepSettings(session, [k for k in SWEEPABLE if k != PLACEMENT], prefix="map-y")
        self.x_settings.count = 8
        self.y_settings.count = 4
        self.where = Text(self._where(), sizing_mode="stretch_width", margin=(0, 10),
                          css_classes=["detf-map-where"])
        self.heat = Live(lambda d: heat_map(d["map"], d["system"]), self._heat(), 420)
        self.band_plot = Live(lambda d: band(d["unc"], d["system"]), self._band(), 340)
        self.heat.pane.css_classes = ["detf-heat-map"]  # stable hooks for the browser test
        self.band_plot.pane.css_classes = ["detf-band"]
        self.summary = Text("", sizing_mode="stretch_width", margin=(0, 10), css_classes=["detf-map-summary"])
        self.map_button = pn.widgets.Button(label="Run map", color="primary", disabled=self.runner.param.running,
                                            css_classes=["detf-run-map"])
        self.unc_button = pn.widgets.Button(label="Run uncertainty", color="primary",
                                            disabled=self.runner.param.running, css_classes=["detf-run-uncertainty"])
        self.cancel_button = pn.widgets.Button(label="Cancel", color="warning",
                                               disabled=self.runner.param.running.rx.not_())
        self.map_button.on_click(lambda e: self.run_map())
        self.unc_button.on_click(lambda e: self.run_uncertainty())
        self.cancel_button.on_click(lambda e: self.runner.cancel())
        self.results.param.watch(self._refresh, ["design_map", "uncertainty"])
        session.param.watch(lambda *e: self.when_shown(self._refresh), ["units"])  # off screen: later
        session.param.watch(self._spacing_units, ["units"])
        self._spacing_units(None)
        self.offer(clusters_offered(), canonical_or_none(os.environ.get("DETF_SCHEDULER", "")))

    def offer(self, clusters: dict, default: str | None = None) -> None:
        """Offer these clusters ({name: canonical spec}, from `engine.parallel.clusters.configured`) in the select, and
        pick the one whose spec is `default` (else this machine)."""
        self.clusters = dict(clusters)
        self.param.scheduler.objects = list(self.clusters)
        self.scheduler = next((n for n, spec in self.clusters.items() if spec == default), THIS_MACHINE)

    # ------------------------------------------------------------------ where runs go
    @param.depends("scheduler", watch=True)
    def _show_where(self):
        self.where.object = self._where()

    def _where(self, executor=None) -> str:
        spec = self.clusters.get(self.scheduler, "threads")
        if executor is not None:
            text = executor.describe()
        elif spec == "threads":
            text = f"this machine ({os.cpu_count()} threads)"
        elif spec == "local":
            text = "a dask cluster of this machine's cores (started at the first run)"
        else:
            text = f"dask scheduler {spec} (connected at the first run)"
        return f"**Runs go to:** {plain(text)}"

    # ------------------------------------------------------------------ actions
    def _start(self, label, result_name, compute, n_runs, blocking):
        from engine.parallel.clusters import shared

        spec = self.clusters.get(self.scheduler, "threads")  # a configured name only: the Selector holds no other
        where = {}

        def connect(cancel):
            # Before the run takes a compute slot: a slow or silent scheduler (≤ 5 s) holds no slot meanwhile.
            where["executor"] = executor = shared(spec)  # InputError -> the runner's message, results kept
            text = self._where(executor)
            self.runner.post(lambda: setattr(self.where, "object", text))

        def job(progress, cancel):
            return compute(where["executor"], lambda d, t, m: progress(d, t), cancel)

        return self.runner.start([Job(label, result_name, job, n_runs, before=connect)], blocking=blocking)

    def _spacing_units(self, event) -> None:
        """The spacing boxes follow the display units (their labels, and their values on a switch)."""
        system = self.session.units
        if event is not None:
            conv = lambda v: float(U.fmt_number(U.to_display(U.from_display(v, "length", event.old), "length",  # noqa: E731
                                                             system), decimals=U.decimals("length", system)))
            self.param.update(spacing_start=conv(self.spacing_start), spacing_stop=conv(self.spacing_stop))
        self.param.spacing_start.label = U.with_unit("Spacing from", "length", system)
        self.param.spacing_stop.label = U.with_unit("Spacing to", "length", system)

    def spacings(self) -> list[float]:
        """The pair map's spacings (m, SI), evenly from the 'Spacing from' box to 'Spacing to'."""
        import numpy as np

        system = self.session.units
        lo, hi = (float(U.from_display(v, "length", system)) for v in (self.spacing_start, self.spacing_stop))
        if not 0 < lo < hi:
            raise ValueError("the spacings must be above zero, 'Spacing from' below 'Spacing to'")
        return [float(v) for v in np.linspace(lo, hi, self.spacing_count)]

    def run_map(self, blocking: bool = False) -> bool:
        from engine.study.designmap import design_map, pair_map

        try:
            xs = self.x_settings.spec()
            ys = {"key": SPACING, "values": self.spacings()} if self.pair else self.y_settings.spec()
            case = pair_case(self.session.case) if self.pair else self.session.case
        except (ValueError, InputError) as exc:
            self.session.notify("danger", f"Map not run: {exc}")
            return False
        if self.pair:  # the engine's pair map, off the loop as every map (the runner's job)
            return self._start("Design map (pair)", "design_map",
                               lambda ex, progress, cancel: pair_map(case, xs["values"], ys["values"], executor=ex,
                                                                     progress=progress, cancel=cancel),
                               len(xs["values"]) * len(ys["values"]) + 1, blocking)
        x_key, y_key = tools.run_key(case, PLACEMENT), tools.run_key(case, ys["key"])  # several tools: the lowest
        return self._start("Design map", "design_map",
                           lambda ex, progress, cancel: design_map(case, x_key, xs["values"], y_key,
                                                                   ys["values"], executor=ex, progress=progress,
                                                                   cancel=cancel),
                           len(xs["values"]) * len(ys["values"]) + 1, blocking)

    def run_uncertainty(self, blocking: bool = False) -> bool:
        from engine.study.uq import parse_vary, uncertainty

        case = self.session.case
        try:
            xs = self.x_settings.spec()
            vary = parse_vary(case, [each for t in self.vary.split(";") if t.strip()
                                     for each in tools.each_tool(case, t)])  # several tools: each its own
        except (ValueError, InputError) as exc:
            self.session.notify("danger", f"Uncertainty not run: {exc}")
            return False
        n, seed = self.samples, self.seed
        x_key = tools.run_key(case, PLACEMENT)  # with several tools, the lowest tool moves (as in the sweeps)
        return self._start("Uncertainty", "uncertainty",
                           lambda ex, progress, cancel: uncertainty(case, vary, n, x_key, xs["values"], seed=seed,
                                                                    executor=ex, progress=progress, cancel=cancel),
                           (n + 1) * (len(xs["values"]) + 1), blocking)

    # ------------------------------------------------------------------ display
    def _heat(self):
        return {"map": self.results.design_map, "system": self.session.units}

    def _band(self):
        return {"unc": self.results.uncertainty, "system": self.session.units}

    def _summary(self) -> str:
        """The map's best cell and robust region and the P10-based placement, in the session's display units
        and each quantity's rounding rule (`units.shown`): the engine's `reason` is worded in SI."""
        from engine.wording import recommendation

        system, lines = self.session.units, []
        m, u = self.results.design_map, self.results.uncertainty
        if m is not None:
            xd, yd = axis_quantity(m.x_key), axis_quantity(m.y_key)

            def at(c):
                return f"{U.shown(c['x'], xd[1], system)}, {yd[0].lower()} {U.shown(c['y'], yd[1], system)}"
            lines.append(f"**Map.** Best cell: {at(m.best)} — DETF {U.shown(m.best['detf_N'], 'force', system)}. "
                         f"Best robust region centred at {at(m.robust)}: DETF stays ≥ "
                         f"{U.shown(m.robust['region_min_N'], 'force', system)} one grid step either way on both "
                         "axes (cells on the grid's edge are passed over while there are cells inside: their "
                         "neighbourhood is cut off on one side).")
            if m.spacing:
                sp = m.spacing

                def ls(v):
                    return ", ".join(U.shown(d, "length", system) for d in v) or "none in the grid"
                lines.append(f"**Pair.** Two identical tools; at the robust cell's lower tool "
                             f"({U.shown(sp['lower_m'], 'length', system)}) the ¼λ spacings (odd quarter waves, "
                             f"{sp['frequency_hz']:g} Hz) are {ls(sp['quarter_m'])} and the ½λ spacings "
                             f"{ls(sp['half_m'])}.")
        if u is not None and u.recommendation:
            rec = u.recommendation
            head, text = recommendation(rec, system)
            varied = ", ".join(_input_words(k) for k in u.vary)
            lines.append(f"**Uncertainty** (seed {u.seed}). Judged by P10 over {len(u.inputs)} samples of "
                         f"{plain(varied)} (the DETF that 9 in 10 of the sampled inputs exceed). {head}. {text} "
                         f"There P50 is {U.shown(rec['p50_N'], 'force', system)} and P90 "
                         f"{U.shown(rec['p90_N'], 'force', system)}.")
        return "\n\n".join(lines)

    def _refresh(self, *events):
        self.heat.send(self._heat())
        self.band_plot.send(self._band())
        self.summary.object = self._summary()

    def _need(self, result, what):
        if result is None:
            raise InputError(f"no {what} yet: press Run {what.split()[0]} first")
        return result

    def __panel__(self):
        s = self.session
        heat_export = MapExportBar("map", s,
                                   lambda be: heat_map(self._need(self.results.design_map, "map"), s.units, be),
                                   lambda: map_frame(self._need(self.results.design_map, "map"), s.units))
        band_export = MapExportBar("band", s,
                                   lambda be: band(self._need(self.results.uncertainty, "uncertainty run"),
                                                   s.units, be),
                                   lambda: band_frame(self._need(self.results.uncertainty, "uncertainty run"), s.units))
        x, y = self.x_settings, self.y_settings

        def num(p, w=110):
            return pn.widgets.FloatInput.from_param(p, width=w, css_classes=[f"detf-{p.owner.prefix}-{p.name}"])

        def count(p):
            return pn.widgets.IntInput.from_param(p, width=80, label="Points",
                                                  css_classes=[f"detf-{p.owner.prefix}-count"])
        settings = pn.Column(
            pn.pane.Markdown("#### Where runs go", margin=(0, 10)),
            pn.widgets.Select.from_param(self.param.scheduler, label="Runs go to (clusters the server offers)",
                                         css_classes=["detf-scheduler"]),
            self.where,
            pn.pane.Markdown("#### Placement (both studies)", margin=(0, 10)),
            pn.Row(num(x.param.start), num(x.param.stop), count(x.param.count)),
            pn.pane.Markdown("#### Design map: second axis", margin=(0, 10)),
            pn.widgets.Checkbox.from_param(self.param.pair, css_classes=["detf-map-pair"]),
            pn.widgets.Select.from_param(y.param.key, label="Parameter", disabled=self.param.pair),
            pn.Row(num(y.param.start), num(y.param.stop), count(y.param.count)),
            pn.Row(pn.widgets.FloatInput.from_param(self.param.spacing_start, width=110,
                                                    css_classes=["detf-map-spacing-start"]),
                   pn.widgets.FloatInput.from_param(self.param.spacing_stop, width=110,
                                                    css_classes=["detf-map-spacing-stop"]),
                   pn.widgets.IntInput.from_param(self.param.spacing_count, width=80,
                                                  css_classes=["detf-map-spacing-count"]),
                   visible=self.param.pair),
            self.map_button,
            pn.pane.Markdown("#### Uncertainty", margin=(0, 10)),
            pn.widgets.TextAreaInput.from_param(self.param.vary, label="Uncertain inputs (KEY=LOW:HIGH; …)",
                                                height=90),
            pn.Row(pn.widgets.IntInput.from_param(self.param.samples, width=110, css_classes=["detf-map-samples"]),
                   pn.widgets.IntInput.from_param(self.param.seed, width=110, css_classes=["detf-map-seed"])),
            self.unc_button,
            pn.Row(self.cancel_button),
            pn.indicators.Progress(value=self.runner.param.progress, max=100, sizing_mode="stretch_width", height=14),
            # The runner's status quotes user text (a failed run's message): shown as text, never as markup.
            Text(self.runner.param.status.rx.pipe(plain), margin=(0, 10), css_classes=["detf-map-status"]),
            width=380)
        plotscol = pn.Column(
            self.summary,
            pn.Row(pn.pane.Markdown("#### DETF design map", margin=(0, 10)), pn.HSpacer(), heat_export),
            self.heat.pane,
            pn.Row(pn.pane.Markdown("#### Uncertainty band around the placement curve", margin=(0, 10)),
                   pn.HSpacer(), band_export),
            self.band_plot.pane,
            sizing_mode="stretch_width", css_classes=["detf-map-plots"])
        return pn.Row(settings, plotscol, sizing_mode="stretch_width")
