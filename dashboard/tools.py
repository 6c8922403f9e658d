"""The tools of a case as the dashboard edits and names them: one seam between the forms' keys and the case's.

The Oscillator tab's inputs are keyed `oscillator.<x>` (QUANTITIES, one label per input). A case with one tool
(the `oscillator` block) takes those keys as they are; a case with an `oscillators` list takes them for the
tool the user selected: `case_key` maps `oscillator.<x>` to `oscillators.<i>.<x>`, and `form_key` maps a case
key (`oscillators.1.frequency`, or the engine's `oscillators[1].frequency` in a message) back to the input's.
Runs (sweeps, the recommendation) move the lowest tool, as the engine's placement sweeps do (`run_key`).

Tools are named in the driller's words: "Tool 2 (upper), 276 m from the bit", "tool 2" in a sentence; the
number is the tool's place in the case file's list (`Case.oscillators`), its position word its place along
the string (lower / upper, or lowest / middle / upper).
"""
from __future__ import annotations

import copy
import re

import numpy as np

from dashboard import units as U

PREFIX = "oscillator."
_ITEM = re.compile(r"^oscillators(?:\.(\d+)|\[(\d+)\])\.")
# The engine's name of a list item in a message ('oscillators[1].distance_from_bit: ...', 'oscillators[0] at').
ENGINE_LABEL = re.compile(r"\boscillators\[(\d+)\]")


def several(case) -> bool:
    """True for a case with an `oscillators` list (even of one tool): its tool keys carry an index."""
    return "oscillators" in case.document


def count(case) -> int:
    """How many tools the case has (0 without a tool)."""
    return len(case.oscillators)


def case_key(case, key: str, index: int = 0) -> str:
    """The case's key for input `key` of tool `index` (file order): `oscillator.<x>` -> `oscillators.<i>.<x>`
    when the case has a list; any other key (and any key of a one-tool case) as it is."""
    if key.startswith(PREFIX) and several(case):
        i = max(0, min(int(index), len(case.document["oscillators"]) - 1))
        return f"oscillators.{i}.{key[len(PREFIX):]}"
    return key


def each_tool(case, item: str) -> list[str]:
    """A 'KEY=LOW:HIGH' item of the uncertainty's list for a case with several tools: an `oscillator.<x>` item
    becomes one item per tool (each tool its own uncertainty, sampled on its own); any other item as it is."""
    key, sep, spec = item.partition("=")
    key = key.strip()
    if not sep or not key.startswith(PREFIX) or not several(case):
        return [item]
    return [f"{case_key(case, key, i)}={spec}" for i in range(len(case.document["oscillators"]))]


def form_key(key: str) -> str:
    """The input's key of a case key: `oscillators.1.frequency` or `oscillators[1].frequency` ->
    `oscillator.frequency`; any other key as it is."""
    return _ITEM.sub(PREFIX, key or "")


def index_of(key: str):
    """The tool index a case key names (`oscillators.1.x`, `oscillators[1].x` -> 1), else None."""
    m = _ITEM.match(key or "")
    return None if m is None else int(m.group(1) or m.group(2))


def dotted(key: str) -> str:
    """A case key with the engine's list index in brackets written dotted: `oscillators[1].x` -> `oscillators.1.x`."""
    return ENGINE_LABEL.sub(r"oscillators.\1", key or "")


def lowest(case) -> int:
    """The index of the tool nearest the bit (0 without a tool)."""
    if not case.oscillators:
        return 0
    return min(range(len(case.oscillators)), key=lambda i: case.oscillators[i].distance_from_bit)


def run_key(case, key: str) -> str:
    """The case key a run (a sweep, the recommendation) moves for input `key`: the lowest tool's, as the engine's
    placement sweeps move it (`engine.study.placement_key`)."""
    return case_key(case, key, lowest(case))


def position_word(case, i: int) -> str:
    """Where tool `i` sits among the tools along the string: '' (one tool), 'lower' / 'upper' (two), 'lowest' /
    'middle' / 'upper' (three or more; 'upper' the highest)."""
    n = count(case)
    if n < 2:
        return ""
    rank = sorted(range(n), key=lambda j: case.oscillators[j].distance_from_bit).index(i)
    if n == 2:
        return ("lower", "upper")[rank]
    return "lowest" if rank == 0 else "upper" if rank == n - 1 else "middle"


