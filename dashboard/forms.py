"""A form of case inputs in display units: the base of the oscillator, operation and trajectory views.

A subclass declares one `param` parameter per case key with `quantity(key)`; the form reads the case keys
back from those parameters (`FIELDS`: parameter name -> case key), so each field is written once. The form
keeps its parameters in the display units of the session's unit system (labels follow a unit switch); an edit
is converted to SI and applied through `Session.update`, and a refused edit shows the engine's message and
snaps the widget back to the case's value.

The schema's bounds are `softbounds` only: a hard bound would make `param` swallow an out-of-range value
before the engine sees it (the box would silently revert). The engine validates and explains instead.

Numbers are typed in text boxes (`TypedBox`): a plain number is in the display unit of the label, a
quantity with a unit (``13.5 klbf``) is converted with `engine.units.to_si` and the converted value shown.
Displayed values are rounded for reading (`dashboard.units.fmt_number`); a unit switch only redraws the boxes,
it never writes a value back to the case.
"""
from __future__ import annotations

import math

import panel as pn
import param

from dashboard import units as U
from dashboard.common import Html
from dashboard.state import QUANTITIES, Session, schema_entry
from dashboard.tools import dotted
from dashboard.runs.status import batched
from engine.errors import InputError
from engine.units import shorten

CASE_KEY = "case_key"  # where `quantity` notes a parameter's case key (the parameter's metadata)


def quantity(key: str, **extra) -> param.Parameter:
    """A parameter for case key `key`: label, doc and (SI-system) soft bounds from QUANTITIES and the schema;
    the key itself goes into the parameter's metadata, where `QuantityForm` finds it."""
    text, dim, doc = QUANTITIES[key]
    sdim, _, bounds = schema_entry(key)
    extra = dict(extra, metadata={CASE_KEY: key})
    if dim == "choice":
        options = sdim.split(":", 1)[1].split(",")
        return param.Selector(default=options[0], objects=options, label=text, doc=doc, **extra)
    if dim == "bool":
        return param.Boolean(default=False, label=text, doc=doc, **extra)
    if dim == "count":
        return param.Integer(default=None, allow_None=True, softbounds=bounds, label=text, doc=doc, **extra)
    return param.Number(default=None, allow_None=True, softbounds=_display_bounds(bounds, dim, "si"),
                        label=U.with_unit(text, dim, "si"), doc=doc, **extra)


def _display_bounds(bounds, dim, system):
    if not bounds:
        return None
    return tuple(None if b is None else U.to_display(float(b), dim, system) for b in bounds)


def parse_quantity(text: str, dim: str, system: str, key: str):
    """Text of a number box -> (display value or None, note). A bare number is in display units; a number
    with a unit is converted (note says how it was read). Raises InputError with a message for the user."""
    raw = (text or "").strip()
    if raw == "":
        return None, ""
    try:
        number = float(raw.replace("\u2212", "-"))
    except ValueError:
        pass
    else:
        # float() also reads 'nan', 'Infinity' and '1e309' (which overflows to inf): none is a value a case can
        # take, and passed on they read as a blank box ("missing required key", or an optional input cleared).
        if not math.isfinite(number):
            raise InputError(f"{key}: {shorten(raw)!r} is not a finite number; type a number such as 12.5",
                             key=key)
        return number, ""
    if dim in ("dimensionless", "count", "dls", "angle", "torque"):
        raise InputError(f"{key}: cannot read {raw[:60]!r} as a number", key=key)
    from engine.case import dimension_of
    from engine.units import to_si

    try:
        engine_dim = dimension_of(key)
    except (KeyError, IndexError):  # a key outside the schema: the display dimension has an SI unit too
        engine_dim = dim
    if engine_dim == "dimensionless" or not any(ch.isalpha() or ch in "°%" for ch in raw):
        raise InputError(f"{key}: cannot read {raw[:60]!r} as a number", key=key)
    si = to_si(raw, engine_dim, key)  # raises InputError (wrong dimension, bad text)
    shown = U.to_display(si, dim, system)
    return shown, f"read {raw!r} as {U.fmt_number(shown, decimals=U.decimals(dim, system))} {U.label(dim, system)}".rstrip()


