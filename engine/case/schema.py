"""The keys a case file may hold: for each its dimension, its default and its bounds, and how one value is
checked against them.

A section's keys are listed in the order the normalised document keeps them (and messages list them).
Bounds are in SI and inclusive; they refuse what the model cannot run (a friction factor above 1, a hole
of 5 cm), not what is unusual (the dashboard warns about that).
"""
from __future__ import annotations

from engine.errors import InputError
from engine.units import to_si
from engine.well.string import STEEL_E, STEEL_RHO

# Section -> key -> (dimension, default or REQUIRED, (low, high) bounds in SI, inclusive; None = open).
# A dimension is a key of engine.units.UNITS, or "count", "bool", "text", "section" or "choice:a,b".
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
        # The casing's inside diameter: the hole diameter above the shoe for the buckling clearances (absent: the
        # bit diameter there too, said in a note by `detf td`). At least the bit diameter (the bit ran through it).
        "casing_id": ("length", None, (0.05, 1.0)),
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
        # element_length None: from accuracy (engine.transient.model.default_element_length). duration given: a
        # fixed run length (transient default FIXED_TRANSIENT); None: accuracy-controlled (engine.transient.runner),
        # the run stops when its mean WOB's standard error is below tolerance / √2 (so the DETF's is below
        # tolerance), between min_duration and max_duration, after a detected transient (transient given: at
        # least that).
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
        # Mitchell's extra contact where the string is helically buckled (engine.td.buckling): an option, off
        # unless set (docs/model.md, "Torque & drag checks", says what it adds).
        "helical_contact": ("bool", False, None),
    },
    # How results are formed, not what is run (not part of the baseline key). Only detf_basis is settable
    # with --set; the sweep set-up keys of the `study` block are read by `engine.case.study_block`.
    "study": {"detf_basis": ("choice:static_wob,hookload", "static_wob", None)},
    # The standpipe pressure budget and the MWD (engine/well/pressure.py, engine/well/mwd.py): optional sections
    # that change no run. A default here is a typical figure, and the budget reports it as such.
    "rig": {
        "max_pump_pressure": ("pump_pressure", None, (1e5, 2e8)),
        "max_flow_rate": ("flow_rate", None, (1e-4, 0.2)),
        # A typical surface-equipment combination 1-4 (Bourgoyne et al. 1986 ch. 4; Guo & Liu 2011 Table 2.2).
        "surface_case": ("count", 3, (1, 4)),
    },
    "bit": {
        "tfa": ("area", None, (1e-6, 0.02)),  # total flow area of the nozzles
        "nozzles": ("nozzles", None, None),  # nozzle sizes in 32nds of an inch, e.g. [14, 14, 14] or "3x14"
        "discharge_coefficient": ("dimensionless", 0.95, (0.5, 1.0)),  # Guo & Liu 2011 Eq. 2.86: 0.95
    },
    "motor": {
        # Off-bottom (no-load) drop of the power section at its reference flow and density, scaled as ρQ²,
        # plus the on-bottom differential the driller runs; typical defaults in engine/well/pressure.py.
        "no_load_pressure_drop": ("pump_pressure", None, (0.0, 5e7)),
        "flow_rate_ref": ("flow_rate", None, (1e-4, 0.2)),
        "density_ref": ("density", None, (700.0, 2600.0)),
        "differential_pressure": ("pump_pressure", None, (0.0, 5e7)),
    },
    "mwd": {
        "pulse_frequency_band": ("frequency_band", None, None),  # [low, high] Hz of the telemetry
        "pulse_width": ("time", None, (1e-3, 60.0)),  # or the pulse width: band (0, 1/width]
        "distance_from_bit": ("length", None, (0.0, None)),  # where the MWD sits
        "harmonics": ("count", 3, (1, 20)),  # the tool's harmonics checked against the band: f, 2f, 3f
        "placement_limit": ("length", 75.0, (0.0, None)),  # the tool at least this far from the bit (typical)
    },
}
# One item of `oscillators` (several tools in one string): the one-tool `oscillator` section's keys and the
# tool's phase, in degrees (the pulser force is F sin(2π f t + phase); default 0: tools driven by one flow
# start together). Angles stay in degrees in the case file, as the survey's (engine.units).
SCHEMA_TOOL_ITEM = dict(SCHEMA["oscillator"], phase=("angle", 0.0, (-3600.0, 3600.0)))
MAX_TOOLS = 6  # tools in one string: each adds a run to a DETF (what it adds over the set without it)
# Sections a case may leave out that are kept in the normalised document as given (engine.case.parse).
OPTIONAL_SECTIONS = ("rig", "bit", "motor", "mwd")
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
# One component of the string (a list item of `string`, from the bit up).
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
    # The tool joint's OD, when given, sets the radial clearance for buckling (the body's OD otherwise).
    "tool_joint_od": ("length", None, (0.01, 1.0)),
}
TOP_KEYS = {"name", "description", "survey", "bit_depth", "hole", "mud", "string", "oscillator", "oscillators", "drilling",
            "numerics", "study", *OPTIONAL_SECTIONS}
