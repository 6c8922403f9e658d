"""A case as the engine runs it: `parse_case` turns a case document into a validated `Case` of SI values.

Each section is checked against the schema (`engine.case.schema`), then the sections against each other (the
string fills the hole and fits in it, the run is long enough to average, the mud does not float the string),
and the oscillator is resolved (case file > catalogue tool > defaults; frequency and force from the flow when
not given). `Case` lives here, beside the parser, because editing a case (`Case.with_values`) is parsing its
edited document again.
"""
from __future__ import annotations

import copy
import hashlib
import math
import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from engine.case.document import MAX_CASE_BYTES, canonical_json, case_json, set_in_document
from engine.case.schema import (BIT_DEPTH_BOUNDS, COMPONENT_KEYS, FIXED_TRANSIENT, MAX_TOOLS, OPTIONAL_SECTIONS,
                                REQUIRED, SCHEMA, SCHEMA_HYDRAULICS, SCHEMA_TOOL_ITEM, TOP_KEYS, check_value,
                                optional_section)
from engine.case.study_block import parse_study
from engine.case.survey import parse_survey, survey_provenance
from engine.errors import InputError
from engine.well.hydraulics import GEOMETRY_DEFAULTS, ToolSettings, load_catalogue, record_si, resolve_tool
from engine.well.string import STEEL_E, Component, Oscillator, insert_oscillator, lay_out
from engine.well.trajectory import Survey


@dataclass(frozen=True)
class Hole:
    bit_diameter: float  # m
    casing_shoe: float  # m MD
    friction_cased: float
    friction_open: float
    static_friction_ratio: float = 1.0  # μ_s / μ_k
    casing_id: float | None = None  # m; the hole diameter above the shoe (None: the bit diameter there too)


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
    oscillator: Oscillator | None  # the lowest tool; None: no tool (valid for T&D and baseline-only runs)
    drilling: Drilling
    numerics: Numerics
    document: dict
    notes: tuple[str, ...] = ()
    study: dict | None = None  # the optional `study` block (sweep set-up), SI; does not change any run
    tool: ToolSettings | None = None  # what the (lowest) tool runs with and where each figure came from
    # Every tool in the string, in the case file's order (`oscillator`: one; `oscillators`: the list), and
    # their settings; `oscillator` / `tool` above are the lowest of them.
    oscillators: tuple[Oscillator, ...] = ()
    tools: tuple[ToolSettings, ...] = ()

    def tool_label(self, i: int) -> str:
        """How messages name tool `i` of `oscillators`: 'oscillator' (the one-tool form) or 'oscillators[i]'."""
        return "oscillators[%d]" % i if "oscillators" in self.document else "oscillator"

    def without_tool(self, i: int) -> dict:
        """The case's document with tool `i` of `oscillators` taken out (the pipe it replaced back in place):
        'the set without it'. Without its only tool the document has no tool section."""
        doc = copy.deepcopy(self.document)
        if "oscillators" not in doc:
            doc.pop("oscillator", None)
            return doc
        rest = [item for j, item in enumerate(doc["oscillators"]) if j != i]
        if rest:
            doc["oscillators"] = rest
        else:
            del doc["oscillators"]
        return doc

    def require_oscillator(self, what: str) -> Oscillator:
        """The oscillator, or an InputError saying `what` needs one (a case may leave the block out)."""
        if self.oscillator is None:
            raise InputError(f"oscillator: missing section: {what} needs the tool (a case without an "
                             "`oscillator` block runs only `detf td` and a baseline `simulate`)", key="oscillator")
        return self.oscillator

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
        """The document without `section`; 'oscillator' (the tool) also drops the `oscillators` list."""
        doc = copy.deepcopy(self.document)
        doc.pop(section, None)
        if section == "oscillator":
            doc.pop("oscillators", None)
        return doc


