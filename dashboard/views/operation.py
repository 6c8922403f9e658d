"""Operation inputs: hole and friction, mud, the slide-drilling target and rock law; numerics under
"Advanced"."""
from __future__ import annotations

import panel as pn

from dashboard.common import ExportBar
from dashboard.forms import QuantityForm, quantity
from dashboard.views.pump import PumpForm


class OperationView(QuantityForm):
    """Hole, mud, drilling and numerics settings of the case."""

    bit_diameter = quantity("hole.bit_diameter")
    casing_shoe = quantity("hole.casing_shoe")
    friction_cased = quantity("hole.friction_cased", step=0.01)
    friction_open = quantity("hole.friction_open", step=0.01)
    mud_density = quantity("mud.density")
    plastic_viscosity = quantity("mud.plastic_viscosity")
    yield_point = quantity("mud.yield_point")
    flow_rate = quantity("mud.flow_rate")
    wob = quantity("drilling.wob")
    rop_ref = quantity("drilling.rop_ref")
    wob_ref = quantity("drilling.wob_ref")
    wob_threshold = quantity("drilling.wob_threshold")
    element_length = quantity("numerics.element_length")
    duration = quantity("numerics.duration")
    transient = quantity("numerics.transient")
    sample_interval = quantity("numerics.sample_interval", step=0.001)
    time_step_safety = quantity("numerics.time_step_safety", step=0.05)
    blocks = quantity("numerics.blocks")
    bit_model = quantity("numerics.bit_model")
    contact_update = quantity("numerics.contact_update")
    damping = quantity("numerics.damping")

    def __init__(self, session, **params):
        super().__init__(session, **params)
        # Where the flow rate is set: the standpipe pressure, the flow-rate window (tool range, pump limits)
        # and, in red, a limit passed (engine.well.pressure.flow_rate_advice).
        self.pressure_note = pn.pane.Markdown("", margin=(0, 10), sizing_mode="stretch_width")
        self.pressure_export = ExportBar("pressure", session)  # the budget term by term (CSV) or its bar chart
        self.pump = PumpForm(session)  # the pump's limits, the bit's nozzles and the MWD that the note checks
        session.param.watch(lambda *e: self._show_pressure(), ["case", "units"])
        self._show_pressure()

    def _show_pressure(self) -> None:
        from engine.well.pressure import flow_rate_advice

        from dashboard.sentences import for_driller

        text, alert = flow_rate_advice(self.session.case, self.session.units)
        self.pressure_note.styles = {"color": "#c0392b"} if alert else {}
        self.pressure_note.object = for_driller(text)  # the inputs by their labels, not the case's keys

    def __panel__(self):
        w = self.field
        half = dict(sizing_mode="stretch_width", min_width=140)

        def pair(a, b):
            return pn.Row(w(a, **half), w(b, **half), sizing_mode="stretch_width")

        return pn.Column(
            pn.pane.Markdown("#### Hole & friction", margin=(0, 10)),
            pair("bit_diameter", "casing_shoe"), pair("friction_cased", "friction_open"),
            pn.pane.Markdown("#### Mud", margin=(0, 10)),
            pair("mud_density", "flow_rate"), pair("plastic_viscosity", "yield_point"), self.pressure_note,
            pn.Row(pn.pane.Markdown("Pressure budget, term by term", margin=(0, 10)), pn.HSpacer(),
                   self.pressure_export), self.pump,
            pn.pane.Markdown("#### Slide drilling", margin=(0, 10)),
            w("wob"), pair("rop_ref", "wob_ref"), w("wob_threshold"),
            pn.Card(pair("duration", "transient"), pair("element_length", "sample_interval"),
                    pair("time_step_safety", "blocks"), pair("bit_model", "damping"), w("contact_update"),
                    title="Advanced: numerics", collapsed=True, sizing_mode="stretch_width"),
            sizing_mode="stretch_width",
        )
