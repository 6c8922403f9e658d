"""Read a rig's measured hookloads (CSV/TSV/TXT or XLSX): bit depth, hookload and mode per row.

The header is found within the first rows like the survey reader does (title blocks above it are skipped)
and units are read from it: `Bit Depth (ft)`, `Hookload [klbf]`, `Mode`. A depth without a unit is taken as
metres (noted); a hookload without a unit is refused (klbf, kN and tonnes are all common on rigs, and a
wrong guess is a factor of 4.4 or 10). Modes: pickup (PU, POOH, up), slackoff (SO, RIH, down), rotating
(ROT, ROB, rotating off bottom). Every bad row is refused naming its line (text) or row (sheet), the column
and the reason; blank lines are skipped. Output SI: m and N.

The work per file is bounded like the survey reader's (`tables.check_text_lines`, `excel.workbook_sheets`): lines
and line length, a workbook's unzipped size and cells, and at most `MAX_HOOKLOAD_POINTS` data rows, counted
before any number is parsed.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

from pathlib import Path

import numpy as np

from engine.errors import InputError
from engine.limits import MAX_HOOKLOAD_POINTS
from engine.readers.excel import workbook_sheets
from engine.readers.tables import (BRACKETED, HEADER_SCAN_LINES, LENGTH_TO_M, MAX_HEADER_CHARS, check_text_lines,
                                   decode, length_unit, load_bytes, norm_unit, text_to_float, uses_decimal_comma)
from engine.readers.text import split_line
from engine.units import to_si

_DEPTH_NAMES = {"bitdepth", "bitmd", "bitdepthmd", "bitmeasureddepth", "md", "measureddepth", "depth", "bitpos",
                "bitposition"}
_LOAD_NAMES = {"hookload", "hkld", "hookld", "hl", "hookloadweight", "weight", "load", "stringweight"}
_MODE_NAMES = {"mode", "operation", "activity", "op", "state", "rigstate", "trip", "direction"}
_MODE_WORDS = {
    "pickup": "pickup", "pu": "pickup", "pooh": "pickup", "up": "pickup", "tripout": "pickup", "pick": "pickup",
    "slackoff": "slackoff", "so": "slackoff", "rih": "slackoff", "down": "slackoff", "tripin": "slackoff",
    "slack": "slackoff",
    "rotating": "rotating", "rot": "rotating", "rob": "rotating", "rotate": "rotating",
    "rotatingoffbottom": "rotating", "freerotating": "rotating", "fr": "rotating", "rotation": "rotating",
}
# Rig hookload displays in metric tonnes mean tonne-force.
_TONNES = {"t", "ton", "tons", "tonne", "tonnes", "mt"}


@dataclass(frozen=True)
class Measured:
    """Measured hookloads: bit_depth (m), hookload (N), mode ('pickup'|'slackoff'|'rotating') and the file's
    line/row number of each point (for messages), plus notes on what was found or assumed."""

    bit_depth: np.ndarray
    hookload: np.ndarray
    mode: tuple[str, ...]
    rows: tuple[int, ...]
    notes: tuple[str, ...] = field(default=())

    def __len__(self):
        return len(self.bit_depth)


def _name_and_unit(cell) -> tuple[str, str | None]:
    text = "" if cell is None else str(cell)
    m = BRACKETED.search(text)
    unit = m.group(1).strip() if m else None
    name = norm_unit(BRACKETED.sub("", text))
    return name, unit or None


def _header(cells):
    """Column indices (depth, load, mode) and units if `cells` is a header row, else None."""
    found = {}
    for i, cell in enumerate(cells):
        if len(str(cell)) > MAX_HEADER_CHARS:  # not a column name (and the bracket regex is quadratic in it)
            continue
        name, unit = _name_and_unit(cell)
        for role, names in (("depth", _DEPTH_NAMES), ("load", _LOAD_NAMES), ("mode", _MODE_NAMES)):
            if role not in found and name in names:
                found[role] = (i, unit, str(cell).strip())
    return found if len(found) == 3 else None


def _force_factor(unit: str | None, column: str) -> float:
    if unit is None:
        raise InputError(f"hookload column '{column}': no unit in the header; write it there, e.g. "
                         f"'Hookload (klbf)', 'Hookload [kN]' or 'Hookload (t)'")
    if norm_unit(unit) in _TONNES:
        return 9806.65
    return to_si(f"1 {unit}", "force", f"hookload column '{column}' unit")


def _depth_factor(unit: str | None, column: str, notes: list[str]) -> float:
    if unit is None:
        notes.append(f"depth column '{column}' has no unit: metres assumed")
        return 1.0
    key = length_unit(unit)
    if key is None:
        raise InputError(f"depth column '{column}': unit '{unit}' is not m, ft or usft")
    return LENGTH_TO_M[key]


def _rows_of(data: bytes, name: str | None):
    """(where-word, [(number, cells)]) of the file's rows: text lines or the first sheet's rows."""
    if data.startswith(b"PK\x03\x04"):
        sheets = workbook_sheets(data, "measured-hookload")
        try:
            title, rows = next(sheets, (None, None))
        finally:
            sheets.close()  # the workbook is closed with its generator
        if title is None:
            raise InputError("measured-hookload spreadsheet has no worksheet")
        return f"row (sheet '{title}')", rows
    lines = check_text_lines(re.split(r"\r\n|\r|\n", decode(data)), "measured-hookload")
    # Counted before any line is split: at most HEADER_SCAN_LINES of them are above the header.
    filled = sum(1 for line in lines if line)
    if filled > MAX_HOOKLOAD_POINTS + HEADER_SCAN_LINES:
        raise InputError(f"measured-hookload file has {filled:,} non-blank lines, so more than "
                         f"{MAX_HOOKLOAD_POINTS:,} data rows; the limit is {MAX_HOOKLOAD_POINTS:,}")
    delimiter = None
    for line in lines[:HEADER_SCAN_LINES]:
        for d in ("\t", ";", ","):
            if d in line and _header(split_line(line, d)):
                delimiter = d
                break
        if delimiter:
            break
    return "line", [(i + 1, split_line(line, delimiter)) for i, line in enumerate(lines)]


def read_measured(source, filename: str | None = None) -> Measured:
    """Read a measured-hookload file (path, or bytes of an upload with its filename) into SI."""
    if isinstance(source, (str, os.PathLike)) and not Path(source).is_file():
        raise InputError(f"measured-hookload file '{source}' not found")
    data, name = load_bytes(source, filename)
    if not data.strip():
        raise InputError("measured-hookload file is empty")
    word, rows = _rows_of(data, name)
    start = next((k for k, (_, cells) in enumerate(rows[:HEADER_SCAN_LINES]) if _header(cells)), None)
    if start is None:
        raise InputError(f"measured-hookload file: no header with bit depth, hookload and mode columns in the "
                         f"first {HEADER_SCAN_LINES} {word.split()[0]}s (e.g. 'Bit Depth (m), Hookload (kN), Mode')")
    cols = _header(rows[start][1])
    header_at = f"line {rows[start][0]}" if word == "line" else f"row {rows[start][0]}{word[3:]}"
    notes = [f"header on {header_at}"]
    (di, du, dname), (li, lu, lname), (mi, _, mname) = cols["depth"], cols["load"], cols["mode"]
    f_depth = _depth_factor(du, dname, notes)
    f_load = _force_factor(lu, lname)
    body = [(n, c) for n, c in rows[start + 1:] if any(x is not None and str(x).strip() for x in c)]
    if len(body) > MAX_HOOKLOAD_POINTS:  # before any number is parsed
        raise InputError(f"measured-hookload file: {len(body):,} data rows below the header on {header_at}; "
                         f"the limit is {MAX_HOOKLOAD_POINTS:,}")
    comma = uses_decimal_comma([str(c[k]) for _, c in body for k in (di, li) if k < len(c) and isinstance(c[k], str)])
    depth, load, mode, where = [], [], [], []
    for n, cells in body:
        at = f"measured-hookload line {n}" if word == "line" else f"measured-hookload row {n}{word[3:]}"

        def number(k, column):
            v = cells[k] if k < len(cells) else None
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                x = float(v)
            else:
                x, _ = text_to_float(str(v or ""), comma)
            if x is None or not np.isfinite(x):
                raise InputError(f"{at}, column '{column}': {v!r} is not a number")
            return x

        d, h = number(di, dname) * f_depth, number(li, lname) * f_load
        raw_mode = cells[mi] if mi < len(cells) else None
        m = _MODE_WORDS.get(norm_unit(raw_mode or ""))
        if m is None:
            raise InputError(f"{at}, column '{mname}': mode {raw_mode!r} is not pickup, slackoff or rotating")
        if not d > 0:
            raise InputError(f"{at}, column '{dname}': bit depth must be positive")
        if h < 0:
            raise InputError(f"{at}, column '{lname}': hookload must not be negative")
        depth.append(d), load.append(h), mode.append(m), where.append(n)
    if not depth:
        raise InputError("measured-hookload file: no data rows below the header")
    return Measured(np.array(depth), np.array(load), tuple(mode), tuple(where), tuple(notes))