def _section(raw, prefix: str, schema: dict, row: int | None = None) -> dict:
    """The values of one section (or one component) `raw` named `prefix` in messages, checked against
    `schema`; a key not given takes the schema's default. `row`: the list index of a component."""
    if not isinstance(raw, dict):
        raise InputError(f"{prefix}: missing section (expected an object with {', '.join(schema)})", key=prefix,
                         row=row)
    unknown = sorted(set(raw) - set(schema))
    if unknown:
        raise InputError(f"{prefix}.{unknown[0][:60]}: unknown key (allowed: {', '.join(schema)})",
                         key=f"{prefix}.{unknown[0][:60]}", row=row)
    out = {}
    for key, (dimension, default, bounds) in schema.items():
        if key in raw and raw[key] is not None:
            out[key] = check_value(raw[key], dimension, f"{prefix}.{key}", bounds, row)
        elif default is REQUIRED:
            raise InputError(f"{prefix}.{key}: missing required key", key=f"{prefix}.{key}", row=row)
        else:
            out[key] = default
    return out


def _component(raw, i: int, notes: list) -> tuple[Component, dict]:
    """Component `i` of the string (from the bit up) and its normalised document record; a mass warning goes
    into `notes`."""
    label = f"string[{i}]"
    if not isinstance(raw, dict):
        raise InputError(f"{label}: expected an object", key=label, row=i)
    vals = _section(raw, label, COMPONENT_KEYS, row=i)
    has_length = vals["length"] is not None
    has_joints = vals["joints"] is not None or vals["joint_length"] is not None
    ways = sum([has_length, has_joints, bool(vals["to_surface"])])
    if ways != 1:
        raise InputError(f"{label}: give exactly one of length, joints + joint_length, or to_surface: true",
                         key=label, row=i)
    if has_joints:
        if vals["joints"] is None or vals["joint_length"] is None:
            raise InputError(f"{label}: joints and joint_length go together", key=label, row=i)
        length = vals["joints"] * vals["joint_length"]
    else:
        length = vals["length"]
    if vals["id"] >= vals["od"]:
        raise InputError(f"{label}.id: {vals['id'] * 1000:g} mm is not less than the OD {vals['od'] * 1000:g} mm",
                         key=f"{label}.id", row=i)
    comp = Component(name=vals["name"], kind=vals["kind"], od=vals["od"], id=vals["id"],
                     linear_mass=vals["linear_mass"], length=None if vals["to_surface"] else length,
                     youngs_modulus=vals["youngs_modulus"], density=vals["density"], to_surface=vals["to_surface"],
                     tool_joint_od=vals["tool_joint_od"])
    warning = comp.mass_warning()
    if warning:
        notes.append(warning)
    normal = {k: v for k, v in vals.items() if v is not None and not (k == "to_surface" and v is False)}
    return comp, normal


