"""A sweep's range as the user sets it: the parameter, from, to, how many points and an optional second
parameter (a family of curves), in display units; `spec()` gives the SI values the runs take, and
`study_block()` / `apply_study()` write and read the case file's `study` block.

One form, three uses: the placement sweep of the Run button (key fixed), the parameter sweep tab (key chosen),
and the two axes of the design map.
"""
from __future__ import annotations

import numpy as np
import panel as pn
import param

from dashboard import units as U
from dashboard.units import fmt_number
from dashboard.state import QUANTITIES, SWEEPABLE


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
        super().__init__(**params)
        self.session = session
        self.prefix = prefix  # "placement": the Run button's sweep; also the css prefix browser tests hook on
        self.param.key.objects = {QUANTITIES[k][0]: k for k in keys}
        self.param.series_key.objects = {"none": "none", **{QUANTITIES[k][0]: k for k in SWEEPABLE}}
        self.key = keys[0]
        self._units = session.units
        self._exact = {}  # range end -> (value shown, exact SI value) after a unit switch
        self._reset_range()
        session.param.watch(self._on_units, "units")

    def _dim(self, key):
        return QUANTITIES[key][1]

    def _shown(self, si: float, key: str, system: str) -> float:
        """An SI value as its box shows it: in display units, by the quantity's one rounding rule
        (`units.DECIMALS`: 6692.9 ft, 10.43 ppg), the same as every other box, sentence and export."""
        dim = self._dim(key)
        return float(fmt_number(U.to_display(si, dim, system), decimals=U.decimals(dim, system)))

    def _series_text(self, key: str, values_si, system: str) -> str:
        return ", ".join(fmt_number(self._shown(v, key, system)) for v in values_si)

    @param.depends("key", watch=True)
    def _reset_range(self):
        lo, hi, n = SWEEPABLE[self.key]
        system = self.session.units
        # The default ends exactly (75 m), shown rounded (246.1 ft): an untouched box sweeps the exact value.
        self._exact = {name: (self._shown(si, self.key, system), si) for name, si in (("start", lo), ("stop", hi))}
        self.param.update(start=self._exact["start"][0], stop=self._exact["stop"][0], count=n)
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
        """Show the range in the new units, rounded by the quantity's rule (246.1 ft, not 246.062992126), while
        the exact SI ends are kept: an untouched range sweeps the same values after SI -> field -> SI."""
        old, new = event.old, event.new
        values = {}
        for name in ("start", "stop"):
            si = self._si(name, old)
            shown = self._shown(si, self.key, new)
            self._exact[name] = (shown, si)
            values[name] = shown
        if self.series_key != "none" and self.series_values.strip():
            try:
                sdim = self._dim(self.series_key)
                values["series_values"] = self._series_text(
                    self.series_key, [U.from_display(v, sdim, old) for v in self._series_numbers()], new)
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
        values = [float(v) for v in np.linspace(self._si("start", system), self._si("stop", system), self.count)]
        if self.key in ("drilling.rop_ref", "oscillator.frequency", "oscillator.shock_tool_stiffness",
                        "drilling.wob", "oscillator.force_amplitude") and min(values) <= 0:
            raise ValueError(f"{QUANTITIES[self.key][0]}: the range must be above zero")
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
        if self.prefix == "placement":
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
        system = self.session.units
        if self.prefix == "placement":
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
        self._exact = {"start": (self._shown(lo, key, system), lo), "stop": (self._shown(hi, key, system), hi)}
        values = {"start": self._exact["start"][0], "stop": self._exact["stop"][0],
                  "count": min(hi_b, max(lo_b, count))}
        skey, svals = series
        if skey and skey in self.param.series_key.objects.values():
            values.update(series_key=skey, series_values=self._series_text(skey, svals, system))
        else:
            values.update(series_key="none", series_values="")
        self.param.update(**values)

    def __panel__(self):
        widgets = []
        css = lambda name: [f"detf-{self.prefix}-{name}"]  # noqa: E731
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