def word(i: int) -> str:
    """A tool in a sentence: 'tool 2' (its place in the case file's list, from 1)."""
    return f"tool {i + 1}"


def name(case, i: int, system: str = "si") -> str:
    """A tool as the selector and the report name it: 'Tool 2 (upper), 276 m from the bit' ('The tool, 201 m
    from the bit' for a case with one)."""
    d = U.shown(case.oscillators[i].distance_from_bit, "length", system)
    if count(case) < 2:
        return f"The tool, {d} from the bit"
    return f"Tool {i + 1} ({position_word(case, i)}), {d} from the bit"


def in_words(text: str) -> str:
    """The engine's `oscillators[i]` in a note as the driller says it ('oscillators[0].length not given' ->
    'Tool length of tool 1 not given', 'oscillators[1] at 276 m' -> 'tool 2 at 276 m'): `sentences.tool_words`."""
    from dashboard.sentences import tool_words

    return tool_words(text)


def item(case, i: int) -> dict:
    """The case document's record of tool `i` (what the case file gives for it; the one-tool `oscillator` block
    for a case with one)."""
    if several(case):
        return case.document["oscillators"][i]
    return case.document.get("oscillator") or {}


def quarter_wave_above(case, i: int) -> float:
    """The distance (m) a quarter wavelength above tool `i`'s lower end: where a wave leaving it at its frequency
    arrives a quarter period later (each component's bar speed, as `engine.study.quarter_wave_lines`)."""
    from engine.well.string import lay_out

    osc = case.oscillators[i]
    segs = lay_out(case.string, case.bit_depth)
    edges = np.array([0.0] + [s.top for s in segs])
    times = np.concatenate([[0.0], np.cumsum([s.length / s.component.wave_speed for s in segs])])
    t = float(np.interp(osc.distance_from_bit, edges, times)) + 1.0 / (4.0 * osc.frequency)
    return float(np.interp(t, times, edges))


def with_tool_added(case, i: int) -> tuple[dict, int, float]:
    """(document, new index, distance m): the case with a copy of tool `i` a quarter wavelength above it (further
    quarter wavelengths up while it would overlap another tool), appended to the `oscillators` list (a one-tool
    case becomes a list of two). The engine refuses it (an InputError) when it does not fit below surface."""
    doc = copy.deepcopy(case.document)
    tools = doc.pop("oscillators", None) or [dict(doc.pop("oscillator"))]
    new = dict(tools[i])
    distance = quarter_wave_above(case, i)
    step = distance - case.oscillators[i].distance_from_bit

    def overlaps(d):
        top = d + case.oscillators[i].length
        return any(d < o.distance_from_bit + o.length and o.distance_from_bit < top for o in case.oscillators)
    for _ in range(8):
        if not overlaps(distance):
            break
        distance += step
    distance = round(distance, 1)  # a distance a driller writes down (0.1 m)
    new["distance_from_bit"] = distance
    new.setdefault("phase", 0.0)
    tools.append(new)
    doc["oscillators"] = tools
    return doc, len(tools) - 1, distance


def with_tool_removed(case, i: int) -> dict:
    """The case's document without tool `i` (the pipe it replaced back in place); one tool left goes back to the
    one-tool `oscillator` block (its phase dropped: one tool has no other to be in phase with)."""
    doc = case.without_tool(i)
    if len(doc.get("oscillators", [])) == 1:
        (rest,) = doc.pop("oscillators")
        doc["oscillator"] = {k: v for k, v in rest.items() if k != "phase"}
    return doc