def parse_case(doc: dict, base_dir: str | Path | None = None) -> Case:
    """Validate a case document and convert it to SI values. Raises InputError naming the key.

    base_dir: where a `survey.file` is looked for (default the working directory); NO_FILES refuses files.
    """
    if not isinstance(doc, dict):
        raise InputError("case: expected a JSON object")
    unknown = sorted(set(doc) - TOP_KEYS)
    if unknown:
        raise InputError(f"{unknown[0][:60]}: unknown key (allowed: {', '.join(sorted(TOP_KEYS))})",
                         key=unknown[0][:60])
    for key in ("name", "survey", "bit_depth", "hole", "mud", "string", "drilling"):
        if key not in doc:
            raise InputError(f"{key}: missing required key", key=key)
    notes: list[str] = []
    name = check_value(doc["name"], "text", "name", None)
    survey = parse_survey(doc["survey"], base_dir)
    bit_depth = check_value(doc["bit_depth"], "length", "bit_depth", BIT_DEPTH_BOUNDS)
    hole = _section(doc["hole"], "hole", SCHEMA["hole"])
    mud = _section(doc["mud"], "mud", SCHEMA["mud"])
    items = _tool_sections(doc)  # (label, values) per tool: `oscillator` or the items of `oscillators`
    resolved = [_resolve_oscillator(vals, mud, notes, label) for label, vals in items]
    drilling = _section(doc["drilling"], "drilling", SCHEMA["drilling"])
    numerics = _section(doc.get("numerics", {}), "numerics", SCHEMA["numerics"])
    if not isinstance(doc["string"], list) or not doc["string"]:
        raise InputError("string: expected a non-empty list of components from the bit up", key="string")
    parsed = [_component(c, i, notes) for i, c in enumerate(doc["string"])]
    if drilling["wob_ref"] <= drilling["wob_threshold"]:
        raise InputError("drilling.wob_ref: must be above drilling.wob_threshold", key="drilling.wob_ref")
    _check_run_length(numerics)
    if drilling["wob_threshold"] >= drilling["wob"]:
        raise InputError("drilling.wob_threshold: must be below drilling.wob (at or below the threshold the bit "
                         "does not drill)", key="drilling.wob_threshold")
    # At gauge (OD == hole: bits, stabilisers) is a normal BHA entry; only a part larger than the hole is refused.
    hole_mm = hole["bit_diameter"] * 1000
    for i, (comp, _) in enumerate(parsed):
        if comp.od > hole["bit_diameter"]:
            raise InputError(f"string[{i}].od: {comp.od * 1000:g} mm does not fit the {hole_mm:g} mm hole",
                             key=f"string[{i}].od", row=i)
        if comp.tool_joint_od is not None and comp.tool_joint_od > hole["bit_diameter"]:
            raise InputError(f"string[{i}].tool_joint_od: {comp.tool_joint_od * 1000:g} mm does not fit the "
                             f"{hole_mm:g} mm hole", key=f"string[{i}].tool_joint_od", row=i)
    for (label, _), (osc, _, _) in zip(items, resolved):
        if osc["od"] > hole["bit_diameter"]:
            raise InputError(f"{label}.od: {osc['od'] * 1000:g} mm does not fit the {hole_mm:g} mm hole",
                             key=f"{label}.od", row=_row(label))
    if hole["casing_shoe"] > bit_depth:
        raise InputError("hole.casing_shoe: is below the bit depth", key="hole.casing_shoe")
    if hole["casing_id"] is not None and hole["casing_id"] < hole["bit_diameter"]:
        raise InputError(f"hole.casing_id: {hole['casing_id'] * 1000:g} mm is smaller than the {hole_mm:g} mm bit, "
                         "which was run through the casing", key="hole.casing_id")
    for (label, _), (osc, _, _) in zip(items, resolved):
        if osc["id"] >= osc["od"]:
            raise InputError(f"{label}.id: must be less than {label}.od", key=f"{label}.id", row=_row(label))
    _check_buoyancy(mud["density"], [p[0] for p in parsed])
    if numerics["damping"] is None:
        notes.append("numerics.damping not given: derived from the mud's plastic viscosity (annular Couette drag)")
    # The string must fill the hole and the tool must fit in it: checked here so a bad edit is refused at once.
    string = tuple(p[0] for p in parsed)
    oscillators = tuple(Oscillator(**osc) for osc, _, _ in resolved)
    laid = lay_out(string, bit_depth)
    labels = [label for label, _ in items]
    _check_tools_fit(laid, oscillators, labels)
    lowest = min(range(len(oscillators)), key=lambda i: oscillators[i].distance_from_bit, default=None)
    study = parse_study(doc["study"]) if doc.get("study") is not None else None
    document = {
        "name": name,
        "survey": {"stations": np.column_stack([survey.md, survey.inc, survey.azi]).tolist(),
                   **survey_provenance(doc["survey"])},  # where the stations came from, for the report
        "bit_depth": bit_depth, "hole": hole, "mud": mud, "string": [p[1] for p in parsed],
        "drilling": drilling, "numerics": numerics,
    }
    if "oscillator" in doc:
        document["oscillator"] = resolved[0][2]
    elif resolved:
        document["oscillators"] = [r[2] for r in resolved]
    if study is not None:
        document["study"] = study
    for section in OPTIONAL_SECTIONS:  # the pressure budget's and the MWD's keys: checked, kept as the case gave them
        if doc.get(section) is not None:
            document[section] = optional_section(doc[section], section, _section(doc[section], section,
                                                                                SCHEMA[section]))
    if "description" in doc:
        document["description"] = str(doc["description"])
    return Case(name=name, survey=survey, bit_depth=bit_depth, hole=Hole(**hole), mud=Mud(**mud),
                string=string, oscillator=None if lowest is None else oscillators[lowest],
                drilling=Drilling(**drilling), numerics=Numerics(**numerics), document=document,
                notes=tuple(list(survey.notes) + notes), study=study,
                tool=None if lowest is None else resolved[lowest][1], oscillators=oscillators,
                tools=tuple(r[1] for r in resolved))


