"""Quantities with units at the edges of the engine, and the one table of the units people read.

A value in a case file, on the command line or in a widget is either a plain number, taken to be in
SI base units, or a string with a unit (``"60 kN"``, ``"6.5 m/h"``, ``"19.5 lb/ft"``, ``"10.4 ppg"``).
`to_si` turns it into a float in SI base units after checking that its dimension is the one the
key needs, so ``"60 kg"`` for a force is refused with a message naming the key.

`UNITS` says, for every dimension a value can have, its SI unit, the unit a driller reads in each unit
system ('si', 'field') and the unit `detf --units field` writes. The command line, the engine's sentences
(`engine.wording`) and the dashboard all read it; `display` gives a unit's label and its factor, every factor
from pint.
"""
from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

import pint

from engine.errors import InputError

SYSTEMS = ("si", "field")

# Dimension -> (SI unit, unit shown in 'si', unit shown in 'field', unit `detf --units field` writes), in
# pint's spelling. The SI unit is what the engine computes in, what a bare number in a case file means and what
# `detf --units si` writes. The dimensions are finer than the case schema's where a driller reads two units
# for one SI unit: a bit diameter (mm, in) is a length like a depth (m, ft), a Young's modulus (GPa, Mpsi) a
# pressure like a yield point (Pa, lbf/100ft²). The command line's data columns stay in SI for the mud, masses
# and areas, and keep lbf/in for a stiffness (the dashboard reads klbf/in, as it reads MN/m in SI), so the
# columns of existing scripts keep their names.
UNITS = {
    #                     SI          shown: si        shown: field      --units field
    "length":            ("m",        "m",             "ft",             "ft"),
    "diameter":          ("m",        "mm",            "in",             "m"),
    "force":             ("N",        "kN",            "klbf",           "klbf"),
    "force_per_length":  ("N/m",      "N/m",           "lbf/ft",         "lbf/ft"),
    "torque":            ("N*m",      "kN*m",          "ft*lbf",         "ft*lbf"),
    "stiffness":         ("N/m",      "MN/m",          "klbf/in",        "lbf/in"),
    "speed":             ("m/s",      "m/h",           "ft/h",           "ft/h"),
    "frequency":         ("Hz",       "Hz",            "Hz",             "Hz"),
    "time":              ("s",        "s",             "s",              "s"),
    "linear_mass":       ("kg/m",     "kg/m",          "lb/ft",          "kg/m"),
    "density":           ("kg/m^3",   "kg/m^3",        "ppg",            "kg/m^3"),
    "viscosity":         ("Pa*s",     "mPa*s",         "cP",             "Pa*s"),
    "pressure":          ("Pa",       "Pa",            "lbf100ft2",      "Pa"),
    "modulus":           ("Pa",       "GPa",           "Mpsi",           "Pa"),
    "pump_pressure":     ("Pa",       "bar",           "psi",            "psi"),  # standpipe, bit, motor
    "flow_rate":         ("m^3/s",    "L/s",           "gpm",            "m^3/s"),
    "damping":           ("N*s/m^2",  "N*s/m^2",       "N*s/m^2",        "N*s/m^2"),
    "mass":              ("kg",       "kg",            "lb",             "kg"),
    "area":              ("m^2",      "m^2",           "in^2",           "m^2"),
    "angle":             ("deg",      "deg",           "deg",            "deg"),  # angles stay in degrees
    "dls":               ("rad/m",    "deg_per_30m",   "deg_per_100ft",  "rad/m"),  # dogleg severity
    "dimensionless":     ("",         "",              "",               ""),
    "count":             ("",         "",              "",               ""),
}
# How a unit is printed for people, where that differs from pint's spelling.
LABELS = {"kg/m^3": "kg/m³", "mPa*s": "mPa·s", "lbf100ft2": "lbf/100ft²", "N*s/m^2": "N·s/m²", "kN*m": "kN·m",
          "ft*lbf": "ft·lbf", "m^2": "m²", "in^2": "in²", "deg": "°", "deg_per_30m": "°/30m",
          "deg_per_100ft": "°/100ft"}


