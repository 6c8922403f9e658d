"""A hydraulic oscillator as the rig runs it: the flow rate sets its frequency and its force.

A valve-type oscillator (a pulser valve driven by the mud flow, plus a shock tool) cycles once per fixed
volume of mud and throttles the flow through an orifice of varying area. From one reference point of the
tool's data sheet (flow Q_ref, frequency f_ref, peak-to-peak pressure pulse Δp_ref in mud of density ρ_ref):

    f  = f_ref · Q / Q_ref                          positive-displacement valve: one cycle per fixed volume
    Δp = Δp_ref · (ρ / ρ_ref) · (Q / Q_ref)²        orifice law
    F  = ½ Δp · A_po                                axial force amplitude on the shock tool (A_po: its
                                                    pump-open area; ½ because Δp is peak to peak)
    F_po = Δp_mean · A_po                           mean pump-open force: a static pair across the shock tool

Δp_mean is the tool's mean pressure drop (scaled by the same orifice law from its reference value); when the
data sheet gives none it is assumed to be ½ Δp (the valve cycles from open, ~0, to its pulse), and that is
reported. All values SI: m³/s, Hz, Pa, kg/m³, m², N.

`resolve_tool` merges the case's oscillator keys, an optional catalogue tool (data/tools.json) and the
defaults, in that order of precedence, and says where each value came from (`ToolSettings`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from engine.errors import InputError
from engine.units import to_si

CATALOGUE_PATH = Path(__file__).resolve().parents[2] / "data" / "tools.json"
# The tool's mass and geometry: used when neither the case nor a catalogue tool gives them (the study's tool,
# whose geometry the study does not publish: a typical 6¾" (172 mm) oscillator + shock tool, ~1.2 t over 8 m).
GEOMETRY_DEFAULTS = {"length": 8.0, "shock_tool_length": 4.0, "od": 0.172, "id": 0.076, "linear_mass": 150.0}
GEOMETRY_KEYS = ("length", "shock_tool_length", "od", "id", "linear_mass")
GEOMETRY_DIMS = {"length": "length", "shock_tool_length": "length", "od": "diameter", "id": "diameter",
                 "linear_mass": "linear_mass"}  # how each is written (engine.units' display table)
# Why a tool's geometry is assumed, and what it changes (typical values, not a data sheet's).
GEOMETRY_WHY = ("a typical 6¾\" oscillator (~1.2 t over 8 m), not from a data sheet; the tool's mass and length "
                "move the near-bit DETF peaks: give the tool's own or pick a catalogue tool")


def frequency_at(flow_rate: float, flow_rate_ref: float, frequency_ref: float) -> float:
    """Valve cycle rate at `flow_rate` (Hz): proportional to the flow (one cycle per fixed volume)."""
    return frequency_ref * flow_rate / flow_rate_ref


def pressure_at(flow_rate: float, density: float, flow_rate_ref: float, pressure_ref: float,
                density_ref: float) -> float:
    """A pressure drop (Pa) scaled from its reference point by the orifice law Δp ∝ ρ Q²."""
    return pressure_ref * (density / density_ref) * (flow_rate / flow_rate_ref) ** 2


def force_amplitude_of(pulse: float, pump_open_area: float) -> float:
    """Axial force amplitude (N) of a peak-to-peak pulse `pulse` (Pa) acting on the pump-open area (m²)."""
    return 0.5 * pulse * pump_open_area


@dataclass(frozen=True)
class ToolSettings:
    """What the run uses for the tool and where each figure came from (SI).

    `sources` maps a key (frequency, force_amplitude, pressure_drop, mean_pressure_drop, pump_open_force and
    the geometry keys) to a short text: "case file", "catalogue: <name>", "hydraulics: ..." or
    "default (assumed)". `assumptions` are sentences for the user, `warnings` too (flow outside the range).
    """

    frequency: float
    force_amplitude: float
    pressure_drop: float | None = None        # peak-to-peak pulse at the case's flow, Pa
    mean_pressure_drop: float | None = None   # Pa
    pump_open_force: float = 0.0              # N, applied in the model (0 when off)
    pump_open_force_size: float | None = None  # N, its size even when it is switched off
    flow_rate: float | None = None            # m³/s
    flow_range: tuple | None = None           # (min, max) m³/s of the tool's data sheet; either may be None
    catalogue: str | None = None
    catalogue_name: str | None = None
    sources: dict = field(default_factory=dict)
    assumptions: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    assumed: tuple[str, ...] = ()  # the geometry keys (GEOMETRY_KEYS) given neither in the case nor the catalogue
    geometry_note: str | None = None  # the one of `assumptions` about them (a page words them in its own units)

    def summary(self) -> dict:
        """SI numbers and their sources, for the CLI's JSON and the dashboard."""
        return {"catalogue": self.catalogue, "catalogue_name": self.catalogue_name,
                "flow_rate_m3_per_s": self.flow_rate, "frequency_Hz": self.frequency,
                "force_amplitude_N": self.force_amplitude, "pressure_drop_Pa": self.pressure_drop,
                "mean_pressure_drop_Pa": self.mean_pressure_drop, "pump_open_force_N": self.pump_open_force,
                "pump_open_force_size_N": self.pump_open_force_size,
                "flow_range_m3_per_s": None if self.flow_range is None else list(self.flow_range),
                "sources": dict(self.sources),
                "assumptions": list(self.assumptions), "warnings": list(self.warnings)}


