"""Sentences for the user built from the engine's numbers, in the session's display units.

The engine's `recommendation["reason"]` is worded in SI; the dashboard words the same facts itself from the
recommendation's numbers (distance_m, detf_N, detf_err_N, plateau_min_N, window_m, peak_*), so field units
show klbf and ft.
"""
from __future__ import annotations

import math

from dashboard import units as U


def pm(value_si: float, err_si: float, dim: str, system: str) -> str:
    """'7.74 ± 0.003 klbf': the value with 2 decimals, the error with enough (significant) digits to be
    non-zero (an error of 0.0031 is not '0.00')."""
    v, e = U.to_display(value_si, dim, system), U.to_display(err_si, dim, system)
    return f"{v:.2f} ± {err_text(e)} {U.label(dim, system)}".rstrip()


def err_text(e: float) -> str:
    if not math.isfinite(e):
        return "?"
    if e == 0 or abs(e) >= 0.005:
        return f"{e:.2f}"
    decimals = -int(math.floor(math.log10(abs(e))))  # one significant digit
    return f"{e:.{decimals}f}"


def q(value_si: float, dim: str, system: str, fmt: str = ".2f") -> str:
    """A value with its display unit: q(47540, 'force', 'field') -> '10.69 klbf'."""
    return f"{U.to_display(value_si, dim, system):{fmt}} {U.label(dim, system)}".rstrip()


def series_text(sweep, system: str, value=None) -> str:
    """'Shock-tool stiffness 20 MN/m' for the series value `value` (default: the first, which the
    recommendation uses); '' for a sweep without series."""
    from dashboard.state import QUANTITIES

    if sweep is None or sweep.series_key is None or "series" not in sweep.table:
        return ""
    text, dim, _ = QUANTITIES[sweep.series_key]
    v = float(sweep.table["series"].iloc[0]) if value is None else float(value)
    return f"{text} {U.to_display(v, dim, system):.4g} {U.label(dim, system)}".strip()


def recommendation(rec: dict, system: str, sweep=None) -> tuple[str, str]:
    """(headline, explanation) of a placement recommendation, in display units."""
    L, F = "length", "force"
    head = f"Recommended placement: {q(rec['distance_m'], L, system, '.0f')} from the bit"
    ser = series_text(sweep, system)
    if ser:
        head += f" (for {ser}, the first curve)"
    text = (f"DETF {pm(rec['detf_N'], rec['detf_err_N'], F, system)}, and no less than "
            f"{q(rec['plateau_min_N'], F, system)} within ±{q(rec['window_m'], L, system, '.0f')}, so small shifts "
            f"of the peaks by BHA parts cost little; placing the tool further up gains at most "
            f"{q(rec.get('gain_further_up_N', 0.0), F, system)}.")
    if "peak_distance_m" in rec and abs(rec["peak_distance_m"] - rec["distance_m"]) > 1e-9:
        text += (f" The highest single value, {q(rec['peak_detf_N'], F, system)} at "
                 f"{q(rec['peak_distance_m'], L, system, '.0f')}, falls to {q(rec['peak_window_min_N'], F, system)} "
                 f"within ±{q(rec['window_m'], L, system, '.0f')}.")
    lim = rec.get("min_distance_m")
    if lim is not None:
        text += f" Placements closer than {q(lim, L, system, '.0f')} to the bit are excluded (MWD interference)."
    return head, text


def detf_line(detf, case, system: str) -> str:
    """'DETF at 201 m: 12.34 ± 0.05 kN (mean WOB 94.4 kN with the tool, 60.0 kN without)'."""
    F = "force"
    return (f"**DETF at {q(case.oscillator.distance_from_bit, 'length', system, '.0f')}:** "
            f"{pm(detf.value, detf.error, F, system)} (mean WOB {q(detf.tool.mean_wob, F, system, '.1f')} with "
            f"the tool, {q(detf.baseline.mean_wob, F, system, '.1f')} without)")
