"""The MWD beside the tool: does the oscillator's pressure pulse share the telemetry's frequencies, and how
close to the bit may the tool go.

A mud-pulse MWD sends its data as pressure pulses up the same mud column the oscillator pulses; the surface
decoder looks in its band, so a tool whose pulse frequency, or one of its harmonics, falls in that band
disturbs it. The oscillator's pulse is periodic but not a sine (the valve opens and shuts), so its spectrum has
harmonics n·f; `mwd.harmonics` (default 3: f, 2f, 3f, our choice, not a published rule) says how many are
checked. The band is `mwd.pulse_frequency_band` [low, high] Hz, or from `mwd.pulse_width` w: (0, 1/w], the
main lobe of a rectangular pulse's spectrum (its first zero is at 1/w), an approximation.

The placement limit: the tool at least `mwd.placement_limit` from the bit (default 75 m, the study's advice
against MWD interference: Zhong et al. 2023, Sound & Vibration 57, 15-27; a typical figure, not a rule).
When `mwd.distance_from_bit` is given a tool at or below the MWD is a warning too. Every tool of the case
(`case.oscillators`) is checked, each by its own frequency and place. All values SI (m, Hz, s).
"""
from __future__ import annotations

from engine.case.schema import SCHEMA

DEFAULT_PLACEMENT_LIMIT = SCHEMA["mwd"]["placement_limit"][1]  # 75 m, typical (module docstring)
DEFAULT_HARMONICS = SCHEMA["mwd"]["harmonics"][1]  # f, 2f, 3f


def _mwd(case) -> dict:
    """The case's `mwd` section as given (SI), {} when it has none."""
    return dict(case.document.get("mwd") or {})


def placement_limit(case) -> tuple[float, str]:
    """The nearest the tool may sit to the bit (m) and where the figure comes from."""
    given = _mwd(case).get("placement_limit")
    if given is not None:
        return float(given), "case file (mwd.placement_limit)"
    return DEFAULT_PLACEMENT_LIMIT, "typical: the study's 75 m from the bit (MWD interference)"


def telemetry_band(case) -> tuple[float, float, str] | None:
    """The MWD's telemetry band (low, high Hz) and how it was found, None when the case gives neither a band
    nor a pulse width."""
    mwd = _mwd(case)
    if mwd.get("pulse_frequency_band") is not None:
        low, high = mwd["pulse_frequency_band"]
        return float(low), float(high), "mwd.pulse_frequency_band"
    if mwd.get("pulse_width") is not None:
        return 0.0, 1.0 / mwd["pulse_width"], f"(0, 1/w] from mwd.pulse_width {mwd['pulse_width']:g} s"
    return None


def in_band(frequency: float, band: tuple[float, float], harmonics: int = DEFAULT_HARMONICS) -> list[int]:
    """The harmonic orders n (1 = the tool's own frequency) for which n·frequency (Hz) lies in band (inclusive)."""
    low, high = band
    return [n for n in range(1, harmonics + 1) if low <= n * frequency <= high]


def tool_frequencies(case, flow_rate: float | None = None) -> list[float]:
    """Each tool's pulse frequency (Hz) in `case.oscillators`' order, at the case's flow rate or at `flow_rate`
    (m³/s): a frequency that follows the flow (from the tool's hydraulics) scales with it, a given one stays."""
    out = []
    for osc, tool in zip(case.oscillators, case.tools):
        f = osc.frequency
        derived = tool.sources.get("frequency", "").startswith("hydraulics")
        if flow_rate is not None and derived and tool.flow_rate:
            f *= flow_rate / tool.flow_rate
        out.append(f)
    return out


def mwd_warnings(case, frequency: float | None = None, flow_rate: float | None = None) -> list[str]:
    """Sentences, for every tool of the case, when its frequency (Hz) or harmonics fall in the MWD's band,
    when it sits closer to the bit than the placement limit, and when it sits at or below the MWD.

    Frequencies are the case's (`tool_frequencies`, at `flow_rate` m³/s when given); `frequency` (Hz) overrides
    the lowest tool's (the one-tool form's argument). One tool is named 'the tool' / 'oscillator', several
    by their case-file names ('oscillators[1]')."""
    if not case.oscillators:
        return []
    freqs = tool_frequencies(case, flow_rate)
    lowest = min(range(len(case.oscillators)), key=lambda i: case.oscillators[i].distance_from_bit)
    if frequency is not None:
        freqs[lowest] = frequency
    band = telemetry_band(case)
    harmonics = int(_mwd(case).get("harmonics", DEFAULT_HARMONICS))
    limit, source = placement_limit(case)
    at = _mwd(case).get("distance_from_bit")
    one = len(case.oscillators) == 1
    out = []
    for i, (osc, f) in enumerate(zip(case.oscillators, freqs)):
        label = case.tool_label(i)
        hits = in_band(f, band[:2], harmonics) if band is not None else []
        if hits:
            which = ", ".join(f"{n * f:.3g} Hz" + (" (the tool's frequency)" if n == 1 else f" (harmonic {n})")
                              for n in hits)
            whose = "the tool's pulses" if one else f"{label}'s pulses"
            out.append(f"{whose} at {which} fall in the MWD's telemetry band {band[0]:g}–{band[1]:g} Hz "
                       f"({band[2]}): the MWD's signal may not decode")
        d = osc.distance_from_bit
        if d < limit:
            out.append(f"{label}.distance_from_bit {d:g} m is closer to the bit than the placement limit {limit:g} m "
                       f"near the MWD ({source})")
        if at is not None and d <= at:
            out.append(f"{label}.distance_from_bit {d:g} m puts the tool at or below the MWD "
                       f"(mwd.distance_from_bit {at:g} m)")
    return out