def load_catalogue(path: Path = CATALOGUE_PATH) -> dict[str, dict]:
    """The oscillator catalogue: tool key -> record (values as strings with units, each with its source)."""
    with open(path) as fh:
        doc = json.load(fh)
    return {entry["key"]: entry for entry in doc["tools"]}


def resolve_tool(given: dict, hydraulics: dict | None, catalogue: tuple[str, dict] | None, defaults: dict,
                 flow_rate: float, density: float) -> tuple[dict, ToolSettings]:
    """Merge the oscillator's values and derive frequency and force from the flow where they are not given.

    given: the case's oscillator keys in SI (absent keys missing or None). hydraulics: the case's
    `oscillator.hydraulics` block in SI (or None). catalogue: (key, record in SI: geometry keys,
    shock_tool_stiffness, hydraulics dict, name) or None. defaults: key -> default for the other keys.
    Precedence: case file > catalogue > default. Returns (values for `Oscillator`, ToolSettings).
    Raises InputError when frequency or force is neither given nor derivable.
    """
    cat_key, cat = catalogue if catalogue else (None, {})
    cat_label = f"catalogue: {cat.get('name', cat_key)}" if cat_key else None
    values, sources, assumptions, warnings = {}, {}, [], []
    for key, default in defaults.items():
        if given.get(key) is not None:
            values[key] = given[key]
            if key in GEOMETRY_KEYS:
                sources[key] = "case file"
        elif cat.get(key) is not None:
            values[key], sources[key] = cat[key], cat_label
        else:
            values[key] = default
            if key in GEOMETRY_KEYS:
                sources[key] = "default (assumed)"
    assumed = [k for k in GEOMETRY_KEYS if sources.get(k) == "default (assumed)"]
    geometry_note = None
    if assumed:
        from engine.units import convert, display

        def written(k):  # '8 m', '172 mm', '150 kg/m'
            unit = display(GEOMETRY_DIMS[k], "si")
            return f"{convert(values[k], GEOMETRY_DIMS[k], unit.unit):g} {unit.label}"
        geometry_note = ("; ".join(f"oscillator.{k} not given: assumed {written(k)}" for k in assumed)
                         + " — " + GEOMETRY_WHY)
        assumptions.append(geometry_note)
    hyd = dict(cat.get("hydraulics") or {})
    hyd.update({k: v for k, v in (hydraulics or {}).items() if v is not None})
    hyd_label = "case file" if hydraulics else cat_label
    ready = all(hyd.get(k) is not None for k in ("flow_rate_ref", "frequency_ref", "pressure_drop_ref",
                                                  "density_ref", "pump_open_area"))
    if (hydraulics or cat.get("hydraulics")) and not ready:
        missing = [k for k in ("flow_rate_ref", "frequency_ref", "pressure_drop_ref", "density_ref",
                               "pump_open_area") if hyd.get(k) is None]
        raise InputError(f"oscillator.hydraulics.{missing[0]}: missing required key (the hydraulic tool model "
                         "needs flow_rate_ref, frequency_ref, pressure_drop_ref, density_ref, pump_open_area)")
    pulse = mean_dp = flow_range = None
    pump_open = 0.0
    pump_open_size = None
    if ready:
        q_ref, a_po = hyd["flow_rate_ref"], hyd["pump_open_area"]
        ratio = f"Q/Q_ref = {flow_rate / q_ref:.3g}"
        pulse = pressure_at(flow_rate, density, q_ref, hyd["pressure_drop_ref"], hyd["density_ref"])
        sources["pressure_drop"] = f"hydraulics ({hyd_label}): Δp_ref·(ρ/ρ_ref)·(Q/Q_ref)², {ratio}"
        if hyd.get("mean_pressure_drop") is not None:
            mean_dp = pressure_at(flow_rate, density, q_ref, hyd["mean_pressure_drop"], hyd["density_ref"])
            sources["mean_pressure_drop"] = f"hydraulics ({hyd_label}): mean drop scaled as ρQ²"
        else:
            mean_dp = 0.5 * pulse
            sources["mean_pressure_drop"] = "assumed ½ of the pulse (no mean pressure drop given)"
            assumptions.append("tool mean pressure drop not given: assumed ½ of the peak-to-peak pulse")
        pump_open_size = mean_dp * a_po
        on = hyd.get("pump_open_force")
        on = True if on is None else bool(on)
        pump_open = pump_open_size if on else 0.0
        sources["pump_open_force"] = ("Δp_mean·A_po, a static pair across the shock tool" if on
                                      else "off (oscillator.hydraulics.pump_open_force: false)")
        lo, hi = hyd.get("flow_rate_min"), hyd.get("flow_rate_max")
        flow_range = (lo, hi) if lo is not None or hi is not None else None
        if (lo is not None and flow_rate < lo) or (hi is not None and flow_rate > hi):
            rng = f"{(lo or 0) * 1000:.1f}–{hi * 1000:.1f} L/s" if hi is not None else f"at least {lo * 1000:.1f} L/s"
            warnings.append(f"mud.flow_rate {flow_rate * 1000:g} L/s is outside the tool's flow range {rng}: "
                            "its frequency and pulse there are extrapolated")
    for key, derive, text in (
            ("frequency", lambda: frequency_at(flow_rate, hyd["flow_rate_ref"], hyd["frequency_ref"]),
             "f_ref·Q/Q_ref"),
            ("force_amplitude", lambda: force_amplitude_of(pulse, hyd["pump_open_area"]), "½·Δp·A_po")):
        if given.get(key) is not None:
            values[key], sources[key] = given[key], "case file"
        elif ready:
            values[key], sources[key] = derive(), f"hydraulics ({hyd_label}): {text} at mud.flow_rate"
        else:
            raise InputError(f"oscillator.{key}: missing required key (give it, or an oscillator.hydraulics block "
                             "or an oscillator.catalogue tool to derive it from the flow rate)")
    if given.get("shock_tool_stiffness") is None and cat.get("shock_tool_stiffness") is not None:
        values["shock_tool_stiffness"], sources["shock_tool_stiffness"] = cat["shock_tool_stiffness"], cat_label
    elif given.get("shock_tool_stiffness") is not None:
        values["shock_tool_stiffness"], sources["shock_tool_stiffness"] = given["shock_tool_stiffness"], "case file"
    else:
        raise InputError("oscillator.shock_tool_stiffness: missing required key")
    settings = ToolSettings(frequency=values["frequency"], force_amplitude=values["force_amplitude"],
                            pressure_drop=pulse, mean_pressure_drop=mean_dp, pump_open_force=pump_open,
                            pump_open_force_size=pump_open_size, flow_rate=flow_rate, flow_range=flow_range,
                            catalogue=cat_key,
                            catalogue_name=cat.get("name"), sources=sources, assumptions=tuple(assumptions),
                            warnings=tuple(warnings), assumed=tuple(assumed), geometry_note=geometry_note)
    return values, settings