# Runs once in each page (a Bokeh 'document_ready' callback, `install_typing_guard`). The server answers an edit
# by writing the converted value back into its box ('5 klbf' -> '22.241'). When that answer arrives while the
# user is already typing the next value, BokehJS sets the input's text to it: the typed text is replaced, and
# the Enter that follows sends nothing (the text equals what the server just set), so the edit is lost.
# The guard gives each typed-box input (its host has the class `detf-typed`) a `value` setter that holds a
# text sent from the server while the user has typed since their last Enter / leaving the box, and shows it
# when they leave the box without sending anything (Enter or leaving with new text sends it, and the server
# answers that newer text instead). Only standard DOM behaviour is relied on: 'input' events are composed
# (they reach the document from inside Bokeh's shadow roots) and BokehJS writes the text through `value`.
TYPING_GUARD_JS = """
if (!window.detfTypingGuard) {
  window.detfTypingGuard = true;
  const native = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, "value");
  const guard = (input) => {
    let typing = false;  // the user changed the text since it was last sent
    let held = null;     // the newest text the server sent meanwhile
    Object.defineProperty(input, "value", {
      configurable: true,
      get() { return native.get.call(this); },
      set(text) {
        if (typing && text !== native.get.call(this)) { held = text; return; }
        native.set.call(this, text);
      },
    });
    input.addEventListener("change", () => { typing = false; held = null; });  // sent: its answer follows
    input.addEventListener("blur", () => {
      typing = false;
      if (held !== null) { native.set.call(input, held); held = null; }
    });
    return () => { typing = true; };
  };
  document.addEventListener("input", (event) => {
    const path = event.composedPath();
    const input = path[0];
    if (!(input instanceof HTMLInputElement)) return;
    if (!path.some((el) => el.classList && el.classList.contains("detf-typed"))) return;
    if (!input.detfTyping) input.detfTyping = guard(input);
    input.detfTyping();
  }, true);
}
"""


def install_typing_guard(doc) -> None:
    """Install TYPING_GUARD_JS in the page of Bokeh document `doc` (once; nothing without a document)."""
    if doc is None or getattr(doc, "_detf_typing_guard", False):
        return
    from bokeh.models import CustomJS

    doc.js_on_event("document_ready", CustomJS(code=TYPING_GUARD_JS))
    doc._detf_typing_guard = True


class TypedBox(pn.widgets.TextInput):
    """A text box whose value reaches the server once per edit (Enter or leaving the box), at once.

    Panel's TextInput also subscribes the browser's 'enter-pressed' event and answers it by setting `value`
    to the typed text again: every Enter ran the edit twice and sent the typed text ('5 klbf') back over the
    converted one (22.241) before the converted one again: two extra messages, and a window in which a late
    write-back lands over a newer edit. The value is also handled at once, not after Panel's 50 ms debounce
    (it changes on Enter or blur only, never per keystroke)."""

    _priority_changes = ["value"]

    def __init__(self, **params):
        params["css_classes"] = [*params.get("css_classes", []), "detf-typed"]  # what the typing guard keys on
        super().__init__(**params)

    def _get_model(self, doc, root=None, parent=None, comm=None):
        return super(pn.widgets.TextInput, self)._get_model(doc, root, parent, comm)  # without 'enter-pressed'

    def resend(self) -> None:
        """Send the box's value to the browser even if the browser sent that very text: a write-back of an
        earlier edit (another text) may reach the browser after the user typed this one, and would stay on
        screen (typed 26, box shows 25.8) because the server believes the browser already shows 26."""
        for model, _ in list(self._models.values()):
            doc = model.document
            if doc is not None:
                doc.callbacks.notify_change(model, "value", self.value, self.value)