@dataclass(frozen=True)
class DisplayUnit:
    """A unit as people read it: pint's spelling, the printed label ('' for a plain number) and the factor
    from the SI value (shown value = SI value × factor)."""

    unit: str
    label: str
    factor: float


@functools.lru_cache(maxsize=None)
def display(dimension: str, system: str) -> DisplayUnit:
    """The unit a driller reads values of `dimension` in, in unit system 'si' or 'field'."""
    unit = UNITS[dimension][{"si": 1, "field": 2}[system]]
    return DisplayUnit(unit=unit, label=LABELS.get(unit, unit), factor=convert(1.0, dimension, unit))


def written(dimension: str, system: str) -> str:
    """The unit (pint's spelling) `detf --units SYSTEM` writes values of `dimension` in."""
    si, _, _, field = UNITS[dimension]
    return {"si": si, "field": field}[system]


@functools.lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The project's unit registry, with the oilfield units pint lacks."""
    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    # pounds per gallon of mud density (US gallon); pint has lb and gallon but not the name.
    ureg.define("ppg = pound / gallon")
    ureg.define("lbf100ft2 = lbf / (100 * foot ** 2)")
    ureg.define("gpm = gallon / minute")
    ureg.define("klbf = 1000 * lbf")
    ureg.define("ppf = pound / foot")
    # dogleg severity as drillers quote it: degrees per 30 m or per 100 ft of hole.
    ureg.define("deg_per_30m = degree / (30 * meter)")
    ureg.define("deg_per_100ft = degree / (100 * foot)")
    return ureg


# The strict grammar a quantity string must match before pint sees it: a plain decimal number with an
# optional short exponent, then a unit expression made of unit names, "/", "*", "·", spaces and small integer
# powers. pint alone would evaluate "10**10**10 m" (a 10-billion-digit integer, minutes of CPU on the
# server's event loop) and reads "60,5 kN" as 605 kN; both are refused here, in microseconds.
MAX_QUANTITY_CHARS = 64
_NUMBER_TEXT = r"[+-]?(?:\d{1,20}(?:\.\d{0,20})?|\.\d{1,20})(?:[eE][+-]?\d{1,3})?"
_UNIT_NAME = r"(?:[A-Za-z_\u00b5\u03bc\u2126%][A-Za-z0-9_]{0,24}|°)"
_POWER = r"(?:\s*(?:\^|\*\*)\s*-?[1-4]|[²³])?"
_UNIT_EXPR = rf"{_UNIT_NAME}{_POWER}(?:\s*(?:/|\*|·|\s)\s*{_UNIT_NAME}{_POWER}){{0,7}}"
_QUANTITY = re.compile(rf"({_NUMBER_TEXT})?\s*(?:({_UNIT_EXPR})\s*)?")


def check_grammar(text: str, key: str, typed: str | None = None) -> None:
    """Refuse `text` unless it is a number with an optional unit (the strict grammar above).

    Raises InputError naming `key`, quoting at most a short piece of what was `typed` (default `text`).
    """
    from_user = shorten(text if typed is None else typed)
    if len(text) > MAX_QUANTITY_CHARS:
        raise InputError(f"{key}: {from_user!r} is too long for a quantity (at most {MAX_QUANTITY_CHARS} "
                         f"characters)", key=key)
    m = _QUANTITY.fullmatch(text.strip())
    if m is None or not (m.group(1) or m.group(2)):
        hint = ("; use a decimal point, without thousands separators" if "," in text
                else "")
        raise InputError(f"{key}: cannot read {from_user!r} as a quantity: expected a number then a unit, "
                         f"e.g. '60.5 kN'{hint}", key=key)