def _check_buoyancy(mud_density: float, components) -> None:
    """Refuse mud at least as dense as a component: the string would float (negative hookload)."""
    for i, comp in enumerate(components):
        if mud_density >= comp.density:
            raise InputError(f"mud.density: {mud_density:g} kg/m³ is not less than string[{i}].density "
                             f"{comp.density:g} kg/m³; the string would float", key="mud.density")


def _check_run_length(numerics: dict) -> None:
    """Run-length keys: fixed (duration given) or accuracy-controlled (min/max duration)."""
    transient = numerics["transient"]
    if numerics["duration"] is not None:
        end, name = numerics["duration"], "numerics.duration"
        transient = FIXED_TRANSIENT if transient is None else transient
        if transient >= end:
            raise InputError("numerics.transient: must be shorter than numerics.duration", key="numerics.transient")
    else:
        end, name = numerics["max_duration"], "numerics.max_duration"
        if numerics["min_duration"] > end:
            raise InputError("numerics.min_duration: must not exceed numerics.max_duration",
                             key="numerics.min_duration")
        transient = transient or 0.0
        if transient >= end:
            raise InputError("numerics.transient: must be shorter than numerics.max_duration",
                             key="numerics.transient")
    averaged = (end - transient) / numerics["sample_interval"]
    if averaged < 2 * numerics["blocks"]:
        raise InputError(f"{name}: only {averaged:.0f} samples after the transient; need at least "
                         f"{2 * numerics['blocks']} (two per averaging block) — run longer or sample more often",
                         key=name)


def _tool_sections(doc: dict) -> list[tuple[str, dict]]:
    """The tools of a case document as (label, checked section values): the one-tool `oscillator` section
    ('oscillator') or the items of the `oscillators` list ('oscillators[i]', each also with its `phase`, in
    degrees). Giving both is refused, and so is an empty or over-long list."""
    if "oscillator" in doc and "oscillators" in doc:
        raise InputError("oscillators: give oscillator (one tool) or oscillators (a list of tools), not both",
                         key="oscillators")
    if "oscillator" in doc:
        return [("oscillator", _section(doc["oscillator"], "oscillator", SCHEMA["oscillator"]))]
    if "oscillators" not in doc:
        return []
    raw = doc["oscillators"]
    if not isinstance(raw, list) or not 1 <= len(raw) <= MAX_TOOLS:
        raise InputError(f"oscillators: expected a list of 1 to {MAX_TOOLS} tools, each with the keys of "
                         "`oscillator` (and an optional phase)", key="oscillators")
    return [(f"oscillators[{i}]", _section(item, f"oscillators[{i}]", SCHEMA_TOOL_ITEM, row=i))
            for i, item in enumerate(raw)]


def _row(label: str) -> int | None:
    """The list index of a tool label ('oscillators[2]' -> 2; 'oscillator' -> None)."""
    return int(label[len("oscillators["):-1]) if label.startswith("oscillators[") else None