class QuantityForm(pn.viewable.Viewer):
    """Base: parameters mirror case keys in display units. Subclasses declare them with `quantity(key)` and
    set __panel__."""

    FIELDS: dict[str, str] = {}  # parameter name -> case key, read from the subclass's `quantity` parameters

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        declared = {name: p.metadata[CASE_KEY] for name, p in vars(cls).items()
                    if isinstance(p, param.Parameter) and p.metadata and CASE_KEY in p.metadata}
        cls.FIELDS = {**cls.FIELDS, **declared}

    def __init__(self, session: Session, **params):
        super().__init__(**params)
        self.session = session
        self._syncing = False
        self._boxes: dict[str, list] = {}
        self._units: dict[str, Html] = {}  # the unit shown beside a number box (`field`)
        self._relabel()
        self._pull()
        session.param.watch(lambda *e: self._pull(), ["case", "tool"])  # tool: the selected one of several
        session.param.watch(lambda *e: (self._relabel(), self._pull()), "units")
        if self.FIELDS:
            self.param.watch(self._on_edit, list(self.FIELDS))

    def _dimension(self, name: str) -> str:
        return QUANTITIES[self.FIELDS[name]][1]

    def _relabel(self) -> None:
        """Labels and soft bounds in the current unit system."""
        system = self.session.units
        for name, key in self.FIELDS.items():
            dim = self._dimension(name)
            if dim in ("choice", "bool", "count"):
                continue
            p = self.param[name]
            p.label = U.with_unit(QUANTITIES[key][0], dim, system)
            p.softbounds = _display_bounds(schema_entry(key)[2], dim, system)
            if name in self._units:
                self._units[name].object = U.label(dim, system)  # the box's title stays: see `field`

    def _pull(self) -> None:
        """Show the case's values (no edit is sent back)."""
        system = self.session.units
        values = {}
        for name, key in self.FIELDS.items():
            v = self.session.value(key)  # a tool input: the selected tool's (Session.key_for)
            dim = self._dimension(name)
            values[name] = v if dim in ("choice", "bool", "count") else U.to_display(v, dim, system)
        self._syncing = True
        try:
            self.param.update(**values)
        finally:
            self._syncing = False
        for name in self._boxes:
            self._show(name)

    def _range_text(self, name: str) -> str:
        dim, key = self._dimension(name), self.FIELDS[name]
        bounds = schema_entry(key)[2]
        if not bounds or dim in ("choice", "bool"):
            return ""
        system = self.session.units
        lo, hi = (None if b is None else (b if dim == "count" else U.to_display(float(b), dim, system))
                  for b in bounds)
        u = "" if dim == "count" else U.label(dim, system)
        if lo is not None and hi is not None:
            return f". Allowed: {U.fmt_number(lo)} to {U.fmt_number(hi)} {u}".rstrip() + "."
        if lo is not None:
            return f". Allowed: at least {U.fmt_number(lo)} {u}".rstrip() + "."
        return ""

    def _on_edit(self, *events) -> None:
        if self._syncing:
            return
        system = self.session.units
        changes = {}
        for e in events:
            dim = self._dimension(e.name)
            new = e.new
            if dim not in ("choice", "bool", "count") and new is not None:
                si = U.from_display(float(new), dim, system) if math.isfinite(new) else new
                # Not None (a blank box): NaN or infinity set on the parameter, or a huge display value that
                # overflows in SI (1e308 klbf), is refused by name and the previous value kept.
                if not math.isfinite(si):
                    shown = f"{new:g} {U.label(dim, system)}".strip() if math.isfinite(new) else f"{new!r}"
                    why = "is too large (it overflows in SI units)" if math.isfinite(new) else "is not a finite number"
                    self._last_ok = False
                    self.session.notify("danger", f"Not applied: {self.FIELDS[e.name]}: {shown} {why}. The box "
                                                  f"shows the previous value again.")
                    self._pull()
                    return
                new = si
            changes[self.FIELDS[e.name]] = new
        with batched():  # every view's changes for this edit: one message, at most one walk of the document
            self._last_ok = self.session.update(changes)
        if not self._last_ok:
            alert = self.session.alert
            if len(events) == 1 and self._out_of_range(events[0].name, changes):
                alert += self._range_text(events[0].name)
            self.session.notify("danger", alert + " The box shows the previous value again.")
            self._pull()

    def _out_of_range(self, name: str, changes: dict) -> bool:
        """True if the refused edit of `name` was refused for its own value, outside the schema's bounds."""
        key, refused = self.FIELDS[name], self.session.refused
        # The engine names the selected tool's key as the case has it ('oscillators[1].frequency').
        if refused is None or dotted(refused.key or "") != self.session.key_for(key) or changes.get(key) is None:
            return False
        lo, hi = schema_entry(key)[2] or (None, None)
        value = changes[key]
        return lo is not None and value < lo or hi is not None and value > hi

    # ------------------------------------------------------------------ text boxes
    def _show(self, name: str) -> None:
        value = getattr(self, name)
        dim = self._dimension(name)
        text = "" if value is None else (str(int(value)) if dim == "count" else
                                         U.fmt_number(value, decimals=U.decimals(dim, self.session.units)))
        for box in self._boxes.get(name, []):
            box._detf_shown = text
            box.value = text

    def type_text(self, name: str, text: str) -> bool:
        """What a user typing `text` into the box of `name` does (the box's watcher calls this; tests too).
        Returns True if the case took the value."""
        dim, key = self._dimension(name), self.FIELDS[name]
        system = self.session.units
        label = QUANTITIES[key][0]
        try:
            value, note = parse_quantity(text, dim, system, key)
            if dim == "count" and value is not None:
                if value != int(value):
                    raise InputError(f"{key}: {text.strip()!r} is not a whole number", key=key)
                value = int(value)
            if value is None and key != "numerics.damping":
                raise InputError(f"{key}: a value is needed", key=key)
        except InputError as exc:
            self.session.notify("danger", f"Not applied: {exc}. {label} kept at the previous value.")
            self._show(name)
            return False
        old = getattr(self, name)
        if value == old:
            self._show(name)
            if note:
                self.session.notify("info", f"{label}: {note}.")
            return True
        self._last_ok = False
        setattr(self, name, value)  # -> _on_edit -> Session.update (refusal: message + snap back)
        ok = self._last_ok
        self._show(name)
        if ok and note and self.session.alert_kind != "warning":
            self.session.notify("info", f"{label}: {note}.")
        return ok

    def _text_box(self, name: str, **kw):
        if self._boxes.get(name):
            return self._boxes[name][0]  # one box per input (a test and the layout share it)
        p = self.param[name]
        box = TypedBox(label=QUANTITIES[self.FIELDS[name]][0], description=p.doc, **kw)  # the unit: `field`
        box._detf_shown = None
        self._boxes.setdefault(name, []).append(box)

        def typed(event):
            shown = getattr(box, "_detf_shown", None)
            if event.new == shown:
                return  # our own redraw, not a user edit
            with batched():  # the box, the case's views and the message: one message to the browser
                self.type_text(name, event.new)
                if box.value == event.new and shown != event.new:
                    box.resend()  # the box keeps the typed text: make sure no earlier write-back stays over it
        box.param.watch(typed, "value")
        self._show(name)
        return box

    def widget(self, name: str, **kw):
        """The widget of parameter `name` (a text box for numbers, a select for choices)."""
        p = self.param[name]
        kw.setdefault("css_classes", [f"detf-{name.replace('_', '-')}"])  # a stable hook for browser tests
        if isinstance(p, param.Selector):
            return pn.widgets.Select.from_param(p, **kw)
        if isinstance(p, param.Boolean):
            return pn.widgets.Checkbox.from_param(p, **kw)
        return self._text_box(name, **kw)

    def field(self, name: str, **kw):
        """Parameter `name`'s input as laid out on the page: a number box with its unit beside it, else the
        widget itself. The unit is a text of its own so that a unit switch changes only that text: a new box
        title makes Bokeh re-render the box and lay out the whole page again, once per box (26 boxes took
        ≈ 0.5 s of the browser's time for each SI/field switch)."""
        dim = self._dimension(name)
        if dim in ("choice", "bool", "count") or not (U.label(dim, "si") or U.label(dim, "field")):
            return self.widget(name, **kw)
        box = self.widget(name, sizing_mode="stretch_width")
        unit = self._units.get(name)
        if unit is None:
            unit = self._units[name] = Html(U.label(dim, self.session.units), align="end", width=62,
                                            margin=(0, 10, 14, 0), css_classes=["detf-unit"],
                                            styles={"color": "#455a64", "white-space": "nowrap"})
        kw.setdefault("sizing_mode", "stretch_width")
        return pn.Row(box, unit, margin=0, **kw)
