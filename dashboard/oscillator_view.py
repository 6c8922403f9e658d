"""Oscillator inputs: placement, force, frequency, shock tool, force model; the tool's geometry; the
placement-sweep range that the Run button uses."""
from __future__ import annotations

import functools

import numpy as np
import panel as pn
import param

from dashboard import units as U
from dashboard.common import Text
from dashboard.forms import QuantityForm, quantity
from engine.study import MIN_DISTANCE_FROM_BIT


@functools.lru_cache(maxsize=16)
def _tools_fitting(hole_diameter: float) -> tuple:
    """(name, key) of the catalogue tools that fit a hole of `hole_diameter` (m). Cached: reading the catalogue
    converts every record's units with pint (≈ 40 ms), and every edit of the case asks again."""
    from engine.well.hydraulics import load_catalogue, tools_for_hole

    tools = load_catalogue()
    return tuple((tools[k]["name"], k) for k in tools_for_hole(hole_diameter, tools))


class OscillatorView(QuantityForm):
    """The hydraulic oscillator (pulser + shock tool) and where it sits."""

    distance = quantity("oscillator.distance_from_bit")
    force = quantity("oscillator.force_amplitude")
    frequency = quantity("oscillator.frequency")
    stiffness = quantity("oscillator.shock_tool_stiffness")
    force_model = quantity("oscillator.force_model")
    length = quantity("oscillator.length")
    od = quantity("oscillator.od")
    id = quantity("oscillator.id")
    linear_mass = quantity("oscillator.linear_mass")
    modulus = quantity("oscillator.youngs_modulus")

    FIELDS = {"distance": "oscillator.distance_from_bit", "force": "oscillator.force_amplitude",
              "frequency": "oscillator.frequency", "stiffness": "oscillator.shock_tool_stiffness",
              "force_model": "oscillator.force_model", "length": "oscillator.length", "od": "oscillator.od",
              "id": "oscillator.id", "linear_mass": "oscillator.linear_mass", "modulus": "oscillator.youngs_modulus"}

    def __init__(self, session, **params):
        super().__init__(session, **params)
        self._info = Text(self._wave_text(), margin=(0, 10))
        session.param.watch(lambda *e: setattr(self._info, "object", self._wave_text()), ["case", "units"])
        # A catalogue tool by size (those that fit the hole), and the tool as it runs (from the flow rate).
        self.tool_pick = pn.widgets.Select(name="Catalogue tool (fits the hole)", options=self._tool_options(),
                                           value=session.case.oscillator and session.case.document["oscillator"]
                                           .get("catalogue", ""), css_classes=["detf-tool-pick"])
        self.tool_pick.param.watch(lambda e: self.pick_tool(e.new), "value")
        self._tool = Text(self._tool_text(), margin=(0, 10), styles={"font-size": "0.9em"})
        session.param.watch(self._on_case_tool, ["case", "units"])

    def _tool_options(self) -> dict:
        return {"none (the values below)": "", **dict(_tools_fitting(self.session.case.hole.bit_diameter))}

    def pick_tool(self, key: str) -> bool:
        """Use catalogue tool `key` ('' for none): its geometry, spring and hydraulics replace the tool's values,
        so frequency and force follow the flow rate; with none, the values shown below stay as they are."""
        current = self.session.case.document["oscillator"].get("catalogue", "")
        if (key or "") == current:
            return True
        keys = ("length", "shock_tool_length", "od", "id", "linear_mass", "frequency", "force_amplitude",
                "shock_tool_stiffness")
        if not key:  # keep the tool as it runs now, as explicit values
            osc = self.session.case.oscillator
            return self.session.update({"oscillator.catalogue": None,
                                        **{f"oscillator.{k}": getattr(osc, k) for k in keys}})
        return self.session.update({"oscillator.catalogue": key, **{f"oscillator.{k}": None for k in keys}})

    def _on_case_tool(self, *events):
        options = self._tool_options()
        if options != self.tool_pick.options:  # only a new hole size changes what fits
            self.tool_pick.options = options
        value = self.session.case.document["oscillator"].get("catalogue", "")
        if value != self.tool_pick.value:
            self.tool_pick.value = value
        self._tool.object = self._tool_text()

    def _tool_text(self) -> str:
        from dashboard.text import plain

        t, system = self.session.case.tool, self.session.units
        if t is None:
            return ""
        fu = U.label("force", system)
        parts = [f"Runs at **{t.frequency:.1f} Hz**, **{U.to_display(t.force_amplitude, 'force', system):.1f} {fu}**"]
        if t.pressure_drop is not None:
            parts.append(f"pulse {t.pressure_drop / 1e6:.2f} MPa, pump-open force "
                         f"{U.to_display(t.pump_open_force, 'force', system):.1f} {fu}")
        src = "; ".join(f"{k}: {plain(v)}" for k, v in t.sources.items()
                        if k in ("frequency", "force_amplitude", "pressure_drop"))
        notes = [plain(n) for n in (*t.warnings, *t.assumptions)]
        return ", ".join(parts) + f". *{src}*" + "".join(f"\n\n⚠ {n}" for n in notes)

    def _wave_text(self) -> str:
        from engine.study import quarter_wave_lines

        case, system = self.session.case, self.session.units
        try:
            lines = quarter_wave_lines(case, 500.0)
        except Exception:  # a string shorter than 500 m: no overlay text
            return ""
        lam = U.to_display(lines["wavelength_m"], "length", system)
        c = U.to_display(lines["wave_speed_m_s"], "length", system)
        u = U.label("length", system)
        mind = U.to_display(MIN_DISTANCE_FROM_BIT, "length", system)
        return (f"Wave speed near the bit ≈ {c:,.0f} {u}/s, so λ = c/f ≈ **{lam:,.0f} {u}**: DETF peaks are "
                f"expected near odd ¼λ ({lam / 4:,.0f}, {3 * lam / 4:,.0f} {u}) and dips near ½λ multiples. "
                f"Keep the tool ≥ {mind:,.0f} {u} from the bit (MWD).")

    def __panel__(self):
        w = self.widget
        return pn.Column(
            pn.pane.Markdown("#### Oscillator", margin=(0, 10)),
            self.tool_pick, self._tool,
            w("distance"), w("force"), w("frequency"), w("stiffness"), w("force_model"),
            self._info,
            pn.Card(w("length"), w("od"), w("id"), w("linear_mass"), w("modulus"),
                    title="Tool geometry", collapsed=True, sizing_mode="stretch_width"),
            sizing_mode="stretch_width",
        )


