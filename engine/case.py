"""The case file: one JSON document that fully describes a job, and its conversion to SI values.

Quantities are plain numbers in SI base units or strings with units ("60 kN", "6.5 m/h", "19.5 lb/ft").
Unknown keys, missing required keys, wrong units and out-of-range values raise InputError naming the key.
Defaults exist only for numerics and the tool's own geometry; each default that touches the physics is
reported in `Case.notes`, so nothing changes the answer silently.

`Case.document` is the normalised document (SI numbers, survey stations inline): what is saved, hashed for
caching, and edited by `with_value` (the CLI's --set and the sweeps).
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from engine import limits
from engine.errors import InputError
from engine.well.hydraulics import GEOMETRY_DEFAULTS, ToolSettings, load_catalogue, record_si, resolve_tool
from engine.well.string import STEEL_E, STEEL_RHO, Component, Oscillator, insert_oscillator, lay_out
from engine.well.trajectory import Survey
from engine.units import to_si

# Section -> key -> (dimension, default or REQUIRED, (low, high) bounds in SI, inclusive; None = open).
REQUIRED = object()
MAX_TEXT_CHARS = 200  # a name (case, component); longer text is refused, not cut
FIXED_TRANSIENT = 10.0  # s discarded by a fixed-length run when numerics.transient is not given
SCHEMA = {
    "hole": {
        "bit_diameter": ("length", REQUIRED, (0.05, 1.0)),
        "casing_shoe": ("length", REQUIRED, (0.0, None)),
        "friction_cased": ("dimensionless", REQUIRED, (0.0, 1.0)),
        "friction_open": ("dimensionless", REQUIRED, (0.0, 1.0)),
        "static_friction_ratio": ("dimensionless", 1.0, (1.0, 5.0)),
    },
    "mud": {
        "density": ("density", REQUIRED, (700.0, 2600.0)),
        "plastic_viscosity": ("viscosity", REQUIRED, (0.0, 0.5)),
        "yield_point": ("pressure", REQUIRED, (0.0, 100.0)),
        "flow_rate": ("flow_rate", REQUIRED, (0.0, 0.2)),
    },
    "oscillator": {
        "distance_from_bit": ("length", REQUIRED, (0.0, None)),
        # frequency, force_amplitude and shock_tool_stiffness: given, or from `hydraulics` / `catalogue`;
        # the geometry: given, or from the catalogue tool, or the defaults in engine.well.hydraulics (reported).
        "force_amplitude": ("force", None, (0.0, 1e6)),
        "frequency": ("frequency", None, (0.1, 200.0)),
        "shock_tool_stiffness": ("stiffness", None, (1e3, 1e11)),
        "force_model": ("choice:pulser,pump_open", "pulser", None),
        "length": ("length", None, (0.5, 30.0)),
        "shock_tool_length": ("length", None, (0.1, 30.0)),
        "od": ("length", None, (0.05, 0.5)),
        "id": ("length", None, (0.0, 0.5)),
        "linear_mass": ("linear_mass", None, (1.0, 2000.0)),
        "youngs_modulus": ("pressure", STEEL_E, (1e9, 1e12)),
        "catalogue": ("text", None, None),
        "hydraulics": ("section", None, None),
    },
    "drilling": {
        "wob": ("force", REQUIRED, (0.0, 2e6)),
        "rop_ref": ("speed", REQUIRED, (1e-7, 0.1)),
        "wob_ref": ("force", REQUIRED, (1.0, 2e6)),
        "wob_threshold": ("force", REQUIRED, (0.0, 2e6)),
    },
    "numerics": {
        # element_length None: from accuracy (engine.transient.model.default_element_length). duration given: a fixed
        # run length (transient default FIXED_TRANSIENT); None: accuracy-controlled (engine.transient.runner), the run
        # stops when its mean WOB's standard error is below tolerance / √2 (so the DETF's is below tolerance),
        # between min_duration and max_duration, after a detected transient (transient given: at least that).
        "element_length": ("length", None, (0.05, 100.0)),
        "duration": ("time", None, (0.01, 3600.0)),
        "transient": ("time", None, (0.0, 3600.0)),
        "tolerance": ("force", 70.0, (1.0, 1e6)),
        "min_duration": ("time", 10.0, (0.1, 3600.0)),
        "max_duration": ("time", 120.0, (0.1, 3600.0)),
        "sample_interval": ("time", 0.005, (1e-5, 1.0)),
        "time_step_safety": ("dimensionless", 0.9, (0.05, 0.99)),
        "blocks": ("count", 10, (2, 1000)),
        "bit_model": ("choice:rock,fixed", "rock", None),
        "contact_update": ("bool", False, None),
        "damping": ("damping", None, (0.0, 1e6)),
    },
}
# oscillator.hydraulics: the tool's data-sheet reference point (engine/well/hydraulics.py gives the relations).
SCHEMA_HYDRAULICS = {
    "flow_rate_ref": ("flow_rate", None, (1e-4, 0.2)),
    "frequency_ref": ("frequency", None, (0.1, 200.0)),
    "pressure_drop_ref": ("pressure", None, (0.0, 1e8)),  # peak-to-peak pulse at the reference flow
    "density_ref": ("density", None, (700.0, 2600.0)),
    "pump_open_area": ("area", None, (0.0, 0.2)),
    "flow_rate_min": ("flow_rate", None, (0.0, 0.2)),
    "flow_rate_max": ("flow_rate", None, (0.0, 0.2)),
    "mean_pressure_drop": ("pressure", None, (0.0, 1e8)),  # at the reference flow and density
    "pump_open_force": ("bool", None, None),  # the mean pump-open force in the model (default on)
}
COMPONENT_KEYS = {
    "name": ("text", REQUIRED, None),
    "kind": ("text", "pipe", None),
    "od": ("length", REQUIRED, (0.01, 1.0)),
    "id": ("length", REQUIRED, (0.0, 1.0)),
    "length": ("length", None, (0.01, 20000.0)),
    "joints": ("count", None, (1, 5000)),
    "joint_length": ("length", None, (0.5, 20.0)),
    "to_surface": ("bool", False, None),
    "linear_mass": ("linear_mass", REQUIRED, (0.5, 2000.0)),
    "youngs_modulus": ("pressure", STEEL_E, (1e9, 1e12)),
    "density": ("density", STEEL_RHO, (1000.0, 20000.0)),
}
# Issue 9 (buckling): the tool joint's OD sets the radial clearance when given; the helical-contact option.
COMPONENT_KEYS["tool_joint_od"] = ("length", None, (0.01, 1.0))
SCHEMA["numerics"]["helical_contact"] = ("bool", False, None)  # off: see README "Torque & drag checks"
# study: how results are formed, not what is run (not part of the baseline key). Only detf_basis is settable
# with --set; the sweep set-up keys are read by `parse_study`.
SCHEMA["study"] = {"detf_basis": ("choice:static_wob,hookload", "static_wob", None)}
TOP_KEYS = {"name", "description", "survey", "bit_depth", "hole", "mud", "string", "oscillator", "drilling",
            "numerics", "study"}
# Defaults that change the physics, and so are reported when used.
# (The tool's geometry defaults are reported by engine.well.hydraulics.resolve_tool, every time they are used.)
REPORTED_DEFAULTS: set = set()


@dataclass(frozen=True)
class Hole:
    bit_diameter: float  # m
    casing_shoe: float  # m MD
    friction_cased: float
    friction_open: float
    static_friction_ratio: float = 1.0  # μ_s / μ_k


@dataclass(frozen=True)
class Mud:
    density: float  # kg/m³
    plastic_viscosity: float  # Pa·s
    yield_point: float  # Pa
    flow_rate: float  # m³/s


@dataclass(frozen=True)
class Drilling:
    """Target WOB and the rock law ROP = C (WOB − WOB_th), C fixed by (wob_ref, rop_ref). N and m/s."""

    wob: float
    rop_ref: float
    wob_ref: float
    wob_threshold: float

    @property
    def c_rop(self) -> float:
        """m/s per N of WOB above the threshold."""
        return self.rop_ref / (self.wob_ref - self.wob_threshold)


@dataclass(frozen=True)
class Numerics:
    element_length: float | None  # m (None: from accuracy, engine.transient.model.default_element_length)
    duration: float | None  # s (None: accuracy-controlled between min_duration and max_duration)
    transient: float | None  # s (None: FIXED_TRANSIENT in fixed runs, detected in accuracy-controlled ones)
    sample_interval: float  # s
    time_step_safety: float
    blocks: int
    bit_model: str
    contact_update: bool
    damping: float | None  # N·s/m² (None: from the mud)
    helical_contact: bool = False  # Mitchell's contact where helically buckled (engine.td.buckling)
    tolerance: float = 70.0  # N, target standard error of a DETF (accuracy-controlled runs)
    min_duration: float = 10.0  # s
    max_duration: float = 120.0  # s

    @property
    def fixed(self) -> bool:
        """True when the run length is given (numerics.duration): today's fixed-length runs."""
        return self.duration is not None

    @property
    def longest(self) -> float:
        """The longest a run may take (s): the fixed duration, else max_duration (for cost limits)."""
        return self.duration if self.duration is not None else self.max_duration