# Catalogue record keys -> dimension (the record's values are strings with units, as in the case file).
RECORD_DIMENSIONS = {"od": "length", "id": "length", "length": "length", "shock_tool_length": "length",
                     "mass": "mass", "shock_tool_stiffness": "stiffness", "hole_min": "length", "hole_max": "length"}
HYDRAULICS_DIMENSIONS = {"flow_rate_ref": "flow_rate", "frequency_ref": "frequency", "pressure_drop_ref": "pressure",
                         "density_ref": "density", "pump_open_area": "area", "flow_rate_min": "flow_rate",
                         "flow_rate_max": "flow_rate", "mean_pressure_drop": "pressure"}


def record_si(key: str, rec: dict) -> dict:
    """A catalogue record in SI: geometry keys as the oscillator's (linear_mass = mass / length), the
    shock-tool stiffness, `hydraulics` (SI dict), `name`, `size`."""
    out = {"name": rec.get("name", key), "size": rec.get("size", "")}
    for k, dim in RECORD_DIMENSIONS.items():
        if rec.get(k) is not None:
            out[k] = to_si(rec[k], dim, f"data/tools.json {key}.{k}")
    out["linear_mass"] = out.pop("mass") / out["length"]
    out["hydraulics"] = {k: to_si(rec["hydraulics"][k], dim, f"data/tools.json {key}.hydraulics.{k}")
                         for k, dim in HYDRAULICS_DIMENSIONS.items() if rec.get("hydraulics", {}).get(k) is not None}
    return out


def tools_for_hole(hole_diameter: float, catalogue: dict | None = None) -> list[str]:
    """Catalogue keys of the tools that fit a hole of `hole_diameter` (m): OD below the hole and the hole
    within the tool's listed hole-size range (when it has one)."""
    catalogue = load_catalogue() if catalogue is None else catalogue
    keys = []
    for key, rec in catalogue.items():
        r = record_si(key, rec)
        lo, hi = r.get("hole_min"), r.get("hole_max")
        if r["od"] < hole_diameter and (lo is None or hole_diameter >= lo - 1e-6) and \
                (hi is None or hole_diameter <= hi + 1e-6):
            keys.append(key)
    return keys
