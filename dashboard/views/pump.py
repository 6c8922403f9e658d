"""The rig's hydraulic limits, the bit's nozzles and the MWD: the optional `rig`, `bit` and `mwd` sections of the
case, which change no run but set the standpipe pressure budget, the flow-rate window and the MWD checks
(engine/well/pressure.py, engine/well/mwd.py). Shown on the Oscillator & operation tab under the flow rate.

Every input here is optional: a blank box removes the value (the budget then takes its typical figure and
says so, or leaves out the check). Nozzle sizes and the telemetry band are lists, typed as the case file
takes them ("3x14" or "14, 14, 12"; "0.5:3 Hz").
"""
from __future__ import annotations

import panel as pn

from dashboard import units as U
from dashboard.forms import QuantityForm, quantity
from dashboard.quantities import LIST_INPUTS
from dashboard.state import QUANTITIES, value_of



class PumpForm(QuantityForm):
    """The pump's limits, the bit's total flow area or nozzles, and where the MWD sits and listens."""

    max_pump_pressure = quantity("rig.max_pump_pressure")
    max_flow_rate = quantity("rig.max_flow_rate")
    tfa = quantity("bit.tfa")
    mwd_distance = quantity("mwd.distance_from_bit")
    placement_limit = quantity("mwd.placement_limit")

    def __init__(self, session, **params):
        super().__init__(session, **params)
        self.lists = {key: pn.widgets.TextInput(name=label, placeholder=hint, description=doc,
                                                css_classes=[f"detf-{key.replace('.', '-').replace('_', '-')}"],
                                                sizing_mode="stretch_width", min_width=140)
                      for key, (label, hint, doc) in LIST_INPUTS.items()}
        self._shown_lists: dict[str, str] = {}
        for key, box in self.lists.items():
            box.param.watch(lambda e, key=key: self.type_list(key, e.new), "value")
        self._pull_lists()
        session.param.watch(lambda *e: self._pull_lists(), "case")

    def type_text(self, name: str, text: str) -> bool:
        """As `QuantityForm.type_text`, except that a blank box removes the value (every input here is
        optional: the budget takes its typical figure, or the check is left out)."""
        if (text or "").strip() == "":
            key = self.FIELDS[name]
            if value_of(self.session.case, key) is None:
                self._show(name)
                return True
            ok = self.session.update({key: None})
            self._pull()
            return ok
        return super().type_text(name, text)

    # ------------------------------------------------------------------ list inputs
    def _list_text(self, key: str) -> str:
        v = value_of(self.session.case, key)
        if v is None:
            return ""
        if key == "bit.nozzles":
            return ", ".join(str(int(x)) for x in v)
        return ":".join(U.fmt_number(x) for x in v)

    def _pull_lists(self) -> None:
        for key, box in self.lists.items():
            text = self._list_text(key)
            self._shown_lists[key] = text
            box.value = text

    def type_list(self, key: str, text: str) -> bool:
        """What typing `text` into a list box does: the case takes it (blank removes it), or a message names
        the input and what to type, and the box shows the case's value again. True if the case took it."""
        if text == self._shown_lists.get(key):
            return True  # our own redraw
        raw = (text or "").strip() or None
        with pn.io.hold():
            ok = self.session.update({key: raw})
            if not ok:
                self.session.notify("danger", f"{self.session.alert} {LIST_INPUTS[key][0]} kept at the previous value.")
            self._pull_lists()
        return ok

    def __panel__(self):
        w = self.field
        half = dict(sizing_mode="stretch_width", min_width=140)

        def pair(a, b):
            return pn.Row(a, b, sizing_mode="stretch_width")

        return pn.Card(
            pair(w("max_pump_pressure", **half), w("max_flow_rate", **half)),
            pair(w("tfa", **half), self.lists["bit.nozzles"]),
            pair(w("mwd_distance", **half), w("placement_limit", **half)),
            self.lists["mwd.pulse_frequency_band"],
            pn.pane.Markdown("Blank: not given (the budget uses a typical figure and says so). "
                             + ", ".join(QUANTITIES[k][0] for k in ("rig.max_pump_pressure", "bit.tfa"))
                             + " and the telemetry band change no run, only the pressure budget and the "
                               "warnings.", margin=(0, 10), styles={"font-size": "0.85em"}),
            title="Pump, bit & MWD (pressure budget)", collapsed=True, sizing_mode="stretch_width",
            css_classes=["detf-pump-card"],
        )