@dataclass(frozen=True, eq=False)
class Case:
    """A validated job. All values SI. `document` is the normalised JSON document it came from."""

    name: str
    survey: Survey
    bit_depth: float
    hole: Hole
    mud: Mud
    string: tuple[Component, ...]
    oscillator: Oscillator | None  # None: no `oscillator` block (valid for T&D and baseline-only runs)
    drilling: Drilling
    numerics: Numerics
    document: dict
    notes: tuple[str, ...] = ()
    study: dict | None = None  # the optional `study` block (sweep set-up), SI; does not change any run

    def require_oscillator(self, what: str) -> Oscillator:
        """The oscillator, or an InputError saying `what` needs one (a case may leave the block out)."""
        if self.oscillator is None:
            raise InputError(f"oscillator: missing section: {what} needs the tool (a case without an "
                             "`oscillator` block runs only `detf td` and a baseline `simulate`)")
        return self.oscillator
    tool: ToolSettings | None = None  # what the tool runs with and where each figure came from

    @property
    def detf_basis(self) -> str:
        """'static_wob' (each run holds the hookload for the target WOB) or 'hookload' (the tool run keeps the
        baseline's hookload)."""
        return (self.study or {}).get("detf_basis", "static_wob")

    @property
    def key(self) -> str:
        """Content hash of the document: equal cases have equal keys (used for caching)."""
        return hashlib.sha256(canonical_json(self.document).encode()).hexdigest()[:20]

    def with_value(self, dotted_key: str, value) -> "Case":
        """A new case with one value changed (dotted key, e.g. 'oscillator.frequency'; value SI or with units)."""
        return self.with_values({dotted_key: value})

    def with_values(self, changes: dict) -> "Case":
        """A new case with several values changed at once (dotted key -> value).

        The survey reader's notes (where the stations came from) carry over: the document holds the stations.
        """
        doc = self.document
        for k, v in changes.items():
            doc = set_in_document(doc, k, v)
        new = parse_case(doc)
        if not self.survey.notes:
            return new
        survey = replace(new.survey, notes=self.survey.notes)
        return replace(new, survey=survey, notes=tuple(self.survey.notes) + new.notes)

    def without(self, section: str) -> dict:
        doc = copy.deepcopy(self.document)
        doc.pop(section, None)
        return doc


