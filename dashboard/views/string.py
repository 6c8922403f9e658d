"""String composition: an editable table from the bit up, a component-library picker, totals, and a
diagram of the string with the oscillator's position."""
from __future__ import annotations

import copy
import math

import holoviews as hv
import pandas as pd
import panel as pn
import param

from dashboard import units as U
from dashboard.common import HEADER_WRAP, ExportBar, Text, framewise
from dashboard.plots.well import string_diagram
from dashboard.text import plain
from engine.case import COMPONENT_KEYS

G = 9.80665
DEFAULT_JOINT = 9.144  # m (30 ft): the joint length given to a row switched to joints


def _columns(system):
    return {"name": "Component", "kind": "Kind", "od": U.with_unit("OD", "diameter", system),
            "id": U.with_unit("ID", "diameter", system), "joints": "Joints",
            "joint_length": U.with_unit("Joint length", "length", system),
            "length": U.with_unit("Length", "length", system), "to_surface": "To surface",
            "linear_mass": U.with_unit("Linear mass", "linear_mass", system)}


_DIMS = {"od": "diameter", "id": "diameter", "joint_length": "length", "length": "length",
         "linear_mass": "linear_mass"}


def _shown(value) -> str:
    """A cell value as the user typed it ('2.5', 'abc'), never its Python repr (np.float64(2.5))."""
    from dashboard.units import fmt_number

    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return fmt_number(value) if math.isfinite(float(value)) else str(value)
    return repr(str(value))


def _row_name(i: int) -> str:
    """Table wording of the engine's 0-based component index: 0 -> 'row 1 (at the bit)'."""
    return f"row {i + 1}" + (" (at the bit)" if i == 0 else "")


def row_wording(message: str, error, system: str = "si") -> str:
    """`message` with the string entry that `error` (the engine's InputError) is about worded as the table shows
    it: its key 'string[0].length' (row 0) becomes 'row 1 (at the bit), Length (m)', the table's 1-based row and
    column title. Unchanged when the error is about no row of the string."""
    key = getattr(error, "key", None) or ""
    if getattr(error, "row", None) is None or not key.startswith("string["):
        return message
    name = _row_name(error.row)
    field = key.partition("].")[2]
    if field:
        name += f", {_columns(system).get(field, field.replace('_', ' '))}"
    return message.replace(key, name)