BIT_DEPTH_BOUNDS = (1.0, 20000.0)  # m


def shown(raw) -> str:
    """repr of a user's value for a message, cut (a message must not echo kilobytes of input)."""
    text = repr(raw) if not isinstance(raw, (list, dict)) else type(raw).__name__
    return text if len(text) <= 60 else text[:60] + f"… ({len(text)} characters)"


def check_value(raw, dimension: str, key: str, bounds, row: int | None = None):
    """`raw` as the case keeps it: a number in SI (an int for a count), a bool, a text, a choice or a section
    (a dict). Raises InputError naming `key` (and carrying `row`, for a list item) when it is of the wrong
    kind, has the wrong unit or lies outside `bounds` (SI, inclusive)."""
    if dimension == "text":
        if not isinstance(raw, str) or not raw.strip():
            raise InputError(f"{key}: expected a non-empty text", key=key, row=row)
        if len(raw) > MAX_TEXT_CHARS:
            raise InputError(f"{key}: {len(raw):,} characters; at most {MAX_TEXT_CHARS}", key=key, row=row)
        return raw
    if dimension == "bool":
        if isinstance(raw, str) and raw.lower() in ("true", "false"):
            return raw.lower() == "true"
        if not isinstance(raw, bool):
            raise InputError(f"{key}: expected true or false, got {shown(raw)}", key=key, row=row)
        return raw
    if dimension == "section":
        if not isinstance(raw, dict):
            raise InputError(f"{key}: expected an object", key=key, row=row)
        return raw
    if dimension in ("nozzles", "frequency_band"):
        return _listed(raw, dimension, key, row)
    if dimension.startswith("choice:"):
        options = dimension.split(":", 1)[1].split(",")
        if raw not in options:
            raise InputError(f"{key}: {shown(raw)} is not one of {', '.join(options)}", key=key, row=row)
        return raw
    try:
        number = to_si(raw, "dimensionless" if dimension == "count" else dimension, key)
    except InputError as exc:
        exc.row = row  # to_si names the key; the list item is known here
        raise
    if dimension == "count":
        if number != int(number):
            raise InputError(f"{key}: expected a whole number, got {shown(raw)}", key=key, row=row)
        number = int(number)
    lo, hi = bounds if bounds else (None, None)
    if lo is not None and number < lo:
        raise InputError(f"{key}: {shown(raw)} is below the allowed minimum {lo:g} (SI)", key=key, row=row)
    if hi is not None and number > hi:
        raise InputError(f"{key}: {shown(raw)} is above the allowed maximum {hi:g} (SI)", key=key, row=row)
    return number


def optional_section(raw: dict, section: str, values: dict) -> dict:
    """The keys of optional `section` the case gave (`values`: all its keys checked, defaults filled), so a
    default stays a default after a save and is reported as typical; keys that exclude each other refused."""
    given = {k: v for k, v in values.items() if k in raw and v is not None}
    for a, b in (("tfa", "nozzles"), ("pulse_frequency_band", "pulse_width")):
        if a in given and b in given:
            raise InputError(f"{section}.{b}: give {section}.{a} or {section}.{b}, not both", key=f"{section}.{b}")
    return given