def for_run(case, specs) -> tuple[list, object]:
    """Sweep specs [(name, input key, SI values, series)] as the engine runs them on `case`, and
    asked(name, Sweep) -> the Sweep under the input's key again (the views and exports name it so).

    With several tools a tool input's key (the swept one and the series') is the lowest tool's (`run_key`), and
    a placement value that puts it over another tool is left out, the Sweep's notes saying which (the engine
    refuses such a case)."""
    from dataclasses import replace

    from engine.errors import InputError

    if not several(case):
        return list(specs), lambda name, sweep: sweep
    out, left = [], {}
    for name, key, values, series in specs:
        engine_key = run_key(case, key)
        kept = list(values)
        if key == PREFIX + "distance_from_bit":
            kept = []
            for v in values:
                try:
                    case.with_value(engine_key, v)
                    kept.append(v)
                except InputError:
                    left.setdefault(name, []).append(v)
            if not kept:
                raise InputError(f"placement sweep: every distance puts {word(lowest(case))} over another tool")
        out.append((name, engine_key, kept, None if series is None else (run_key(case, series[0]), series[1])))
    asked_keys = {name: (key, None if series is None else series[0]) for name, key, _, series in specs}

    def asked(name, sweep):
        notes = sweep.notes
        if name in left:
            gone = ", ".join(f"{v:g} m" for v in left[name])
            notes = notes + (f"{word(lowest(case))} at {gone} would overlap another tool: left out of the sweep",)
        key, series_key = asked_keys[name]
        return replace(sweep, key=key, series_key=series_key, notes=notes)
    return out, asked


def frame(session):
    """One row per tool of the session's case, in display units (the report's tool table): its name and catalogue
    tool, distance from the bit, MD and inclination of its lower end, force, frequency, mean pressure drop (the
    pressure budget's term: the catalogue's figure, or its typical one) and what it adds over the set without it
    (the last Run's `Session.shares`, when it was made for these inputs; '' otherwise)."""
    import pandas as pd

    from dashboard.budget import of as budget_of
    from engine.errors import InputError

    case, system = session.case, session.units
    try:
        drops = [t.pressure for t in budget_of(case).terms if t.kind == "tool"]
    except InputError:
        drops = []
    shares = getattr(session, "shares", None)
    fresh = (shares is not None and len(shares.without) == count(case) > 1
             and not session.is_stale("shares") and "shares" in session.result_cases)
    traj = session.trajectory
    rows = []
    for i, (osc, t) in enumerate(zip(case.oscillators, case.tools)):
        md = case.bit_depth - osc.distance_from_bit
        inc = float(np.interp(md, traj.md, traj.inc_deg)) if traj is not None else float("nan")
        drop = t.mean_pressure_drop if t.mean_pressure_drop is not None else (drops[i] if i < len(drops) else None)
        adds = ""
        if fresh:
            from dashboard.sentences import pm
            adds = pm(shares.adds(i), shares.adds_error(i), "force", system)
        rows.append({"tool": (f"Tool {i + 1}" + (f" ({position_word(case, i)})" if count(case) > 1 else "")),
                     "catalogue": t.catalogue_name or "as given (no catalogue tool)",
                     U.with_unit("distance from bit", "length", system): U.shown(osc.distance_from_bit, "length",
                                                                                 system).split()[0],
                     U.with_unit("MD", "length", system): U.shown(md, "length", system).split()[0],
                     "inclination (deg)": f"{inc:.1f}",
                     U.with_unit("force", "force", system): U.shown(t.force_amplitude, "force", system).split()[0],
                     "frequency (Hz)": U.shown(t.frequency, "frequency", system).split()[0],
                     U.with_unit("mean pressure drop", "pump_pressure", system):
                         "" if drop is None else U.shown(drop, "pump_pressure", system).split()[0],
                     "adds (over the set without it)": adds})
    return pd.DataFrame(rows)


def marks(case, along: str = "distance"):
    """Where the plots mark the tools: `along` 'distance' (m from the bit) or 'md' (m of measured depth). One
    tool: its value (a float, as before several tools); several: a list, one per tool in the case's order; no
    tool: None."""
    values = [o.distance_from_bit if along == "distance" else case.bit_depth - o.distance_from_bit
              for o in case.oscillators]
    return None if not values else values[0] if len(values) == 1 else values


def shares_lines(shares, case, system: str) -> list[str]:
    """What each tool of a set adds over the set without it, one line per tool in the driller's words:
    'Tool 2 (upper), 276 m from the bit: adds 1.77 ± 0.02 kN'. [] for None or one tool."""
    from dashboard.sentences import pm

    if shares is None or len(shares.without) < 2 or len(case.oscillators) != len(shares.without):
        return []
    return [f"{name(case, i, system)}: adds {pm(shares.adds(i), shares.adds_error(i), 'force', system)}"
            for i in range(len(shares.without))]

