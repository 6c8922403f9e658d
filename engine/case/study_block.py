"""The case's optional `study` block: the sweep set-up a case was studied with, so that opening the case brings
back the same plots. It changes no run (the engine never reads it, except `detf_basis`); values SI or with
units.
"""
from __future__ import annotations

import math

from engine.case.schema import SCHEMA, check_value, dimension_of
from engine.errors import InputError
from engine.units import to_si

STUDY_KEYS = ("detf_basis", "placement_start", "placement_stop", "placement_step", "sweep_param", "sweep_values",
              "series_param", "series_values", "placement_series_param", "placement_series_values")


def _study_values(raw, key: str, param_key: str) -> list[float]:
    if not isinstance(raw, list) or not raw:
        raise InputError(f"study.{key}: expected a non-empty list of values", key=f"study.{key}")
    dim = dimension_of(param_key)
    dim = "dimensionless" if dim == "count" else dim
    return [float(to_si(v, dim, f"study.{key}[{i}]")) for i, v in enumerate(raw)]


def _study_param(raw, key: str) -> str:
    if not isinstance(raw, str):
        raise InputError(f"study.{key}: expected a dotted case key, e.g. oscillator.frequency", key=f"study.{key}")
    try:
        dim = dimension_of(raw)
    except (KeyError, IndexError):
        dim = None
    if dim is None or dim.startswith("choice") or dim in ("bool", "text"):
        raise InputError(f"study.{key}: {raw!r} is not a numeric key of the case", key=f"study.{key}")
    return raw


def parse_study(raw) -> dict:
    """Validate the `study` block; returns it normalised (SI numbers). Raises InputError naming the key."""
    if not isinstance(raw, dict):
        raise InputError(f"study: expected an object with {', '.join(STUDY_KEYS)}", key="study")
    unknown = sorted(set(raw) - set(STUDY_KEYS))
    if unknown:
        raise InputError(f"study.{unknown[0]}: unknown key (allowed: {', '.join(STUDY_KEYS)})",
                         key=f"study.{unknown[0]}")
    out = {}
    if "detf_basis" in raw:
        out["detf_basis"] = check_value(raw["detf_basis"], SCHEMA["study"]["detf_basis"][0], "study.detf_basis",
                                        None)
    for key in ("placement_start", "placement_stop", "placement_step"):
        if key in raw:
            out[key] = check_value(raw[key], "length", f"study.{key}", (0.0, 20000.0))
    if "placement_step" in out and not out["placement_step"] > 0:
        raise InputError("study.placement_step: must be above zero", key="study.placement_step")
    if out.get("placement_stop", math.inf) < out.get("placement_start", 0.0):
        raise InputError("study.placement_stop: must not be below study.placement_start", key="study.placement_stop")
    for param_key, values_key in (("sweep_param", "sweep_values"), ("series_param", "series_values"),
                                  ("placement_series_param", "placement_series_values")):
        if (param_key in raw) != (values_key in raw):
            missing = values_key if param_key in raw else param_key
            raise InputError(f"study.{missing}: {param_key} and {values_key} go together", key=f"study.{missing}")
        if param_key in raw:
            out[param_key] = _study_param(raw[param_key], param_key)
            out[values_key] = _study_values(raw[values_key], values_key, out[param_key])
    return out