def canonical_json(doc) -> str:
    return json.dumps(doc, sort_keys=True, separators=(",", ":"))


def _shown(raw) -> str:
    """repr of a user's value for a message, cut (a message must not echo kilobytes of input)."""
    text = repr(raw) if not isinstance(raw, (list, dict)) else type(raw).__name__
    return text if len(text) <= 60 else text[:60] + f"… ({len(text)} characters)"


def _value(raw, dimension, key, bounds):
    if dimension == "text":
        if not isinstance(raw, str) or not raw.strip():
            raise InputError(f"{key}: expected a non-empty text")
        if len(raw) > MAX_TEXT_CHARS:
            raise InputError(f"{key}: {len(raw):,} characters; at most {MAX_TEXT_CHARS}")
        return raw
    if dimension == "bool":
        if isinstance(raw, str) and raw.lower() in ("true", "false"):
            return raw.lower() == "true"
        if not isinstance(raw, bool):
            raise InputError(f"{key}: expected true or false, got {_shown(raw)}")
        return raw
    if dimension == "section":
        if not isinstance(raw, dict):
            raise InputError(f"{key}: expected an object")
        return raw
    if dimension.startswith("choice:"):
        options = dimension.split(":", 1)[1].split(",")
        if raw not in options:
            raise InputError(f"{key}: {_shown(raw)} is not one of {', '.join(options)}")
        return raw
    if dimension == "count":
        number = to_si(raw, "dimensionless", key)
        if number != int(number):
            raise InputError(f"{key}: expected a whole number, got {_shown(raw)}")
        number = int(number)
    else:
        number = to_si(raw, dimension, key)
    lo, hi = bounds if bounds else (None, None)
    if lo is not None and number < lo:
        raise InputError(f"{key}: {_shown(raw)} is below the allowed minimum {lo:g} (SI)")
    if hi is not None and number > hi:
        raise InputError(f"{key}: {_shown(raw)} is above the allowed maximum {hi:g} (SI)")
    return number