def _quantity(value: str, key: str):
    if len(value) > MAX_QUANTITY_CHARS:
        check_grammar(value, key)  # refuses before any regex below runs over a long text
    text = value.strip()
    # Drillers write "6°/30m" and "10.4ppg"; pint needs the degree sign spelt out.
    text = text.replace("°", " deg ").replace("ppf", " ppf")
    # Mud yield point is written lbf/100ft² in the field; pint would read "100ft" as a number times feet.
    text = re.sub(r"lbf\s*/\s*100\s*ft\s*(\^?2|²)", "lbf100ft2", text)
    # pint's "bbl" is the 31.5 gal barrel; the oilfield barrel is 42 US gal.
    text = re.sub(r"\bbbl\b", "oil_barrel", text)
    check_grammar(text, key, typed=value)
    ureg = registry()
    try:
        return ureg.Quantity(text)
    except pint.UndefinedUnitError as exc:
        unit = shorten(str(getattr(exc, "unit_names", None) or "").strip("()',") or value)
        raise InputError(f"{key}: cannot read {shorten(value)!r} as a quantity: {unit!r} is not a unit known here "
                         f"(e.g. '60.5 kN', '13.5 klbf', '8500 ft')", key=key) from None
    except Exception:  # pint raises several unrelated types for bad text; none of their names helps a driller
        raise InputError(f"{key}: cannot read {shorten(value)!r} as a quantity: expected a number then a unit, "
                         f"e.g. '60.5 kN'", key=key) from None


_JSON_NAME = {list: "list", dict: "object", type(None): "null"}


def shorten(text: str, limit: int = 40) -> str:
    """User text cut for quoting in a message (a message must not echo kilobytes of input)."""
    return text if len(text) <= limit else text[:limit] + f"… ({len(text)} characters)"


def to_si(value, dimension: str, key: str) -> float:
    """Return `value` as a float in the SI unit of `dimension` (degrees for angles).

    `value` is a number (already SI) or a string with a unit. Raises InputError naming `key`
    when the text is not a quantity, the unit has the wrong dimension, or the number is not finite.
    """
    if isinstance(value, bool):
        raise InputError(f"{key}: expected a number or a quantity with units, got {value!r}", key=key)
    if isinstance(value, (int, float)):
        try:
            number = float(value)
        except OverflowError:  # an integer of hundreds of digits (a JSON case may hold one)
            raise InputError(f"{key}: the number is too large ({len(str(abs(value)))} digits)", key=key) from None
    elif isinstance(value, str):
        q = _quantity(value, key)
        target = UNITS[dimension][0]
        if isinstance(q, (int, float)):
            number = float(q)  # a bare number in a string ("75") is SI, like a plain number
        elif dimension == "dimensionless" and q.dimensionless and not q.unitless and not _is_ratio_unit(q):
            # pint calls angles dimensionless: "0.35 deg" as a friction factor would silently become 0.0061.
            raise InputError(f"{key}: {value!r} is not a plain number (only %, permille or ppm as units)", key=key)
        elif dimension == "dimensionless" and q.dimensionless:
            number = float(q.to("").magnitude)  # "25 %" -> 0.25
        elif q.unitless:
            number = float(q.magnitude)
        elif dimension == "frequency" and any(u in str(q.units) for u in ("radian", "revolution", "turn", "rpm")):
            # pint turns 900 rpm into 94 Hz (rad/s); the oscillator's rate is in pulses per second.
            raise InputError(f"{key}: give the frequency in Hz (pulses per second), not {value!r}", key=key)
        else:
            try:
                number = float(q.to(target).magnitude)
            except pint.DimensionalityError:
                if dimension == "dimensionless":
                    raise InputError(f"{key}: {value!r} is not a plain number", key=key) from None
                raise InputError(
                    f"{key}: {value!r} is not a {dimension.replace('_', ' ')} "
                    f"(expected units like {target})", key=key) from None
    else:
        raise InputError(f"{key}: expected a number or a quantity with units, "
                         f"got a JSON {_JSON_NAME.get(type(value), type(value).__name__)}", key=key)
    if not math.isfinite(number):
        raise InputError(f"{key}: {value!r} is not a finite number", key=key)
    return number


def _is_ratio_unit(q) -> bool:
    """True for the dimensionless units that mean a ratio (%, permille, ppm), not an angle."""
    return all(name in ("percent", "permille", "ppm") for name, _ in q.unit_items())


def convert(value: float, dimension: str, unit: str) -> float:
    """An SI value of `dimension` (a key of UNITS) in `unit` (pint's spelling), for output."""
    si = UNITS[dimension][0]
    if unit == si:
        return float(value)
    return float(registry().Quantity(value, si or "dimensionless").to(unit).magnitude)