class StringView(pn.viewable.Viewer):
    """The drill string, listed from the bit up (row 1 is at the bit)."""

    library_item = param.Selector(default=None, objects=[], label="Component library",
                                  doc="A component from data/components.json (with its sources).")

    def __init__(self, session, **params):
        super().__init__(**params)
        from engine.well.string import load_library

        self.session = session
        self.library = load_library()
        self.source = Text("", sizing_mode="stretch_width", margin=(0, 10),
                           styles={"font-size": "0.85em", "color": "#555"})
        self.param.library_item.objects = list(self.library)
        self.library_item = next(iter(self.library))
        # Headers wrap (and carry no sort arrow), so the units in them are never cut to "Linear …".
        # fit_data_stretch: columns as wide as their contents (component names are never cut), the last
        # stretched to the width.
        self.table = pn.widgets.Tabulator(self._frame(), show_index=False, selectable=1, height=230,
                                          sizing_mode="stretch_width", layout="fit_data_stretch", theme="simple",
                                          configuration=HEADER_WRAP, sortable=False,
                                          editors={"To surface": {"type": "tickCross"}},
                                          formatters=self._formatters())
        self.table.on_edit(self._on_edit)
        self.table.on_click(self._on_click)  # a click on any cell selects its row (not only the row's edge)
        self.add_button = pn.widgets.Button(label="Insert above selected row", color="primary")
        self.bit_button = pn.widgets.Button(label="Insert at the bit", color="primary", css_classes=["detf-insert-bit"])
        self.remove_button = pn.widgets.Button(label="Remove selected row", color="light")
        self.add_button.on_click(lambda e: self._insert_clicked())
        self.bit_button.on_click(lambda e: self.insert(self.library_item, -1))
        self.remove_button.on_click(lambda e: self.remove(self._selected()))
        self.export_bar = ExportBar("string", session)
        self.totals = Text(self._totals(), sizing_mode="stretch_width", margin=(0, 10))
        self._pipe = hv.streams.Pipe(data=self._payload())
        self.diagram = hv.DynamicMap(lambda data: framewise(string_diagram(**data)), streams=[self._pipe])
        self._show_source()
        session.param.watch(self._refresh, ["case", "units"])
        session.param.watch(lambda *e: self._show_source(), "units")

    # ----------------------------------------------------------------- table <-> case
    def _records(self) -> list[dict]:
        return copy.deepcopy(self.session.case.document["string"])

    def _frame(self) -> pd.DataFrame:
        system = self.session.units
        from engine import study

        segs = study.segments_of(self.session.case, False)
        rows = []
        for rec, seg in zip(self._records(), segs):
            row = {}
            for key, col in _columns(system).items():
                v = rec.get(key)
                if key == "length":
                    v = seg.length  # shown for every row: given, joints × joint length, or to surface
                if key in _DIMS and v is not None:
                    v = U.to_display(v, _DIMS[key], system)
                if key == "to_surface":
                    v = bool(v)
                row[col] = v
            rows.append(row)
        return pd.DataFrame(rows, columns=list(_columns(system).values()))

    def _formatters(self):
        from bokeh.models.widgets.tables import BooleanFormatter, NumberFormatter

        cols = _columns(self.session.units)
        # Pipe sizes are read to 3 decimals in inches (4.276 in), to 0.1 mm in SI.
        dia = "0.000" if self.session.units == "field" else "0.0"
        f = {cols["od"]: NumberFormatter(format=dia), cols["id"]: NumberFormatter(format=dia),
             cols["linear_mass"]: NumberFormatter(format="0.00")}
        f.update({cols["joint_length"]: NumberFormatter(format="0.00"), cols["length"]: NumberFormatter(format="0,0.0"),
                  cols["joints"]: NumberFormatter(format="0"), cols["to_surface"]: BooleanFormatter()})
        return f

    def _on_click(self, event):
        if event.row is not None and self.table.selection != [event.row]:
            self.table.selection = [event.row]

    def _selected(self):
        sel = self.table.selection
        return sel[0] if sel else None

    def _on_edit(self, event):
        system = self.session.units
        key = {v: k for k, v in _columns(system).items()}[event.column]
        records = self._records()
        rec = records[event.row]
        value = event.value
        if isinstance(value, float) and math.isnan(value):
            value = None
        if key in ("name", "kind"):
            rec[key] = str(value or "").strip() or rec.get(key, "component")
        elif key in ("od", "id", "linear_mass"):
            rec[key] = None if value is None else U.from_display(float(value), _DIMS[key], system)
        elif key in ("joints", "joint_length"):
            if key == "joints" and value is not None:
                try:
                    number = float(value)
                except (TypeError, ValueError):
                    number = float("nan")
                if not math.isfinite(number) or number != int(number) or number < 1:
                    self.session.notify("danger", f"String not applied: {_row_name(event.row)}, Joints: "
                                                  f"{_shown(value)} is not a whole number of joints (1 or more).")
                    self.table.value = self._frame()
                    return
                value = int(number)
            for k in ("length", "to_surface"):
                rec.pop(k, None)
            rec.setdefault("joint_length", DEFAULT_JOINT)
            rec.setdefault("joints", 1)
            rec[key] = (value if key == "joints" else U.from_display(float(value), "length", system)) \
                if value is not None else None
        elif key == "length":
            for k in ("joints", "joint_length", "to_surface"):
                rec.pop(k, None)
            rec["length"] = None if value is None else U.from_display(float(value), "length", system)
        elif key == "to_surface":
            for k in ("joints", "joint_length", "length", "to_surface"):
                rec.pop(k, None)
            if value:
                rec["to_surface"] = True
            else:
                rec["length"] = U.from_display(float(self.table.value.iloc[event.row][_columns(system)["length"]]),
                                               "length", system)
        if not self._set_string(records):
            self.table.value = self._frame()  # refused: show the case's string again

    def _set_string(self, records) -> bool:
        """Session.set_string, with the engine's 0-based 'string[0].length' worded as the table's rows."""
        s = self.session
        ok = s.set_string(records)
        if not ok:
            s.notify("danger", row_wording(s.alert, s.refused, s.units))
        return ok

    def _insert_clicked(self):
        row = self._selected()
        if row is None:
            self.session.notify("warning", "Select a row of the string table first: the library part is inserted "
                                           "above it (row 1 is at the bit).")
            return False
        return self.insert(self.library_item, row)

    def insert(self, name: str, below: int | None = None) -> bool:
        """Insert library component `name` above row `below` (0-based; -1: at the bit, as the new row 1;
        None: just below the 'to surface' row)."""
        entry = self.library[name]
        rec = {k: v for k, v in entry.items() if k in COMPONENT_KEYS}
        if "joint_length" in rec and "length" not in rec:
            rec["joints"] = 1
        records = self._records()
        if below is None:
            at = len(records) - 1 if records and records[-1].get("to_surface") else len(records)
        else:
            at = below + 1
        records.insert(at, rec)
        if self._set_string(records):
            self.table.selection = [at]
            if entry.get("kind") == "oscillator":  # in the string it is dead weight: no pulse, no shock tool
                self.session.notify("warning", f"{name} inserted as a plain string part: it adds its length and "
                                               "weight only, it does not pulse. The tool that pulses is set on the "
                                               "Oscillator & operation tab (its distance from the bit); remove "
                                               "this row unless the string really carries a second, idle tool.")
            return True
        return False

    def remove(self, row: int | None) -> bool:
        if row is None:
            self.session.notify("warning", "Select a row of the string table first.")
            return False
        records = self._records()
        if len(records) <= 1:
            self.session.notify("warning", "The string needs at least one component.")
            return False
        records.pop(row)
        return self._set_string(records)

    # ----------------------------------------------------------------- display
    def _payload(self):
        from engine import study

        case = self.session.case
        from dashboard import tools

        return {"segments": study.segments_of(case, True), "system": self.session.units,
                "osc_distance": tools.marks(case)}  # every tool marked (a list with several)

    def _totals(self) -> str:
        from engine import study
        from engine.well.mud import buoyancy_factor
        from engine.well.string import component_at

        case, system = self.session.case, self.session.units
        segs = study.segments_of(case, True)
        length = segs[-1].top
        weight = sum(s.component.linear_mass * s.length for s in segs) * G
        bf = buoyancy_factor(case.mud.density, case.string[0].density)
        replaced = component_at(study.segments_of(case, False), case.oscillator.distance_from_bit).name
        lu, fu = U.label("length", system), U.label("force", system)
        return (f"**Total length** {U.to_display(length, 'length', system):,.1f} {lu} · "
                f"**weight in air** {U.to_display(weight, 'force', system):,.0f} {fu} · "
                f"**buoyed** {U.to_display(weight * bf, 'force', system):,.0f} {fu} (BF {bf:.3f}) · "
                + (f"{len(case.oscillators)} tools: "  # several tools: where each is (tool 1, 2, ... as the case lists)
                   + ", ".join(f"{U.to_display(o.distance_from_bit, 'length', system):,.0f}" for o in case.oscillators)
                   + f" {lu} from the bit" if len(case.oscillators) > 1 else
                   f"oscillator {U.to_display(case.oscillator.distance_from_bit, 'length', system):,.0f} {lu} from the "
                   f"bit, replacing {U.to_display(case.oscillator.length, 'length', system):.1f} {lu} of "
                   f"{plain(replaced)}"))

    @param.depends("library_item", watch=True)
    def _show_source(self):
        e = self.library.get(self.library_item, {})
        system = self.session.units

        def shown(key, dim, digits):
            raw = e.get(key)
            if raw is None:
                return None
            try:
                from engine.units import to_si
                si = to_si(raw, "length" if dim in ("diameter", "length") else dim, f"library.{key}")
            except Exception:
                return str(raw)
            return f"{U.to_display(si, dim, system):.{digits}f} {U.label(dim, system)}"

        dia = 3 if system == "field" else 1
        bits = [f"OD {shown('od', 'diameter', dia)}", f"ID {shown('id', 'diameter', dia)}",
                shown("linear_mass", "linear_mass", 1)]
        if e.get("length") is not None:
            bits.append(f"length {shown('length', 'length', 2)}")
        elif e.get("joint_length") is not None:
            bits.append(f"joints of {shown('joint_length', 'length', 2)}")
        self.source.object = f"{' · '.join(b for b in bits if b)}. *Source:* {e.get('source', 'n/a')}"

    def _refresh(self, *events):
        # Only what changed is sent to the browser: an edit of the force leaves the table and the diagram as
        # they are (re-sending the table costs ~0.3 s of the edit's round trip).
        units = any(e.name == "units" for e in events)
        frame = self._frame()
        changes = {} if (not units and frame.equals(self.table.value)) else {"value": frame}
        if units:
            changes["formatters"] = self._formatters()
        if changes:
            self.table.param.update(**changes)
        self.totals.object = self._totals()
        payload = self._payload()
        if units or payload["segments"] != self._pipe.data["segments"] or \
                payload["osc_distance"] != self._pipe.data["osc_distance"]:
            self._pipe.send(payload)

    def __panel__(self):
        return pn.Column(
            pn.pane.Markdown("#### String from the bit up (row 1 is at the bit; edit cells to change)", margin=(0, 10)),
            self.table,
            pn.Row(pn.widgets.Select.from_param(self.param.library_item, width=300), self.add_button,
                   self.bit_button, self.remove_button, align="end"),
            self.source, self.totals,
            pn.Row(pn.HSpacer(), self.export_bar),
            pn.pane.HoloViews(self.diagram, sizing_mode="stretch_width", height=210),
            sizing_mode="stretch_width",
        )