def _section(doc, name, schema, notes, prefix=None):
    prefix = prefix or name
    raw = doc.get(name) if isinstance(doc, dict) else None
    if not isinstance(raw, dict):
        raise InputError(f"{prefix}: missing section (expected an object with {', '.join(schema)})")
    unknown = sorted(set(raw) - set(schema))
    if unknown:
        raise InputError(f"{prefix}.{unknown[0][:60]}: unknown key (allowed: {', '.join(schema)})")
    out = {}
    for key, (dimension, default, bounds) in schema.items():
        if key in raw and raw[key] is not None:
            out[key] = _value(raw[key], dimension, f"{prefix}.{key}", bounds)
        elif default is REQUIRED:
            raise InputError(f"{prefix}.{key}: missing required key")
        else:
            out[key] = default
            if (name, key) in REPORTED_DEFAULTS:
                notes.append(f"{prefix}.{key} not given: using the default"
                             + (f" {default:g} (SI)" if isinstance(default, float) else " (derived from the mud)"))
    return out


def _component(raw, i, notes):
    label = f"string[{i}]"
    if not isinstance(raw, dict):
        raise InputError(f"{label}: expected an object")
    unknown = sorted(set(raw) - set(COMPONENT_KEYS))
    if unknown:
        raise InputError(f"{label}.{unknown[0][:60]}: unknown key (allowed: {', '.join(COMPONENT_KEYS)})")
    vals = _section({"c": raw}, "c", COMPONENT_KEYS, notes, prefix=label)
    has_length = vals["length"] is not None
    has_joints = vals["joints"] is not None or vals["joint_length"] is not None
    ways = sum([has_length, has_joints, bool(vals["to_surface"])])
    if ways != 1:
        raise InputError(f"{label}: give exactly one of length, joints + joint_length, or to_surface: true")
    if has_joints:
        if vals["joints"] is None or vals["joint_length"] is None:
            raise InputError(f"{label}: joints and joint_length go together")
        length = vals["joints"] * vals["joint_length"]
    else:
        length = vals["length"]
    if vals["id"] >= vals["od"]:
        raise InputError(f"{label}.id: {vals['id'] * 1000:g} mm is not less than the OD {vals['od'] * 1000:g} mm")
    comp = Component(name=vals["name"], kind=vals["kind"], od=vals["od"], id=vals["id"],
                     linear_mass=vals["linear_mass"], length=None if vals["to_surface"] else length,
                     youngs_modulus=vals["youngs_modulus"], density=vals["density"], to_surface=vals["to_surface"],
                     tool_joint_od=vals["tool_joint_od"])
    warning = comp.mass_warning()
    if warning:
        notes.append(warning)
    normal = {k: v for k, v in vals.items() if v is not None and not (k == "to_surface" and v is False)}
    return comp, normal


def _survey(raw, base_dir):
    from engine.readers.surveys import read_survey  # local: the reader pulls in pandas

    if not isinstance(raw, dict):
        raise InputError("survey: expected {'file': path} or {'stations': [[md, inc, azi], ...]}")
    unknown = sorted(set(raw) - {"file", "stations", "md_unit"})
    if unknown:
        raise InputError(f"survey.{unknown[0][:60]}: unknown key (allowed: file, stations, md_unit)")
    md_unit = raw.get("md_unit")
    if md_unit not in (None, "m", "ft", "usft"):
        raise InputError(f"survey.md_unit: {md_unit!r} is not m, ft or usft")
    if ("file" in raw) == ("stations" in raw):
        raise InputError("survey: give exactly one of 'file' or 'stations'")
    if "file" in raw:
        path = _survey_path(raw["file"], base_dir)
        table = read_survey(path, md_unit=md_unit)
        return Survey(table.md, table.inc, table.azi, notes=tuple(table.notes))
    rows = raw["stations"]
    if not isinstance(rows, list):
        raise InputError("survey.stations: expected a list of [md, inc, azi] rows")
    limits.check_survey_stations(len(rows), "survey.stations")  # before the row loop: 550 000 rows took 15 s
    scale = {"ft": 0.3048, "usft": 1200 / 3937}.get(md_unit, 1.0)
    data = np.empty((len(rows), 3))
    for r, row in enumerate(rows):
        if not isinstance(row, (list, tuple)) or len(row) != 3:
            raise InputError(f"survey.stations row {r + 1}: expected [md, inc, azi]")
        for c, (v, label) in enumerate(zip(row, ("md", "inc", "azi"))):
            if isinstance(v, int) and not isinstance(v, bool) and abs(v) > 1e15:
                raise InputError(f"survey.stations row {r + 1}: {label} is an integer of {len(str(abs(v)))} digits")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"survey.stations row {r + 1}: {label} {v!r} is not a finite number")
            data[r, c] = v
    return Survey(data[:, 0] * scale, data[:, 1], data[:, 2])


