"""Lists of values as people type them: a sweep's `--values`, the broomstick's friction factors, the
dashboard's friction list.

A list is 'START:STOP:STEP' (inclusive of STOP) or 'v1,v2,...'; each value a bare number (SI) or a quantity
with units (`engine.units.to_si`). Its length is bounded before it is built: a range of 1e300 steps is
refused, not allocated.
"""
from __future__ import annotations

import math

from engine.errors import InputError
from engine.limits import MAX_STUDY_RUNS
from engine.units import to_si

MAX_VALUES = MAX_STUDY_RUNS  # values of one list (a sweep's runs are limited too)


def number_or_text(text: str):
    """A typed value as the case takes it: a float if it reads as one, True/False for 'true'/'false', else
    the text (a quantity with units, a choice)."""
    try:
        return float(text)
    except ValueError:
        if text.lower() in ("true", "false"):
            return text.lower() == "true"
        return text


def parse_values(text: str, dimension: str, key: str) -> list[float]:
    """'START:STOP:STEP' (inclusive of STOP) or 'v1,v2,...' -> SI values of `dimension` (a key of
    `engine.units.UNITS`, or 'text' / 'bool'); `key` names the swept input in messages."""
    if ":" in text:
        dimension = "dimensionless" if dimension == "count" else dimension
        parts = text.split(":")
        if len(parts) != 3:
            raise InputError(f"--values {text[:60]!r}: expected START:STOP:STEP or v1,v2,...", key="--values")
        start, stop, step = (to_si(number_or_text(p), dimension, f"--values {key}") for p in parts)
        if step <= 0 or stop < start:
            raise InputError(f"--values {text[:60]!r}: need STEP > 0 and STOP >= START", key="--values")
        n = (stop - start) / step + 1e-9
        if n >= MAX_VALUES:  # checked as a float: a range of 1e300 steps must not build its list
            raise InputError(f"--values {text[:60]!r}: {n:.3g} values is too many (at most {MAX_VALUES})",
                             key="--values")
        n = int(math.floor(n)) + 1
        return [start + i * step for i in range(n)]
    dimension = "dimensionless" if dimension in ("count", "text", "bool") else dimension
    items = [p.strip() for p in text.split(",") if p.strip()]
    if len(items) > MAX_VALUES:
        raise InputError(f"--values: {len(items)} values is too many (at most {MAX_VALUES})", key="--values")
    if not items:
        raise InputError(f"--values {text[:60]!r}: no values", key="--values")
    return [to_si(number_or_text(p), dimension, f"--values {key}") for p in items]


def grid_axis(values, dimension: str, flag: str) -> list[float]:
    """The values of one axis of a grid (a map's --x or --y, an uncertainty study's placements) as SI numbers
    in ascending order: cells are laid out, and neighbours found, by value, whatever order they were typed
    in. A value given twice is refused by name (it would be two cells in one place)."""
    dimension = "dimensionless" if dimension in ("count", "text", "bool") else dimension
    si = [to_si(v, dimension, flag) for v in values]
    seen = set()
    for v in si:
        if v in seen:
            raise InputError(f"{flag}: the value {v:g} (SI) is given twice; give each value once", key=flag)
        seen.add(v)
    return sorted(si)
