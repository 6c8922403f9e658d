"""Sentences and numbers for the user, in the session's display units: a value with its error ('7.74 ± 0.003
klbf'), the DETF line of the results, a placement recommendation, and numbers for tables ('13,563').

The engine's `recommendation["reason"]` is worded in SI; the recommendation in the session's units comes from
`engine.wording` (shared with the CLI's --units field), from the recommendation's numbers.
"""
from __future__ import annotations

import re

from dashboard import units as U
from dashboard.quantities import LIST_INPUTS, QUANTITIES
from engine import wording as engine_wording
from engine.wording import err_text, number


def pm(value_si: float, err_si: float, dim: str, system: str) -> str:
    """'7.74 ± 0.003 klbf': the value with 2 decimals, the error with enough (significant) digits to be
    non-zero (an error of 0.0031 is not '0.00')."""
    v, e = U.to_display(value_si, dim, system), U.to_display(err_si, dim, system)
    return f"{number(v)} ± {err_text(e)} {U.label(dim, system)}".rstrip()


def q(value_si: float, dim: str, system: str, fmt: str = ".2f") -> str:
    """A value with its display unit: q(47540, 'force', 'field') -> '10.69 klbf' (no '-0.00')."""
    decimals = int(fmt.strip(".f") or 0)
    return f"{number(U.to_display(value_si, dim, system), decimals)} {U.label(dim, system)}".rstrip()


def series_text(sweep, system: str, value=None) -> str:
    """'Shock-tool stiffness 20 MN/m' for the series value `value` (default: the first, which the
    recommendation uses); '' for a sweep without series."""
    if sweep is None or sweep.series_key is None or "series" not in sweep.table:
        return ""
    text, dim, _ = QUANTITIES[sweep.series_key]
    v = float(sweep.table["series"].iloc[0]) if value is None else float(value)
    return f"{text} {U.shown(v, dim, system)}".strip()


def recommendation(rec: dict, system: str, sweep=None) -> tuple[str, str]:
    """(headline, explanation) of a placement recommendation, in display units (the engine's wording, which
    the CLI's --units field uses too)."""
    return engine_wording.recommendation(rec, system, series_text(sweep, system))


def detf_line(detf, case, system: str) -> str:
    """'DETF at 201 m: 12.34 ± 0.05 kN (mean WOB 94.4 kN with the tool, 60.0 kN without)'; with several tools
    'DETF of the 2 tools (201 m and 276 m from the bit): ... (mean WOB ... with the tools, ... with none)'."""
    F = "force"
    if len(case.oscillators) > 1:
        at = " and ".join(q(o.distance_from_bit, "length", system, ".0f") for o in case.oscillators)
        return (f"**DETF of the {len(case.oscillators)} tools ({at} from the bit):** "
                f"{pm(detf.value, detf.error, F, system)} (mean WOB {q(detf.tool.mean_wob, F, system, '.1f')} "
                f"with the tools, {q(detf.baseline.mean_wob, F, system, '.1f')} with none)")
    return (f"**DETF at {q(case.oscillator.distance_from_bit, 'length', system, '.0f')}:** "
            f"{pm(detf.value, detf.error, F, system)} (mean WOB {q(detf.tool.mean_wob, F, system, '.1f')} with "
            f"the tool, {q(detf.baseline.mean_wob, F, system, '.1f')} without)")


def human(v: float) -> str:
    """A number for a table or a sentence: thousands separated, decimals by size (13,563 ft, 201.2 m,
    4.276 in, 0.35), never an exponent or '-0'."""
    if v is None:
        return ""
    v = float(v)
    a = abs(v)
    if a >= 1000:
        return number(v, 0)
    if a >= 100:
        return number(v, 1)
    if a >= 1 or a == 0:
        return number(v, 2).rstrip("0").rstrip(".") if a != 0 else "0"
    return number(v, 4).rstrip("0").rstrip(".") or "0"


def shown_value(v, dim: str, system: str, key: str = "") -> str:
    """An input's value as a box shows it, with its unit: '16 klbf', 'from mud' for a blank that means so,
    'rock' for a choice."""
    if v is None:
        return "blank"
    if isinstance(v, (bool, str)):
        return str(v).lower()
    if dim == "count":
        return f"{int(v)}"
    return U.shown(v, dim, system)