NO_FILES = "no-files"  # parse_case(base_dir=NO_FILES): the survey must be inline (the dashboard's uploads)
MAX_CASE_BYTES = 10 * 2**20  # a case file (with its survey inline: 50 000 stations take about 3 MB)


def _survey_path(name, base_dir) -> Path:
    """The path of a case's `survey.file`: a regular file (not a FIFO or device), resolved against base_dir.

    With base_dir NO_FILES (a case uploaded to the dashboard) every file reference is refused with one
    message that says nothing about the server's files.
    """
    if base_dir == NO_FILES:
        raise InputError("survey.file: a case opened here must carry its survey inline ('stations'); "
                         "upload the survey file in the Trajectory tab instead")
    if not isinstance(name, str) or not name.strip():
        raise InputError("survey.file: expected a file name (text)")
    path = Path(name)
    if not path.is_absolute():
        path = Path(base_dir or ".") / path
    try:
        if not path.exists():
            raise InputError(f"survey.file: {str(path)[:200]!r} does not exist")
        if not path.is_file():  # a FIFO would block the reader forever, /dev/zero never ends
            raise InputError(f"survey.file: {str(path)[:200]!r} is not a regular file")
    except OSError as exc:  # a name too long, a loop of symlinks
        raise InputError(f"survey.file: cannot be read ({exc.strerror or exc.__class__.__name__})") from None
    return path


def parse_case(doc: dict, base_dir: str | Path | None = None) -> Case:
    """Validate a case document and convert it to SI values. Raises InputError naming the key.

    base_dir: where a `survey.file` is looked for (default the working directory); NO_FILES refuses files.
    """
    if not isinstance(doc, dict):
        raise InputError("case: expected a JSON object")
    unknown = sorted(set(doc) - TOP_KEYS)
    if unknown:
        raise InputError(f"{unknown[0][:60]}: unknown key (allowed: {', '.join(sorted(TOP_KEYS))})")
    for key in ("name", "survey", "bit_depth", "hole", "mud", "string", "drilling"):
        if key not in doc:
            raise InputError(f"{key}: missing required key")
    notes: list[str] = []
    name = _value(doc["name"], "text", "name", None)
    survey = _survey(doc["survey"], base_dir)
    bit_depth = _value(doc["bit_depth"], "length", "bit_depth", (1.0, 20000.0))
    hole = _section(doc, "hole", SCHEMA["hole"], notes)
    mud = _section(doc, "mud", SCHEMA["mud"], notes)
    osc = _section(doc, "oscillator", SCHEMA["oscillator"], notes) if "oscillator" in doc else None
    tool = osc_document = None
    if osc is not None:
        osc, tool, osc_document = _resolve_oscillator(osc, mud, notes)
    drilling = _section(doc, "drilling", SCHEMA["drilling"], notes)
    numerics = _section({"numerics": doc.get("numerics", {})}, "numerics", SCHEMA["numerics"], notes)
    if not isinstance(doc["string"], list) or not doc["string"]:
        raise InputError("string: expected a non-empty list of components from the bit up")
    parsed = [_component(c, i, notes) for i, c in enumerate(doc["string"])]
    if drilling["wob_ref"] <= drilling["wob_threshold"]:
        raise InputError("drilling.wob_ref: must be above drilling.wob_threshold")
    _check_run_length(numerics)
    if drilling["wob_threshold"] >= drilling["wob"]:
        raise InputError("drilling.wob_threshold: must be below drilling.wob (at or below the threshold the bit "
                         "does not drill)")
    # At gauge (OD == hole: bits, stabilisers) is a normal BHA entry; only a part larger than the hole is refused.
    for i, (comp, _) in enumerate(parsed):
        if comp.od > hole["bit_diameter"]:
            raise InputError(f"string[{i}].od: {comp.od * 1000:g} mm does not fit the {hole['bit_diameter'] * 1000:g} "
                             f"mm hole")
        if comp.tool_joint_od is not None and comp.tool_joint_od > hole["bit_diameter"]:
            raise InputError(f"string[{i}].tool_joint_od: {comp.tool_joint_od * 1000:g} mm does not fit the "
                             f"{hole['bit_diameter'] * 1000:g} mm hole")
    if osc is not None and osc["od"] > hole["bit_diameter"]:
        raise InputError(f"oscillator.od: {osc['od'] * 1000:g} mm does not fit the {hole['bit_diameter'] * 1000:g} "
                         f"mm hole")
    if hole["casing_shoe"] > bit_depth:
        raise InputError("hole.casing_shoe: is below the bit depth")
    if osc is not None and osc["id"] >= osc["od"]:
        raise InputError("oscillator.id: must be less than oscillator.od")
    _check_buoyancy(mud["density"], [p[0] for p in parsed])
    if numerics["damping"] is None:
        notes.append("numerics.damping not given: derived from the mud's plastic viscosity (annular Couette drag)")
    # The string must fill the hole and the tool must fit in it: checked here so a bad edit is refused at once.
    string = tuple(p[0] for p in parsed)
    oscillator = None if osc is None else Oscillator(**osc)
    laid = lay_out(string, bit_depth)
    if oscillator is not None:
        insert_oscillator(laid, oscillator)
    study = parse_study(doc["study"]) if doc.get("study") is not None else None
    document = {
        "name": name,
        "survey": {"stations": np.column_stack([survey.md, survey.inc, survey.azi]).tolist()},
        "bit_depth": bit_depth, "hole": hole, "mud": mud, "string": [p[1] for p in parsed],
        "oscillator": osc_document, "drilling": drilling, "numerics": numerics,
    }
    if osc is None:
        del document["oscillator"]
    if study is not None:
        document["study"] = study
    if "description" in doc:
        document["description"] = str(doc["description"])
    return Case(name=name, survey=survey, bit_depth=bit_depth, hole=Hole(**hole), mud=Mud(**mud),
                string=string, oscillator=oscillator, drilling=Drilling(**drilling),
                numerics=Numerics(**numerics), document=document, notes=tuple(list(survey.notes) + notes),
                study=study, tool=tool)


