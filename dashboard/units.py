"""Display units of the dashboard: what a driller reads in each unit system, and the conversions.

Internal state is SI (the engine's); the widgets show values in the display unit of the chosen system
("si" or "field"). Display dimensions are finer than the engine's: a bit diameter is a "diameter" (mm / in)
while a depth is a "length" (m / ft), and a Young's modulus is a "modulus" (GPa / Mpsi) while a yield point
is a "pressure" (Pa / lbf/100ft²). Every unit here is linear (no offsets), so a conversion is one factor,
found once through the engine's pint registry (`engine.units.convert`).
"""
from __future__ import annotations

import functools
import math

from engine.units import convert

SYSTEMS = ("si", "field")
SYSTEM_LABELS = {"SI (m, kN)": "si", "Field (ft, klbf)": "field"}

# display dimension -> (engine dimension, {system: pint unit}); pint units must be linear.
DISPLAY = {
    "length": ("length", {"si": "m", "field": "ft"}),
    "diameter": ("length", {"si": "mm", "field": "in"}),
    "force": ("force", {"si": "kN", "field": "klbf"}),
    "force_per_length": ("force_per_length", {"si": "N/m", "field": "lbf/ft"}),
    "torque": (None, {"si": "kN*m", "field": "klbf*ft"}),
    "linear_mass": ("linear_mass", {"si": "kg/m", "field": "lb/ft"}),
    "density": ("density", {"si": "kg/m^3", "field": "ppg"}),
    "viscosity": ("viscosity", {"si": "mPa*s", "field": "cP"}),
    "pressure": ("pressure", {"si": "Pa", "field": "lbf100ft2"}),
    "modulus": ("pressure", {"si": "GPa", "field": "Mpsi"}),
    "flow_rate": ("flow_rate", {"si": "L/s", "field": "gpm"}),
    "speed": ("speed", {"si": "m/h", "field": "ft/h"}),
    "stiffness": ("stiffness", {"si": "MN/m", "field": "klbf/in"}),
    "frequency": ("frequency", {"si": "Hz", "field": "Hz"}),
    "time": ("time", {"si": "s", "field": "s"}),
    "damping": ("damping", {"si": "N*s/m^2", "field": "N*s/m^2"}),
    "dimensionless": ("dimensionless", {"si": "", "field": ""}),
    "count": ("dimensionless", {"si": "", "field": ""}),
    "dls": (None, {"si": "°/30m", "field": "°/100ft"}),
    "angle": (None, {"si": "°", "field": "°"}),
}
# How units are printed (pint spelling -> what a driller writes).
PRETTY = {"kg/m^3": "kg/m³", "mPa*s": "mPa·s", "lbf100ft2": "lbf/100ft²", "N*s/m^2": "N·s/m²",
          "kN*m": "kN·m", "klbf*ft": "klbf·ft"}
# Factors pint cannot give directly: DLS in rad/m, angles already in degrees.
_SPECIAL = {("dls", "si"): math.degrees(1.0) * 30.0, ("dls", "field"): math.degrees(1.0) * 30.48,
            ("angle", "si"): 1.0, ("angle", "field"): 1.0, ("torque", "si"): 1e-3,
            ("torque", "field"): 1e-3 / (0.45359237 * 9.80665 * 0.3048)}


def unit(dimension: str, system: str) -> str:
    """The pint spelling of the display unit of `dimension` in `system`."""
    return DISPLAY[dimension][1][system]


def label(dimension: str, system: str) -> str:
    """The display unit as shown to the user ('' for dimensionless)."""
    u = unit(dimension, system)
    return PRETTY.get(u, u)


@functools.lru_cache(maxsize=None)
def factor(dimension: str, system: str) -> float:
    """Display value = SI value × factor."""
    if (dimension, system) in _SPECIAL:
        return _SPECIAL[(dimension, system)]
    engine_dim, units = DISPLAY[dimension]
    if engine_dim == "dimensionless":
        return 1.0
    return convert(1.0, engine_dim, units[system])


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