_KEY = re.compile(r"\b(bit_depth|[a-z]+\.[a-z_]+)\b(?::)?")
# A tool of a list, as the engine names it ('oscillators[1].distance_from_bit', 'oscillators.1.frequency',
# 'oscillators[0] at 201 m') and the driller says it (tool 2: its number in the case's list, from 1).
_TOOL_KEY = re.compile(r"\boscillators(?:\[(\d+)\]|\.(\d+))\.([a-z_]+)\b(:?)")
_TOOL = re.compile(r"\boscillators\[(\d+)\]")
_EXCEPTION = re.compile(r"\s*\(([A-Z][A-Za-z]*(?:Error|Exception|Warning))\)")


def _tool_key(m) -> str:
    i = int(m.group(1) or m.group(2))
    k = f"oscillator.{m.group(3)}"
    label = QUANTITIES[k][0] if k in QUANTITIES else m.group(3).replace("_", " ")
    return f"{label} of tool {i + 1}" + m.group(4)


def tool_words(text: str) -> str:
    """The tools of a list as the driller names them, and nothing else changed: 'oscillators[1].frequency: ' ->
    'Frequency of tool 2: ', 'oscillators[0] at 201 m' -> 'tool 1 at 201 m'."""
    return _TOOL.sub(lambda m: f"tool {int(m.group(1)) + 1}", _TOOL_KEY.sub(_tool_key, text))


def for_driller(text: str) -> str:
    """A message in the driller's words: the case's internal keys ('oscillator.force_amplitude: ') become
    the inputs' labels ('Force amplitude: '), a tool of a list its number ('oscillators[1].frequency: ' ->
    'Frequency of tool 2: ', 'oscillators[0] at 201 m' -> 'tool 1 at 201 m'), and an exception's class name in brackets ('(UndefinedUnitError)')
    what to type instead. (The String tab words 'string[2].od' as its table's row and column itself.)"""
    def key(m):
        k = m.group(1)
        label = QUANTITIES[k][0] if k in QUANTITIES else LIST_INPUTS[k][0] if k in LIST_INPUTS else None
        if label is None:
            return m.group(0)
        return label + (":" if m.group(0).endswith(":") else "")

    def exception(m):
        if "Unit" in m.group(1):
            return ": not a unit known here (type a number in the box's unit, or e.g. '20 kN', '13.5 klbf')"
        return ""

    return _EXCEPTION.sub(exception, _KEY.sub(key, tool_words(text)))


def recommended_words(case, rec: dict, system: str) -> dict | None:
    """The recommended placement as a driller sets it (`engine.study.placement_words` for the tool moved
    there, in `system` units), with `snapped_m`: the distance from the bit of the connection nearest to it
    (where the tool goes in), and its words. None if the tool cannot sit there in this string."""
    from engine import study
    from engine.errors import InputError

    key = study.placement_key(case)  # with several tools, the lowest tool's distance (the sweep moved it)
    try:
        moved = case.with_values({key: float(rec["distance_m"])})
        words = study.placement_words(moved, system)
        snapped_m = words["distance_from_bit_m"] - words["offset_m"]
        at = study.placement_words(moved.with_values({key: snapped_m}), system)
    except (InputError, KeyError, ValueError):
        return None
    return {**words, "snapped_m": snapped_m, "snapped": at}


def geometry_assumed(settings, oscillator, system: str) -> str:
    """The engine's note on a tool's assumed geometry (`ToolSettings.geometry_note`: case keys, SI) in the
    page's words and units: 'Not given, assumed: Tool length 26.2 ft, Tool OD 6.772 in, … — a typical 6¾"
    oscillator …'. `oscillator`: the tool's engine Oscillator (its values, SI)."""
    from engine.well.hydraulics import GEOMETRY_WHY

    parts = []
    for k in settings.assumed:
        label, dim = QUANTITIES.get(f"oscillator.{k}", ("Shock-tool length", "length"))[:2]
        parts.append(f"{label} {U.shown(getattr(oscillator, k), dim, system)}")
    return "Not given, assumed: " + ", ".join(parts) + " — " + GEOMETRY_WHY