def _check_buoyancy(mud_density: float, components) -> None:
    """Refuse mud at least as dense as a component: the string would float (negative hookload)."""
    for i, comp in enumerate(components):
        if mud_density >= comp.density:
            raise InputError(f"mud.density: {mud_density:g} kg/m³ is not less than string[{i}].density "
                             f"{comp.density:g} kg/m³; the string would float")


def _check_run_length(numerics: dict) -> None:
    """Run-length keys: fixed (duration given) or accuracy-controlled (min/max duration)."""
    transient = numerics["transient"]
    if numerics["duration"] is not None:
        end, name = numerics["duration"], "numerics.duration"
        transient = FIXED_TRANSIENT if transient is None else transient
        if transient >= end:
            raise InputError("numerics.transient: must be shorter than numerics.duration")
    else:
        end, name = numerics["max_duration"], "numerics.max_duration"
        if numerics["min_duration"] > end:
            raise InputError("numerics.min_duration: must not exceed numerics.max_duration")
        transient = transient or 0.0
        if transient >= end:
            raise InputError("numerics.transient: must be shorter than numerics.max_duration")
    averaged = (end - transient) / numerics["sample_interval"]
    if averaged < 2 * numerics["blocks"]:
        raise InputError(f"{name}: only {averaged:.0f} samples after the transient; need at least "
                         f"{2 * numerics['blocks']} (two per averaging block) — run longer or sample more often")




def _resolve_oscillator(osc: dict, mud: dict, notes: list) -> tuple[dict, ToolSettings, dict]:
    """The oscillator's values for the run (case file > catalogue tool > defaults; frequency and force from
    the flow when not given), the ToolSettings saying where each came from, and the normalised document
    section: only what the case file gave (so a derived frequency follows a later change of mud.flow_rate,
    and an assumed default is reported again after a save)."""
    hyd = None
    if osc.get("hydraulics") is not None:
        hyd = _section({"h": osc["hydraulics"]}, "h", SCHEMA_HYDRAULICS, notes, prefix="oscillator.hydraulics")
    catalogue = None
    if osc.get("catalogue") is not None:
        tools = load_catalogue()
        if osc["catalogue"] not in tools:
            raise InputError(f"oscillator.catalogue: {osc['catalogue']!r} is not in data/tools.json (one of "
                             f"{', '.join(tools)})")
        catalogue = (osc["catalogue"], record_si(osc["catalogue"], tools[osc["catalogue"]]))
    defaults = dict(GEOMETRY_DEFAULTS, force_model="pulser", youngs_modulus=STEEL_E,
                    distance_from_bit=osc["distance_from_bit"])
    given = {k: v for k, v in osc.items() if k not in ("hydraulics", "catalogue")}
    values, tool = resolve_tool(given, hyd, catalogue, defaults, mud["flow_rate"], mud["density"])
    notes.extend(tool.assumptions)
    notes.extend(tool.warnings)
    document = {k: v for k, v in osc.items() if v is not None and k != "hydraulics"}
    if hyd is not None:
        document["hydraulics"] = {k: v for k, v in hyd.items() if v is not None}
    return values, tool, document