def _relabelled(exc: InputError, label: str) -> InputError:
    """`exc`, raised by code that names the one-tool section ('oscillator.x: ...'), renamed for tool `label`."""
    if label == "oscillator" or not str(exc).startswith("oscillator."):
        return exc
    message = label + str(exc)[len("oscillator"):]
    return InputError(message, key=message.split(":", 1)[0], row=_row(label))


def _check_tools_fit(laid, oscillators, labels) -> None:
    """Every tool fits in the string (below the surface) and no two overlap (they may touch): InputError
    naming the tool's `distance_from_bit`."""
    for osc, label in zip(oscillators, labels):
        try:
            insert_oscillator(laid, osc)
        except InputError as exc:
            raise _relabelled(exc, label) from None
    order = sorted(range(len(oscillators)), key=lambda i: oscillators[i].distance_from_bit)
    for lo, hi in zip(order[:-1], order[1:]):
        a, b = oscillators[lo], oscillators[hi]
        top = a.distance_from_bit + a.length
        if b.distance_from_bit < top - 1e-9:
            key = f"{labels[hi]}.distance_from_bit"
            raise InputError(f"{key}: {b.distance_from_bit:g} m puts the tool inside {labels[lo]} "
                             f"({a.distance_from_bit:g}–{top:g} m from the bit); tools must not overlap (the "
                             f"upper one at {top:g} m or more)", key=key, row=_row(labels[hi]))


def _resolve_oscillator(osc: dict, mud: dict, notes: list, label: str = "oscillator"
                        ) -> tuple[dict, ToolSettings, dict]:
    """The oscillator's values for the run (case file > catalogue tool > defaults; frequency and force from
    the flow when not given), the ToolSettings saying where each came from, and the normalised document
    section: only what the case file gave (so a derived frequency follows a later change of mud.flow_rate,
    and an assumed default is reported again after a save). `label` names the tool in messages
    ('oscillator', or 'oscillators[i]' for an item of the list, whose `phase` in degrees becomes rad)."""
    hyd = None
    if osc.get("hydraulics") is not None:
        hyd = _section(osc["hydraulics"], f"{label}.hydraulics", SCHEMA_HYDRAULICS, row=_row(label))
    catalogue = None
    if osc.get("catalogue") is not None:
        tools = load_catalogue()
        if osc["catalogue"] not in tools:
            raise InputError(f"{label}.catalogue: {osc['catalogue']!r} is not in data/tools.json (one of "
                             f"{', '.join(tools)})", key=f"{label}.catalogue", row=_row(label))
        catalogue = (osc["catalogue"], record_si(osc["catalogue"], tools[osc["catalogue"]]))
    defaults = dict(GEOMETRY_DEFAULTS, force_model="pulser", youngs_modulus=STEEL_E,
                    distance_from_bit=osc["distance_from_bit"])
    given = {k: v for k, v in osc.items() if k not in ("hydraulics", "catalogue", "phase")}
    try:
        values, tool = resolve_tool(given, hyd, catalogue, defaults, mud["flow_rate"], mud["density"])
    except InputError as exc:
        raise _relabelled(exc, label) from None
    if "phase" in osc:
        values["phase"] = math.radians(osc["phase"])  # degrees in the case file, rad inside
    own = (lambda text: text) if label == "oscillator" else (lambda text: text.replace("oscillator.", label + "."))
    notes.extend(own(t) for t in tool.assumptions)
    notes.extend(w for w in tool.warnings if w not in notes)  # (tools of one kind share the flow's warning)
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


def save_case(case: Case, path: str | Path) -> None:
    """Write the normalised case document (SI numbers, survey inline) as JSON."""
    try:
        Path(path).write_text(json.dumps(case.document, indent=2) + "\n")
    except OSError as exc:  # a missing directory, a directory, a read-only file
        raise InputError(f"cannot write the case to {str(path)[:200]!r}: {exc.strerror or exc}") from None
