"""Display units of the dashboard: values in the session's unit system, and numbers as a box shows them.

Internal state is SI (the engine's); the widgets show values in the unit a driller reads in the chosen system
("si" or "field"), from the engine's one table (`engine.units.UNITS`, shared with the command line and the
engine's sentences). Every unit there is linear (no offsets), so a conversion is one factor, found once
through pint (`engine.units.display`).
"""
from __future__ import annotations

import math

from engine.units import display


def unit(dimension: str, system: str) -> str:
    """The pint spelling of the display unit of `dimension` (a key of UNITS) in `system`."""
    return display(dimension, system).unit


def label(dimension: str, system: str) -> str:
    """The display unit as shown to the user ('' for dimensionless)."""
    return display(dimension, system).label


def factor(dimension: str, system: str) -> float:
    """Display value = SI value × factor."""
    return display(dimension, system).factor


def to_display(value_si, dimension: str, system: str):
    """SI value (number or array; None passes through) -> display value.

    Scalars are rounded to 12 significant digits so that 30 L/s shows as 30, not 30.000000000000004.
    """
    if value_si is None:
        return None
    value = value_si * factor(dimension, system)
    return float(f"{value:.12g}") if isinstance(value, float) else value


def from_display(value, dimension: str, system: str):
    """Display value -> SI (None passes through)."""
    return None if value is None else value / factor(dimension, system)


def with_unit(text: str, dimension: str, system: str) -> str:
    """'Casing shoe' -> 'Casing shoe (m)'."""
    u = label(dimension, system)
    return f"{text} ({u})" if u else text


def fmt_number(v, digits: int = 5) -> str:
    """A number for an input box: exact if it has at most 6 significant digits (what a user typed), else
    rounded to `digits` significant digits (659.448818898 -> 659.45); '' for None."""
    if v is None:
        return ""
    v = float(v)
    if not math.isfinite(v):
        return ""
    short = f"{v:.6g}"
    if float(short) == v or abs(float(short) - v) <= 1e-9 * abs(v):
        text = short
    elif abs(v) >= 10 ** digits:
        text = f"{v:.0f}"
    else:
        text = f"{v:.{digits}g}"
    if "e" in text:  # 1e+06 -> 1000000, 1e-05 stays
        mant, exp = text.split("e")
        if int(exp) >= 0:
            text = f"{v:.0f}"
    return text