def _listed(raw, dimension: str, key: str, row):
    """Nozzle sizes (whole 32nds of an inch, 6 to 32: a list, "14,14,12" or "3x14") or a frequency band (two
    frequencies, low < high: a list or "0.5:3 Hz"), as a list. Raises InputError naming `key`."""
    items = raw
    if isinstance(raw, str):
        text = raw.strip()
        if dimension == "nozzles" and "x" in text.lower():
            count, _, size = text.lower().partition("x")
            items = [size.strip()] * (int(count) if count.strip().isdigit() and int(count) <= 20 else 0)
        else:
            items = [p.strip() for p in text.replace(",", ":").split(":")]
            if dimension == "frequency_band" and len(items) == 2 and items[1].lower().endswith("hz"):
                items[0] = items[0] if items[0].lower().endswith("hz") else items[0] + " Hz"
    if not isinstance(items, list) or not items or len(items) > 20:
        want = "1 to 20 nozzle sizes in 32nds of an inch, e.g. [14, 14, 14] or \"3x14\"" if dimension == "nozzles" \
            else "two frequencies, low and high, e.g. [0.5, 3] or \"0.5:3 Hz\""
        raise InputError(f"{key}: expected {want}, got {shown(raw)}", key=key, row=row)
    if dimension == "nozzles":
        sizes = []
        for item in items:
            size = to_si(item, "dimensionless", key) if not isinstance(item, bool) else item
            if not isinstance(size, (int, float)) or size != int(size) or not 6 <= size <= 32:
                raise InputError(f"{key}: {shown(item)} is not a nozzle size (a whole number of 32nds of an inch, "
                                 "6 to 32)", key=key, row=row)
            sizes.append(int(size))
        return sizes
    band = [to_si(item, "frequency", key) for item in items]
    if len(band) != 2 or not 0.0 <= band[0] < band[1] <= 1000.0:
        raise InputError(f"{key}: expected two frequencies 0 <= low < high <= 1000 Hz, got {shown(raw)}", key=key,
                         row=row)
    return band


def dimension_of(dotted_key: str) -> str:
    """The schema's dimension of a dotted key ('drilling.wob', 'string.2.od', 'oscillator.hydraulics.x')."""
    parts = dotted_key.split(".")
    if parts[0] == "bit_depth":
        return "length"
    if parts[0] == "string":
        return COMPONENT_KEYS[parts[-1]][0]
    if parts[:2] == ["oscillator", "hydraulics"] or (parts[0] == "oscillators" and parts[2:3] == ["hydraulics"]):
        return SCHEMA_HYDRAULICS[parts[-1]][0]
    if parts[0] == "oscillators":
        return SCHEMA_TOOL_ITEM[parts[-1]][0]
    return SCHEMA[parts[0]][parts[-1]][0]


def numeric_keys(case) -> list[str]:
    """Dotted keys of `case` (a Case; only its document is read) that take a number (what `sweep --param`
    accepts)."""
    keys = ["bit_depth"]
    for section, fields in SCHEMA.items():
        keys += [f"{section}.{k}" for k, (dim, _, _) in fields.items()
                 if not dim.startswith("choice") and dim not in ("bool", "text", "section", "nozzles",
                                                                  "frequency_band")]
    if "hydraulics" in case.document.get("oscillator", {}):
        keys += [f"oscillator.hydraulics.{k}" for k, (dim, _, _) in SCHEMA_HYDRAULICS.items() if dim != "bool"]
    for i, item in enumerate(case.document.get("oscillators", [])):
        keys += [f"oscillators.{i}.{k}" for k, (dim, _, _) in SCHEMA_TOOL_ITEM.items()
                 if not dim.startswith("choice") and dim not in ("bool", "text", "section")]
        if "hydraulics" in item:
            keys += [f"oscillators.{i}.hydraulics.{k}" for k, (dim, _, _) in SCHEMA_HYDRAULICS.items() if dim != "bool"]
    for i, comp in enumerate(case.document["string"]):
        keys += [f"string.{i}.{k}" for k in ("od", "id", "length", "linear_mass", "youngs_modulus", "joints")
                 if k in comp or k in ("od", "id", "linear_mass")]
    return keys
