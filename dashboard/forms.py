"""A form of case inputs in display units: the base of the oscillator, operation and trajectory views.

A subclass declares one `param` parameter per case key with `quantity(key)` and lists them in FIELDS
(parameter name -> case key). The form keeps its parameters in the display units of the session's unit
system (labels and bounds follow a unit switch); an edit is converted to SI and applied through
`Session.update`, and a refused edit snaps the widget back to the case's value.
"""
from __future__ import annotations

import math

import panel as pn
import param

from dashboard import units as U
from dashboard.state import QUANTITIES, Session, schema_entry, value_of


def quantity(key: str, **extra) -> param.Parameter:
    """A parameter for case key `key`: label, doc and (SI-system) bounds from QUANTITIES and the schema."""
    text, dim, doc = QUANTITIES[key]
    sdim, _, bounds = schema_entry(key)
    if dim == "choice":
        options = sdim.split(":", 1)[1].split(",")
        return param.Selector(default=options[0], objects=options, label=text, doc=doc, **extra)
    if dim == "bool":
        return param.Boolean(default=False, label=text, doc=doc, **extra)
    if dim == "count":
        return param.Integer(default=None, allow_None=True, bounds=bounds, label=text, doc=doc, **extra)
    return param.Number(default=None, allow_None=True, bounds=_display_bounds(bounds, dim, "si"),
                        label=U.with_unit(text, dim, "si"), doc=doc, **extra)


def _display_bounds(bounds, dim, system):
    if not bounds:
        return None
    return tuple(None if b is None else U.to_display(float(b), dim, system) for b in bounds)


class QuantityForm(pn.viewable.Viewer):
    """Base: parameters mirror case keys in display units. Subclasses set FIELDS and __panel__."""

    FIELDS: dict[str, str] = {}

    def __init__(self, session: Session, **params):
        super().__init__(**params)
        self.session = session
        self._syncing = False
        self._relabel()
        self._pull()
        session.param.watch(lambda *e: self._pull(), "case")
        session.param.watch(lambda *e: (self._relabel(), self._pull()), "units")
        if self.FIELDS:
            self.param.watch(self._on_edit, list(self.FIELDS))

    def _dimension(self, name: str) -> str:
        return QUANTITIES[self.FIELDS[name]][1]

    def _relabel(self) -> None:
        """Labels and bounds in the current unit system (bounds cleared first: the value changes next)."""
        system = self.session.units
        for name, key in self.FIELDS.items():
            dim = self._dimension(name)
            if dim in ("choice", "bool", "count"):
                continue
            p = self.param[name]
            p.bounds = None
            p.label = U.with_unit(QUANTITIES[key][0], dim, system)

    def _rebound(self) -> None:
        system = self.session.units
        for name, key in self.FIELDS.items():
            dim = self._dimension(name)
            if dim not in ("choice", "bool", "count"):
                self.param[name].bounds = _display_bounds(schema_entry(key)[2], dim, system)

    def _pull(self) -> None:
        """Show the case's values (no edit is sent back)."""
        system, case = self.session.units, self.session.case
        values = {}
        for name, key in self.FIELDS.items():
            v = value_of(case, key)
            dim = self._dimension(name)
            values[name] = v if dim in ("choice", "bool", "count") else U.to_display(v, dim, system)
        self._syncing = True
        try:
            self.param.update(**values)
            self._rebound()
        finally:
            self._syncing = False

    def _on_edit(self, *events) -> None:
        if self._syncing:
            return
        system = self.session.units
        changes = {}
        for e in events:
            dim = self._dimension(e.name)
            new = e.new
            if dim not in ("choice", "bool", "count") and new is not None:
                if not math.isfinite(new):
                    new = None
                else:
                    new = U.from_display(float(new), dim, system)
            changes[self.FIELDS[e.name]] = new
        if not self.session.update(changes):
            self._pull()

    def widget(self, name: str, **kw):
        """The widget of parameter `name` (FloatInput for numbers, radio buttons for choices)."""
        p = self.param[name]
        kw.setdefault("css_classes", [f"detf-{name.replace('_', '-')}"])  # a stable hook for browser tests
        if isinstance(p, param.Selector):
            return pn.widgets.Select.from_param(p, **kw)
        if isinstance(p, param.Boolean):
            return pn.widgets.Checkbox.from_param(p, **kw)
        if isinstance(p, param.Integer):
            return pn.widgets.IntInput.from_param(p, **kw)
        return pn.widgets.FloatInput.from_param(p, **kw)
