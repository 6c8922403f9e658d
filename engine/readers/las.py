"""LAS 2.0 survey files, read by lasio: the curves for measured depth, inclination and azimuth, their units (a
curve's own, else the ~Well STRT unit for depth) and the ~ASCII data lines they came from.

LAS 3.0 keeps surveys in sections lasio does not read, so it is refused with a hint. A file here has curves with
their own units and NULL values rather than a header row, so it gives `stations.Stations` directly instead of a
`tables.Table`. The ~ASCII lines are counted (bounded by MAX_SURVEY_STATIONS) before lasio parses them.
"""
from __future__ import annotations

import io
import math
import re

import numpy as np

from engine.errors import InputError
from engine.limits import check_survey_stations
from engine.readers.stations import Stations, choose_columns, match_columns
from engine.readers.tables import check_text_lines, unit_of_kind

_LAS3_VERSION = re.compile(r"^\s*VERS\s*\.\s*3(\.\d*)?\s*:", re.IGNORECASE | re.MULTILINE)
_LAS_WRAPPED = re.compile(r"^[ \t]*WRAP[ \t]*\.[ \t]*YES", re.IGNORECASE | re.MULTILINE)


def read_las(text: str, notes: list[str]) -> Stations:
    """The survey stations of a LAS file's text, in its units; notes the curves used."""
    import lasio

    lines = check_text_lines(re.split(r"\r\n|\r|\n", text))
    # LAS 3.0 keeps surveys in their own sections (~Inclinometry_Definition / _Data) that lasio does not
    # read; it would fail on an unrelated section's line instead. Say what to do.
    if _LAS3_VERSION.search(text.split("~W", 1)[0] if "~W" in text else text[:2000]):
        raise InputError("LAS 3 survey sections are not supported; export LAS 2 or CSV")
    # 1-based line numbers of the ~A data lines (one line per station unless WRAP is YES), counted before
    # lasio parses them.
    a_start = next((i for i, l in enumerate(lines) if l.lstrip().upper().startswith("~A")),
                   None)
    data_lines = [] if a_start is None else [
        i + 1 for i in range(a_start + 1, len(lines))
        if lines[i].strip() and not lines[i].lstrip().startswith("#")]
    if not _LAS_WRAPPED.search(text.split("~A", 1)[0]):  # wrapped: a station spans lines, counted below
        check_survey_stations(len(data_lines), "LAS ~ASCII section")
    try:
        las = lasio.read(io.StringIO(text))
    except Exception as exc:  # lasio raises many kinds for a malformed file
        raise InputError(f"LAS survey file could not be read: {exc}") from None
    curves = list(las.curves)
    mnemonics = [re.sub(r":\d+$", "", c.mnemonic) for c in curves]  # lasio renames dupes X:1
    found = match_columns(mnemonics)
    if not (found.md or found.md_fallback):
        raise InputError("LAS ~Curve section: no curve for measured depth found; expected "
                         "a mnemonic such as 'DEPT', 'MD' or 'DMEA'")
    if not found.inc:
        raise InputError("LAS ~Curve section: no curve for inclination found; expected "
                         "a mnemonic such as 'INC', 'INCL' or 'DEVI'")
    md_col, inc_col, azi_col = choose_columns(found, "LAS ~Curve section", [])
    notes.append(f"LAS curves used: MD '{mnemonics[md_col.index]}', inclination "
                 f"'{mnemonics[inc_col.index]}', azimuth '{mnemonics[azi_col.index]}'")

    n_rows = len(curves[0].data) if curves else 0
    check_survey_stations(n_rows, "LAS ~ASCII section")
    wrapped = str(las.well["WRAP"].value).strip().upper() == "YES" if "WRAP" in las.well else False
    if wrapped or len(data_lines) != n_rows:
        data_lines = []

    def where(i: int) -> str:
        return f"survey line {data_lines[i]}" if data_lines else f"LAS data row {i + 1}"

    values = []
    for col, role in zip((md_col, inc_col, azi_col), ("measured depth", "inclination",
                                                       "azimuth")):
        curve = curves[col.index]
        out = []
        for i, v in enumerate(np.asarray(curve.data, dtype=object)):
            try:
                number = float(v)
            except (TypeError, ValueError):
                number = math.nan
            if not math.isfinite(number):
                # lasio turns the NULL value (e.g. -999.25) into NaN
                problem = ("is missing (LAS NULL value)" if isinstance(v, float)
                           else f"'{v}' is not a number")
                raise InputError(f"{where(i)}: {role} {problem} (LAS curve '{curve.mnemonic}')")
            out.append(number)
        values.append(out)
    if n_rows < 2:
        raise InputError(f"LAS ~ASCII section has {n_rows} data row(s); at least two survey "
                         f"stations are needed")

    md_curve = curves[md_col.index]
    md_unit = md_unit_source = None
    if md_curve.unit.strip():
        md_unit = unit_of_kind(md_curve.unit.strip(), f"LAS curve '{md_curve.mnemonic}'",
                               "length")
        md_unit_source = f"LAS curve '{md_curve.mnemonic}' unit"
    elif "STRT" in las.well and str(las.well["STRT"].unit).strip():
        md_unit = unit_of_kind(las.well["STRT"].unit.strip(), "LAS ~Well STRT", "length")
        md_unit_source = "LAS ~Well STRT unit"
    angle_units = []
    for col in (inc_col, azi_col):
        unit = curves[col.index].unit.strip()
        angle_units.append(unit_of_kind(unit, f"LAS curve '{curves[col.index].mnemonic}'",
                                        "angle") if unit else "deg")
    return Stations(values[0], values[1], values[2], md_unit, md_unit_source or "",
                    angle_units[0], angle_units[1])
