"""The oscillator's inputs: placement, force, frequency, shock tool, force model, a catalogue tool that fits the
hole, and the tool's geometry. (The placement-sweep range shown beside them is a `SweepSettings`.)

A case with several tools (`oscillators`) shows a tool selector above them: the inputs, the catalogue pick
and the tool as it runs are the selected tool's (`Session.tool`, `Session.key_for`). **Add a tool** puts a copy
of the selected tool a quarter wavelength above it; **Remove this tool** takes it out (one tool left is the
one-tool case again)."""
from __future__ import annotations

import functools

import panel as pn

from dashboard import units as U
from dashboard.common import Text
from dashboard.forms import QuantityForm, quantity
from dashboard.sentences import geometry_assumed
from dashboard.state import QUANTITIES
from dashboard import tools
from engine.well.mwd import placement_limit

# What a catalogue tool takes from the flow rate when its box is blank (the engine's hydraulics).
FOLLOWS_FLOW = ("oscillator.frequency", "oscillator.force_amplitude")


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

    def __init__(self, session, **params):
        super().__init__(session, **params)
        self._info = Text(self._wave_text(), margin=(0, 10))
        session.param.watch(lambda *e: setattr(self._info, "object", self._wave_text()), ["case", "units"])
        # A catalogue tool by size (those that fit the hole), and the tool as it runs (from the flow rate).
        self.tool_pick = pn.widgets.Select(name="Catalogue tool (fits the hole)", options=self._tool_options(),
                                           value=session.tool_item().get("catalogue") or "",
                                           css_classes=["detf-tool-pick"])
        self.tool_pick.param.watch(lambda e: self.pick_tool(e.new), "value")
        self._tool = Text(self._tool_text(), margin=(0, 10), styles={"font-size": "0.9em"})
        # Several tools: which one the inputs edit, and adding or removing one.
        self.tool_select = pn.widgets.Select(label="Tool to edit", options=self._tool_names(), value=session.selected,
                                             visible=tools.count(session.case) > 1, css_classes=["detf-tool-select"])
        self.tool_select.param.watch(lambda e: e.new is not None and session.select_tool(e.new), "value")
        self.add_button = pn.widgets.Button(label="Add a tool", width=120, css_classes=["detf-add-tool"],
                                            description="A copy of the selected tool, a quarter wavelength above it")
        self.add_button.on_click(lambda e: session.add_tool())
        self.remove_button = pn.widgets.Button(label="Remove this tool", width=150, css_classes=["detf-remove-tool"],
                                               disabled=tools.count(session.case) < 2,
                                               description="Take the selected tool out of the string")
        self.remove_button.on_click(lambda e: session.remove_tool())
        session.param.watch(self._on_case_tool, ["case", "units", "tool"])

    def type_text(self, name: str, text: str) -> bool:
        """As `QuantityForm.type_text`; with a catalogue tool, a blank frequency or force box gives the value
        back to the flow rate (the tool as it runs), instead of 'a value is needed'."""
        key = self.FIELDS.get(name)
        if (text or "").strip() == "" and key in FOLLOWS_FLOW and self.session.tool_settings() is not None:
            if key.split(".")[1] not in self.session.tool_item():
                self._show(name)  # already following the flow rate
                return True
            ok = self.session.update({key: None})
            if ok:
                self.session.notify("info", f"{QUANTITIES[key][0]} follows the flow rate again: "
                                            f"{self._tool_text().split('.')[0].replace('**', '')}.")
            self._pull()
            return ok
        return super().type_text(name, text)

    def _tool_options(self) -> dict:
        return {"none (the values below)": "", **dict(_tools_fitting(self.session.case.hole.bit_diameter))}

    def pick_tool(self, key: str) -> bool:
        """Use catalogue tool `key` ('' for none): its geometry, spring and hydraulics replace the tool's values,
        so frequency and force follow the flow rate; with none, the values shown below stay as they are."""
        current = self.session.tool_item().get("catalogue") or ""
        if (key or "") == current:
            return True
        keys = ("length", "shock_tool_length", "od", "id", "linear_mass", "frequency", "force_amplitude",
                "shock_tool_stiffness")
        if not key:  # keep the tool as it runs now, as explicit values (the selected tool's)
            osc = self.session.case.oscillators[self.session.selected]
            return self.session.update({"oscillator.catalogue": None,
                                        **{f"oscillator.{k}": getattr(osc, k) for k in keys}})
        return self.session.update({"oscillator.catalogue": key, **{f"oscillator.{k}": None for k in keys}})

    def _tool_names(self) -> dict:
        """Selector options: the driller's name of each tool ('Tool 2 (upper), 276 m from the bit') -> index."""
        case, system = self.session.case, self.session.units
        return {tools.name(case, i, system): i for i in range(tools.count(case))}

    def _on_case_tool(self, *events):
        options = self._tool_options()
        if options != self.tool_pick.options:  # only a new hole size changes what fits
            self.tool_pick.options = options
        value = self.session.tool_item().get("catalogue") or ""
        if value != self.tool_pick.value:
            self.tool_pick.value = value
        self._tool.object = self._tool_text()
        names = self._tool_names()
        if names != self.tool_select.options:
            self.tool_select.options = names
        if self.tool_select.value != self.session.selected:
            self.tool_select.value = self.session.selected
        several = len(names) > 1
        if self.tool_select.visible != several:
            self.tool_select.visible = several
        if self.remove_button.disabled == several:
            self.remove_button.disabled = not several

    def _tool_text(self) -> str:
        from dashboard.text import plain

        t, system = self.session.tool_settings(), self.session.units
        if t is None:
            return ""
        parts = [f"Runs at **{U.shown(t.frequency, 'frequency', system)}**, "
                 f"**{U.shown(t.force_amplitude, 'force', system)}**"]
        if t.pressure_drop is not None:  # a pump pressure: bar or psi, as the standpipe gauge reads
            parts.append(f"pulse {U.shown(t.pressure_drop, 'pump_pressure', system)}, pump-open force "
                         f"{U.shown(t.pump_open_force, 'force', system)}")
        names = {"frequency": "Frequency", "force_amplitude": "Force amplitude", "pressure_drop": "Pulse"}
        src = "; ".join(f"{names[k]}: {plain(v)}" for k, v in t.sources.items() if k in names)
        osc = self.session.case.oscillators[self.session.selected]
        notes = [plain(geometry_assumed(t, osc, system) if n == t.geometry_note else tools.in_words(n))
                 for n in (*t.warnings, *t.assumptions)]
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
        mind = U.to_display(placement_limit(self.session.case)[0], "length", system)  # mwd.placement_limit
        return (f"Wave speed near the bit ≈ {c:,.0f} {u}/s, so λ = c/f ≈ **{lam:,.0f} {u}**: DETF peaks are "
                f"expected near odd ¼λ ({lam / 4:,.0f}, {3 * lam / 4:,.0f} {u}) and dips near ½λ multiples. "
                f"Keep the tool ≥ {mind:,.0f} {u} from the bit (MWD).")

    def __panel__(self):
        w = self.field
        return pn.Column(
            pn.pane.Markdown("#### Oscillator", margin=(0, 10)),
            self.tool_select, pn.Row(self.add_button, self.remove_button),
            self.tool_pick, self._tool,
            w("distance"), w("force"), w("frequency"), w("stiffness"), w("force_model"),
            self._info,
            pn.Card(w("length"), w("od"), w("id"), w("linear_mass"), w("modulus"),
                    title="Tool geometry", collapsed=True, sizing_mode="stretch_width"),
            sizing_mode="stretch_width",
        )