def load_case(path: str | Path) -> Case:
    """Read and validate a case file; a survey file is resolved relative to the case file."""
    path = Path(path)
    try:
        if path.exists() and not path.is_file():  # a FIFO blocks, /dev/zero never ends
            raise InputError(f"case file {str(path)[:200]!r}: not a regular file")
        if path.exists() and path.stat().st_size > MAX_CASE_BYTES:
            raise InputError(f"case file {str(path)[:200]!r}: {path.stat().st_size / 2**20:.1f} MB; the limit is "
                             f"{MAX_CASE_BYTES // 2**20} MB")
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"case file {str(path)[:200]!r}: {exc.strerror or exc}") from None
    return parse_case(case_json(data, path.name[:200]), base_dir=path.parent)


def case_json(data: bytes, name: str):
    """The JSON document in a case file's bytes (UTF-8, or UTF-16 with a byte-order mark); InputError if the
    bytes are not JSON text, nest too deeply or hold an integer too long to read."""
    if len(data) > MAX_CASE_BYTES:
        raise InputError(f"case file {name}: {len(data) / 2**20:.1f} MB; the limit is {MAX_CASE_BYTES // 2**20} MB")
    try:
        text = data.decode("utf-16") if data.startswith((b"\xff\xfe", b"\xfe\xff")) else data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"case file {name}: not UTF-8 text (byte {exc.start + 1}); save it as UTF-8") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"case file {name}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") \
            from None
    except RecursionError:
        raise InputError(f"case file {name}: the JSON nests too deeply") from None
    except ValueError:  # Python refuses integers of more than 4300 digits
        raise InputError(f"case file {name}: holds a number too long to read (over 4300 digits)") from None


def save_case(case: Case, path: str | Path) -> None:
    """Write the normalised case document (SI numbers, survey inline) as JSON."""
    try:
        Path(path).write_text(json.dumps(case.document, indent=2) + "\n")
    except OSError as exc:  # a missing directory, a directory, a read-only file
        raise InputError(f"cannot write the case to {str(path)[:200]!r}: {exc.strerror or exc}") from None


def set_in_document(doc: dict, dotted_key: str, value) -> dict:
    """Copy of `doc` with `dotted_key` (e.g. 'drilling.wob' or 'string.2.length') set to `value`."""
    doc = copy.deepcopy(doc)
    parts = dotted_key.split(".")
    node = doc
    for j, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise InputError(f"{dotted_key[:80]}: {'.'.join(parts[:j + 1])} is not an index of the list")
            node = node[int(part)]
        elif isinstance(node, dict) and part in node and isinstance(node[part], (dict, list)):
            node = node[part]
        elif isinstance(node, dict) and part not in node and (
                (j == 0 and part in SCHEMA) or (j == 1 and parts[0] == "oscillator" and part == "hydraulics")):
            node[part] = {}  # an optional section the case does not have yet
            node = node[part]
        else:
            raise InputError(f"{dotted_key[:80]}: unknown key {'.'.join(parts[:j + 1])!r}")
    last = parts[-1]
    if isinstance(node, list) or not isinstance(node, dict):
        raise InputError(f"{dotted_key[:80]}: not a settable key")
    allowed = COMPONENT_KEYS if parts[0] == "string" else SCHEMA.get(parts[0], {"bit_depth": None, "name": None})
    if parts[:2] == ["oscillator", "hydraulics"] and len(parts) == 3:
        allowed = SCHEMA_HYDRAULICS
    if last not in allowed and not (len(parts) == 1 and last in ("bit_depth", "name")):
        raise InputError(f"{dotted_key[:80]}: unknown key")
    if parts[0] == "string" and last in ("length", "joints", "joint_length", "to_surface"):
        # A component's length is given one way: setting one form drops the others (joints and joint_length
        # are one form together).
        keep = {"joints": ("joint_length",), "joint_length": ("joints",)}.get(last, ())
        for k in ("length", "joints", "joint_length", "to_surface"):
            if k != last and k not in keep:
                node.pop(k, None)
    if value is None or (isinstance(value, str) and value.strip().lower() in ("none", "null")):
        node.pop(last, None)  # back to the default / derived value (e.g. the frequency from the flow rate)
        return doc
    node[last] = value
    return doc


