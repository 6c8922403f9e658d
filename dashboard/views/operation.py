"""Operation inputs: hole and friction, mud, the slide-drilling target and rock law; numerics under
"Advanced"."""
from __future__ import annotations

import panel as pn

from dashboard.forms import QuantityForm, quantity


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

    def __panel__(self):
        w = self.widget
        half = dict(sizing_mode="stretch_width", min_width=140)

        def pair(a, b):
            return pn.Row(w(a, **half), w(b, **half), sizing_mode="stretch_width")

        return pn.Column(
            pn.pane.Markdown("#### Hole & friction", margin=(0, 10)),
            pair("bit_diameter", "casing_shoe"), pair("friction_cased", "friction_open"),
            pn.pane.Markdown("#### Mud", margin=(0, 10)),
            pair("mud_density", "flow_rate"), pair("plastic_viscosity", "yield_point"),
            pn.pane.Markdown("#### Slide drilling", margin=(0, 10)),
            w("wob"), pair("rop_ref", "wob_ref"), w("wob_threshold"),
            pn.Card(pair("duration", "transient"), pair("element_length", "sample_interval"),
                    pair("time_step_safety", "blocks"), pair("bit_model", "damping"), w("contact_update"),
                    title="Advanced: numerics", collapsed=True, sizing_mode="stretch_width"),
            sizing_mode="stretch_width",
        )