class SweepSettings(pn.viewable.Viewer):
    """A sweep's range in display units: `spec()` gives the SI values for the runner.

    Used twice: the placement sweep of the Run button (key fixed), and the parameter sweep (key chosen).
    """

    key = param.Selector(default="oscillator.distance_from_bit", objects=[], doc="Parameter to sweep.")
    start = param.Number(default=75.0, doc="First value, display units.")
    stop = param.Number(default=450.0, doc="Last value, display units.")
    count = param.Integer(default=16, bounds=(2, 40), doc="Number of values (evenly spaced, ends included).")
    series_key = param.Selector(default="none", objects=["none"], doc="Optional second parameter: one curve per value.")
    series_values = param.String(default="", doc="Values of the second parameter, comma-separated, display units.")

    def __init__(self, session, keys, prefix="sweep", **params):
        from dashboard.state import QUANTITIES, SWEEPABLE

        self._quantities, self._sweepable = QUANTITIES, SWEEPABLE
        super().__init__(**params)
        self.session = session
        self._prefix = prefix  # css class prefix: a stable hook for browser tests
        self.param.key.objects = {QUANTITIES[k][0]: k for k in keys}
        self.param.series_key.objects = {"none": "none", **{QUANTITIES[k][0]: k for k in SWEEPABLE}}
        self.key = keys[0]
        self._units = session.units
        self._exact = {}  # range end -> (value shown, exact SI value) after a unit switch
        self._reset_range()
        session.param.watch(self._on_units, "units")

    def _dim(self, key):
        return self._quantities[key][1]

    @param.depends("key", watch=True)
    def _reset_range(self):
        lo, hi, n = self._sweepable[self.key]
        dim, system = self._dim(self.key), self.session.units
        self._exact = {}
        self.param.update(start=U.to_display(lo, dim, system), stop=U.to_display(hi, dim, system), count=n)
        self._relabel()

    @param.depends("series_key", watch=True)
    def _relabel(self):
        system = self.session.units
        dim = self._dim(self.key)
        self.param.start.label = U.with_unit("From", dim, system)
        self.param.stop.label = U.with_unit("To", dim, system)
        if self.series_key == "none":
            self.param.series_values.label = "Second parameter values"
        else:
            self.param.series_values.label = U.with_unit("Values", self._dim(self.series_key), system)

    def _on_units(self, event):
        """Show the range in the new units, rounded for reading (246.06 ft, not 246.062992126), while the
        exact SI ends are kept: an untouched range sweeps the same values after SI -> field -> SI."""
        from dashboard.forms import fmt_number

        old, new = event.old, event.new
        dim = self._dim(self.key)
        values = {}
        for name in ("start", "stop"):
            si = self._si(name, old)
            shown = float(fmt_number(U.to_display(si, dim, new)))
            self._exact[name] = (shown, si)
            values[name] = shown
        if self.series_key != "none" and self.series_values.strip():
            try:
                sdim = self._dim(self.series_key)
                sv = [U.to_display(U.from_display(v, sdim, old), sdim, new) for v in self._series_numbers()]
                values["series_values"] = ", ".join(fmt_number(v) for v in sv)
            except ValueError:
                pass
        self.param.update(**values)
        self._relabel()

    def _si(self, name: str, system: str) -> float:
        """SI value of the range end `name`: the exact one kept at the last unit switch if the box still shows
        it, else the box's value converted."""
        shown, si = self._exact.get(name, (None, None))
        value = getattr(self, name)
        if shown is not None and value == shown:
            return si
        return float(U.from_display(float(value), self._dim(self.key), system))

    def _series_numbers(self):
        return [float(t) for t in self.series_values.replace(";", ",").split(",") if t.strip()]

    def spec(self) -> dict:
        """{'key', 'values' (SI list), 'series' (None or (key, SI list))}; raises ValueError on bad text."""
        system = self.session.units
        dim = self._dim(self.key)
        values = [float(v) for v in np.linspace(self._si("start", system), self._si("stop", system), self.count)]
        if self.key in ("drilling.rop_ref", "oscillator.frequency", "oscillator.shock_tool_stiffness",
                        "drilling.wob", "oscillator.force_amplitude") and min(values) <= 0:
            raise ValueError(f"{self._quantities[self.key][0]}: the range must be above zero")
        series = None
        if self.series_key != "none":
            if self.series_key == self.key:
                raise ValueError("the second parameter must differ from the swept one")
            try:
                nums = self._series_numbers()
            except ValueError:
                raise ValueError(f"second parameter values {self.series_values!r}: not a list of numbers") from None
            if not nums:
                raise ValueError("give the second parameter's values, e.g. '20, 40'")
            sdim = self._dim(self.series_key)
            series = (self.series_key, [float(U.from_display(v, sdim, system)) for v in nums])
        return {"key": self.key, "values": values, "series": series}

    # ------------------------------------------------------------- the case file's `study` block
    def study_block(self) -> dict:
        """This sweep's set-up as keys of the case's `study` block (SI): the placement sweep as
        placement_start/stop/step (+ placement_series_*), the parameter sweep as sweep_param/values (+ series_*).
        Raises ValueError on bad settings (as spec())."""
        spec = self.spec()
        out = {}
        if self._prefix == "placement":
            v = spec["values"]
            out.update(placement_start=v[0], placement_stop=v[-1],
                       placement_step=(v[-1] - v[0]) / (len(v) - 1) if len(v) > 1 else 1.0)
            names = ("placement_series_param", "placement_series_values")
        else:
            out.update(sweep_param=spec["key"], sweep_values=spec["values"])
            names = ("series_param", "series_values")
        if spec["series"] is not None:
            out[names[0]], out[names[1]] = spec["series"][0], spec["series"][1]
        return out

    def apply_study(self, block: dict) -> None:
        """Show the set-up of a case's `study` block (SI) in the boxes; keys not for this sweep are ignored."""
        from dashboard.forms import fmt_number

        system = self.session.units
        if self._prefix == "placement":
            if "placement_start" not in block:
                return
            key, lo = "oscillator.distance_from_bit", block["placement_start"]
            hi = block.get("placement_stop", lo)
            step = block.get("placement_step") or (hi - lo)
            count = int(round((hi - lo) / step)) + 1 if step > 0 else 2
            series = block.get("placement_series_param"), block.get("placement_series_values")
        else:
            if "sweep_param" not in block or block["sweep_param"] not in self.param.key.objects.values():
                return
            key, values = block["sweep_param"], block["sweep_values"]
            lo, hi, count = min(values), max(values), len(values)
            series = block.get("series_param"), block.get("series_values")
        lo_b, hi_b = self.param.count.bounds
        self.key = key  # resets the range: set the range after
        dim = self._dim(key)
        self._exact = {"start": (float(fmt_number(U.to_display(lo, dim, system))), lo),
                       "stop": (float(fmt_number(U.to_display(hi, dim, system))), hi)}
        values = {"start": self._exact["start"][0], "stop": self._exact["stop"][0],
                  "count": min(hi_b, max(lo_b, count))}
        skey, svals = series
        if skey and skey in self.param.series_key.objects.values():
            sdim = self._dim(skey)
            values.update(series_key=skey,
                          series_values=", ".join(fmt_number(U.to_display(v, sdim, system)) for v in svals))
        else:
            values.update(series_key="none", series_values="")
        self.param.update(**values)

    def __panel__(self):
        widgets = []
        css = lambda name: [f"detf-{self._prefix}-{name}"]  # noqa: E731
        if len(self.param.key.objects) > 1:
            widgets.append(pn.widgets.Select.from_param(self.param.key, label="Parameter", css_classes=css("key")))
        widgets += [pn.Row(pn.widgets.FloatInput.from_param(self.param.start, width=110, css_classes=css("start")),
                           pn.widgets.FloatInput.from_param(self.param.stop, width=110, css_classes=css("stop")),
                           pn.widgets.IntInput.from_param(self.param.count, width=80, label="Points",
                                                          css_classes=css("count"))),
                    pn.widgets.Select.from_param(self.param.series_key, label="Second parameter (curve family)",
                                                 css_classes=css("series-key")),
                    pn.widgets.TextInput.from_param(self.param.series_values, placeholder="e.g. 20, 40",
                                                    css_classes=css("series-values"))]
        return pn.Column(*widgets, sizing_mode="stretch_width")