def numeric_keys(case: Case) -> list[str]:
    """Dotted keys that take a number (what `sweep --param` accepts)."""
    keys = ["bit_depth"]
    for section, fields in SCHEMA.items():
        keys += [f"{section}.{k}" for k, (dim, _, _) in fields.items()
                 if not dim.startswith("choice") and dim not in ("bool", "text", "section")]
    if "hydraulics" in case.document.get("oscillator", {}):
        keys += [f"oscillator.hydraulics.{k}" for k, (dim, _, _) in SCHEMA_HYDRAULICS.items() if dim != "bool"]
    for i, comp in enumerate(case.document["string"]):
        keys += [f"string.{i}.{k}" for k in ("od", "id", "length", "linear_mass", "youngs_modulus", "joints")
                 if k in comp or k in ("od", "id", "linear_mass")]
    return keys


def dimension_of(dotted_key: str) -> str:
    parts = dotted_key.split(".")
    if parts[0] == "bit_depth":
        return "length"
    if parts[0] == "string":
        return COMPONENT_KEYS[parts[-1]][0]
    if parts[:2] == ["oscillator", "hydraulics"]:
        return SCHEMA_HYDRAULICS[parts[-1]][0]
    return SCHEMA[parts[0]][parts[-1]][0]


# ------------------------------------------------------------------------------------------------ study block
# The optional top-level `study` block: the sweep set-up a case was studied with, so that opening the case
# brings back the same plots. It changes no run (the engine never reads it); values SI or with units.
STUDY_KEYS = ("detf_basis", "placement_start", "placement_stop", "placement_step", "sweep_param", "sweep_values",
              "series_param", "series_values", "placement_series_param", "placement_series_values")


def _study_values(raw, key: str, param_key: str) -> list[float]:
    if not isinstance(raw, list) or not raw:
        raise InputError(f"study.{key}: expected a non-empty list of values")
    dim = dimension_of(param_key)
    dim = "dimensionless" if dim == "count" else dim
    return [float(to_si(v, dim, f"study.{key}[{i}]")) for i, v in enumerate(raw)]


def _study_param(raw, key: str) -> str:
    if not isinstance(raw, str):
        raise InputError(f"study.{key}: expected a dotted case key, e.g. oscillator.frequency")
    try:
        dim = dimension_of(raw)
    except (KeyError, IndexError):
        dim = None
    if dim is None or dim.startswith("choice") or dim in ("bool", "text"):
        raise InputError(f"study.{key}: {raw!r} is not a numeric key of the case")
    return raw


def parse_study(raw) -> dict:
    """Validate the `study` block; returns it normalised (SI numbers). Raises InputError naming the key."""
    if not isinstance(raw, dict):
        raise InputError(f"study: expected an object with {', '.join(STUDY_KEYS)}")
    unknown = sorted(set(raw) - set(STUDY_KEYS))
    if unknown:
        raise InputError(f"study.{unknown[0]}: unknown key (allowed: {', '.join(STUDY_KEYS)})")
    out = {}
    if "detf_basis" in raw:
        out["detf_basis"] = _value(raw["detf_basis"], SCHEMA["study"]["detf_basis"][0], "study.detf_basis", None)
    for key in ("placement_start", "placement_stop", "placement_step"):
        if key in raw:
            out[key] = _value(raw[key], "length", f"study.{key}", (0.0, 20000.0))
    if "placement_step" in out and not out["placement_step"] > 0:
        raise InputError("study.placement_step: must be above zero")
    if out.get("placement_stop", math.inf) < out.get("placement_start", 0.0):
        raise InputError("study.placement_stop: must not be below study.placement_start")
    for param_key, values_key in (("sweep_param", "sweep_values"), ("series_param", "series_values"),
                                  ("placement_series_param", "placement_series_values")):
        if (param_key in raw) != (values_key in raw):
            raise InputError(f"study.{values_key if param_key in raw else param_key}: {param_key} and "
                             f"{values_key} go together")
        if param_key in raw:
            out[param_key] = _study_param(raw[param_key], param_key)
            out[values_key] = _study_values(raw[values_key], values_key, out[param_key])
    return out
