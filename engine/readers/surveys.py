"""Read directional-survey exports into a `SurveyTable`, and write a plain survey CSV.

Accepted inputs (a path, or the bytes of an uploaded file plus its filename):

* delimited text: CSV (``,``), TSV (tab), semicolon CSV (European exports, possibly with
  decimal commas and ``.`` thousands separators) and whitespace-separated TXT;
* spreadsheets: XLSX/XLSM via openpyxl (legacy binary .xls is refused with a hint);
* LAS 2.0 via lasio (file starts with ``~V`` or has a ``.las`` extension).

Output units: measured depth in metres, inclination and azimuth in degrees, as float64 arrays
of equal length. Feet (0.3048 m) and US survey feet (1200/3937 m) are converted; radians and
gon are converted to degrees. What was found, assumed or converted is listed in
`SurveyTable.notes`.

This module only reads: it does not check the physics of the survey (MD increasing,
inclination range, ...). Every problem with the file raises `engine.errors.InputError` whose
message names the line (text, LAS), or the row and sheet (spreadsheet), and the column.

The work per file is bounded before the numbers are parsed: bytes, lines and line length, a
workbook's unzipped size, XML elements and cells (the MAX_* constants below), and the stations
(`engine.limits.MAX_SURVEY_STATIONS`). The hookload reader shares `check_text_lines` and
`workbook_sheets`.
"""
from __future__ import annotations

import csv
import io
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from engine.errors import InputError
from engine.limits import MAX_SURVEY_STATIONS, check_survey_stations

MAX_SURVEY_BYTES = 5 * 1024 * 1024
HEADER_SCAN_LINES = 60  # the header must be within the first this-many lines / rows
# Bounds on the work per file, checked before any regex or float parsing runs over the text: the number
# regexes backtrack quadratically on a 20 000-digit "number", which held the server for a minute.
MAX_LINE_CHARS = 2000  # characters in one text line (survey exports use well under 200)
MAX_FIELD_CHARS = 40  # characters in one number cell ("-12345.678901234567e+123" is 24)
# A longer cell is not a column name ("Measured Depth (ft RKB)" is 23), so the header search skips it: its
# bracket regexes are quadratic in a cell's length (60 lines of 2 000 '[' above a header took 17 s).
MAX_HEADER_CHARS = 100
MAX_LINES = 200_000  # lines of a text/LAS file, rows of a spreadsheet
MAX_XLSX_UNPACKED = 64 * 1024 * 1024  # bytes of a workbook once unzipped (a zip bomb unpacks to GBs)
# Spreadsheets: the unzipped size alone does not bound openpyxl, which holds a whole row in memory (one row of a
# million empty cells is 5 KB zipped, 350 MB parsed) and pads rows to the sheet's declared <dimension>. So the
# XML is counted before openpyxl reads it, and the rows as read. Survey exports have tens of columns.
MAX_SHEET_COLUMNS = 256  # cells present in one spreadsheet row, and the last column read (IV)
MAX_SHEET_CELLS = 500_000  # cells of a workbook (openpyxl reads 500 000 in about 4 s); 10 000 stations x 50 columns
MAX_XLSX_ELEMENTS = 2_000_000  # XML elements in all parts (a cell is 2 or 3: <c>, <v>; styles, strings on top)

FT_TO_M = 0.3048
USFT_TO_M = 1200.0 / 3937.0
_MD_FACTOR = {"m": 1.0, "ft": FT_TO_M, "usft": USFT_TO_M}
_ANGLE_FACTOR = {"deg": 1.0, "rad": 180.0 / math.pi, "gon": 0.9}
_ANGLE_NAME = {"deg": "degrees", "rad": "radians", "gon": "gon"}


@dataclass(frozen=True)
class SurveyTable:
    """A survey as read from a file.

    md:  measured depth, m (float64)
    inc: inclination, degrees (float64)
    azi: azimuth, degrees (float64), as in the file (true or grid; see `notes`)
    source_md_unit: the MD unit found in (or assumed for) the file: "m", "ft" or "usft"
    notes: human-readable notes on what was detected, assumed or converted
    """

    md: np.ndarray
    inc: np.ndarray
    azi: np.ndarray
    source_md_unit: str
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self):
        arrays = [np.asarray(a, dtype=np.float64) for a in (self.md, self.inc, self.azi)]
        if any(a.ndim != 1 for a in arrays) or len({a.size for a in arrays}) != 1:
            raise ValueError("SurveyTable md, inc and azi must be 1-D arrays of equal length")
        for name, a in zip(("md", "inc", "azi"), arrays):
            object.__setattr__(self, name, a)
        object.__setattr__(self, "notes", tuple(self.notes))


# --------------------------------------------------------------------------------------------
# Vocabulary: column names and units. Names are compared after lower-casing and dropping
# spaces/punctuation ("Measured Depth ( ft )" -> name "measureddepth", unit "ft").

_MD_NAMES = {"md", "measureddepth", "mdepth", "depthmd", "dept", "dmea", "measdepth"}
_MD_FALLBACK_NAMES = {"depth"}  # used only when no clearer MD column exists
_INC_NAMES = {"inc", "incl", "inclination", "angle", "holeangle", "devi", "deviation",
              "inkl", "inklination"}
_AZI_NAMES = {"azi", "azim", "azimuth", "az", "azm", "direction", "dir", "hazi", "azimut"}
# Words that qualify an azimuth ("Azimuth Grid", "Azi (true)"); lower rank is preferred.
_QUALIFIERS = {"true": "true", "tn": "true", "grid": "grid", "gn": "grid",
               "mag": "magnetic", "magnetic": "magnetic", "mn": "magnetic"}
_AZI_RANK = {"true": 0, None: 1, "grid": 2, "magnetic": 3}
# Depth-reference words that may follow a column name ("MD RKB", "MD (RKB)").
_DATUM_WORDS = {"rkb", "kb", "rt", "df", "dfe", "msl", "gl"}

_LENGTH_UNITS = {
    "m": "m", "meter": "m", "meters": "m", "metre": "m", "metres": "m", "mtr": "m", "mtrs": "m",
    "ft": "ft", "feet": "ft", "foot": "ft", "f": "ft", "intlft": "ft", "ftintl": "ft",
    "usft": "usft", "ftus": "usft", "ussft": "usft", "sft": "usft", "usfeet": "usft",
    "ussurveyft": "usft", "ussurveyfeet": "usft", "ussurveyfoot": "usft",
}
_ANGLE_UNITS = {
    "deg": "deg", "degs": "deg", "degree": "deg", "degrees": "deg", "dega": "deg",
    "°": "deg", "º": "deg", "â°": "deg",  # "â°" is "°" from UTF-8 read as cp1252
    "rad": "rad", "rads": "rad", "radian": "rad", "radians": "rad",
    "gon": "gon", "gons": "gon", "grads": "gon", "gradian": "gon", "gradians": "gon",
}
_AMBIGUOUS_UNITS = {"grad"}  # German "Grad" is degrees, English "grad" is gon
_UNSUPPORTED_UNITS = {"km", "cm", "mm", "in", "inch", "inches", "yd", "yard", "yards", "mi"}

_BRACKETED = re.compile(r"[(\[{<]([^)\]}>]*)[)\]}>]")
_WORD = re.compile(r"[a-z0-9]+|[°º]")

# Numbers. _LOOSE_NUMBER decides whether a cell was *meant* as a number (then it must parse);
# _NUMBER is what float() is allowed to see (no "nan", "inf", "1_000").
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_LOOSE_NUMBER = re.compile(r"[+-]?[\d.,\s]*\d[\d.,\s]*(?:[eE][+-]?\d+)?")
_THOUSANDS_COMMA = re.compile(r"[+-]?\d{1,3}(?:[, ]\d{3})+(?:\.\d*)?")  # 1,234.5
_THOUSANDS_DOT = re.compile(r"[+-]?\d{1,3}(?:[. ]\d{3})+(?:,\d*)?")  # 1.234,5
_RULE_LINE = re.compile(r"[\s\-=_*~+|#.,;:]*")  # "-------", "=====", "|---|---|"

_FOOTER_NOTE_CHARS = 40


def _norm_unit(text: str) -> str:
    return re.sub(r"[\s.()\[\]{}_\-]", "", str(text).lower())


def _length_unit(text) -> str | None:
    """'m', 'ft' or 'usft' for a recognised length-unit spelling, else None."""
    return _LENGTH_UNITS.get(_norm_unit(text))


def _angle_unit(text) -> str | None:
    """'deg', 'rad' or 'gon' for a recognised angle-unit spelling, else None."""
    return _ANGLE_UNITS.get(_norm_unit(text))


def _is_unit(text, include_odd=False) -> bool:
    key = _norm_unit(text)
    if key in _LENGTH_UNITS or key in _ANGLE_UNITS:
        return True
    return include_odd and key in (_AMBIGUOUS_UNITS | _UNSUPPORTED_UNITS)


# --------------------------------------------------------------------------------------------
# Header cells and column choice


@dataclass
class _Column:
    index: int  # 0-based position in the row
    text: str  # the header as written
    key: str  # normalised name, e.g. "measureddepth"
    qualifier: str | None  # "true", "grid", "magnetic" or None
    unit: str | None  # unit text from the header, e.g. "ft", "°"; None if none


def _parse_header_cell(index: int, value) -> _Column | None:
    """Split a header cell such as 'Azimuth Grid ( deg )' into name key, qualifier and unit; None if blank or
    longer than MAX_HEADER_CHARS."""
    if value is None or not str(value).strip() or len(str(value)) > MAX_HEADER_CHARS:
        return None
    text = " ".join(str(value).split())
    low = text.lower()
    unit = qualifier = None
    for part in _BRACKETED.findall(low):  # "(ft)", "[deg]", "(grid)", "(ft RKB)"
        if _is_unit(part, include_odd=True):
            unit = part.strip()
            continue
        for word in _WORD.findall(part):
            if word in _QUALIFIERS:
                qualifier = _QUALIFIERS[word]
            elif unit is None and _is_unit(word, include_odd=True):
                unit = word
    words = _WORD.findall(_BRACKETED.sub(" ", low))
    if unit is None and len(words) > 1 and _is_unit(words[-1]):  # "MD ft", "inc_deg"
        unit = words.pop()
    name = []
    for word in words:
        if word in _QUALIFIERS:
            qualifier = _QUALIFIERS[word]
        elif word not in _DATUM_WORDS:
            name.append(word)
    return _Column(index, text, "".join(name), qualifier, unit)


@dataclass
class _Columns:
    md: list[_Column]
    md_fallback: list[_Column]
    inc: list[_Column]
    azi: list[_Column]

    @property
    def is_header(self) -> bool:
        return bool((self.md or self.md_fallback) and self.inc)


def _match_columns(cells) -> _Columns:
    found = _Columns([], [], [], [])
    for i, value in enumerate(cells):
        col = _parse_header_cell(i, value)
        if col is None:
            continue
        if col.key in _MD_NAMES:
            found.md.append(col)
        elif col.key in _MD_FALLBACK_NAMES:
            found.md_fallback.append(col)
        elif col.key in _INC_NAMES:
            found.inc.append(col)
        elif col.key in _AZI_NAMES:
            found.azi.append(col)
    return found


def _choose_columns(found: _Columns, header_where: str, notes: list[str]):
    """Pick the MD, inclination and azimuth columns; note the choice."""
    md_all = found.md + found.md_fallback
    md, inc = md_all[0], found.inc[0]
    if not found.azi:
        raise InputError(f"{header_where}: the header has no azimuth column; expected a header "
                         f"such as 'Azi', 'Azimuth (deg)'")
    azi = min(found.azi, key=lambda c: (_AZI_RANK[c.qualifier], c.index))
    notes.append(f"column '{md.text}' used as measured depth")
    notes.append(f"column '{inc.text}' used as inclination")
    azi_note = f"column '{azi.text}' used as azimuth"
    if azi.qualifier:
        azi_note += f" ({azi.qualifier} north)"
    others = [c.text for c in found.azi if c is not azi]
    if others:
        azi_note += "; ignored " + ", ".join(f"'{t}'" for t in others)
    notes.append(azi_note)
    if azi.qualifier == "magnetic":
        notes.append("azimuth is magnetic: no declination correction applied")
    for extra, role in ((md_all[1:], "measured depth"), (found.inc[1:], "inclination")):
        if extra:
            notes.append(f"ignored further {role} column(s): "
                         + ", ".join(f"'{c.text}'" for c in extra))
    return md, inc, azi


# --------------------------------------------------------------------------------------------
# Numbers


def _is_blank(value) -> bool:
    return value is None or (isinstance(value, str) and not value.strip())


def _looks_numeric(value) -> bool:
    """True if the cell was evidently meant as a number (even a badly written one)."""
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return True
    # Longer cells are never numbers (and _LOOSE_NUMBER backtracks on them): _check_fields refuses them.
    return isinstance(value, str) and len(value) <= 4 * MAX_FIELD_CHARS and \
        bool(_LOOSE_NUMBER.fullmatch(value.strip()))


def _uses_decimal_comma(texts) -> bool:
    """Vote over number strings: do they use ',' as the decimal mark ('12,5', '1.234,5')?

    '1,234' and '1.234' are ambiguous and do not vote; with no evidence the answer is False.
    """
    comma = dot = 0
    for s in texts:
        s = s.strip()
        if "," in s and "." in s:
            if s.rfind(",") > s.rfind("."):
                comma += 1
            else:
                dot += 1
        elif "," in s:
            comma += not _THOUSANDS_COMMA.fullmatch(s)
        elif "." in s:
            dot += not _THOUSANDS_DOT.fullmatch(s)
    return comma > dot


def _text_to_float(text: str, decimal_comma: bool) -> tuple[float | None, bool]:
    """Parse a number string; returns (value or None if not a number, thousands_removed)."""
    s = text.strip().replace("\u00a0", " ").replace("\u202f", " ")
    thousands = False
    if decimal_comma:
        if _THOUSANDS_DOT.fullmatch(s):  # 1.234,5 / 1 234,5
            s, thousands = s.replace(".", "").replace(" ", ""), "." in s or " " in s
        s = s.replace(",", ".")
    elif _THOUSANDS_COMMA.fullmatch(s):  # 1,234.5 / 1 234.5
        s, thousands = s.replace(",", "").replace(" ", ""), True
    if not _NUMBER.fullmatch(s):
        return None, False
    value = float(s)
    return (value if math.isfinite(value) else None), thousands


# --------------------------------------------------------------------------------------------
# Shared reading of a table of rows (text and spreadsheet)


@dataclass
class _Raw:
    """Values as in the file, before unit conversion."""

    md: list[float]
    inc: list[float]
    azi: list[float]
    md_unit: str | None  # "m" / "ft" / "usft" found in the file, or None
    md_unit_source: str  # where it was found, for notes
    inc_unit: str  # "deg" / "rad" / "gon"
    azi_unit: str


class _Locator:
    """Formats 'where' for messages: text line numbers or spreadsheet rows/columns."""

    def __init__(self, sheet: str | None = None):
        self.sheet = sheet
        self.word = "line" if sheet is None else "row"  # what the user counts in

    def row(self, n: int) -> str:
        if self.sheet is None:
            return f"survey line {n}"
        return f"survey row {n} (sheet '{self.sheet}')"

    def col(self, col: _Column) -> str:
        if self.sheet is None:
            return f"column {col.index + 1} '{col.text}'"
        from openpyxl.utils import get_column_letter

        return f"column {get_column_letter(col.index + 1)} '{col.text}'"


def _cell(cells, index):
    return cells[index] if index < len(cells) else None


def _cell_text(value) -> str:
    return "" if value is None else " ".join(str(value).split())


def _header_unit(col: _Column, where: str, kind: str) -> str | None:
    """Canonical unit of a header's unit text (None if it has none); refuse wrong kinds."""
    if col.unit is None:
        return None
    return _unit_of_kind(col.unit, f"{where}, column '{col.text}'", kind)


def _unit_of_kind(text: str, where: str, kind: str) -> str:
    canon = _length_unit(text) if kind == "length" else _angle_unit(text)
    if canon is not None:
        return canon
    key = _norm_unit(text)
    if key in _AMBIGUOUS_UNITS:
        raise InputError(f"{where}: unit '{text}' is ambiguous (degrees or gon?); "
                         f"write 'deg' or 'gon'")
    expected = "m, ft or usft" if kind == "length" else "deg, rad or gon"
    raise InputError(f"{where}: unit '{text}' is not supported here; expected {expected}")


def _is_units_row(cells, cols: tuple[_Column, ...]) -> bool:
    """A row right under the header whose MD/inc/azi cells are units ('ft', '(°)', ...)."""
    values = [_cell(cells, c.index) for c in cols]
    if any(_looks_numeric(v) for v in values):
        return False
    return any(not _is_blank(v) and _is_unit(str(v), include_odd=True) for v in values)


def _unit_from_preamble(preamble: list[tuple[int, str]], loc: _Locator):
    """Look for 'Depth Units: ft' style lines above the header; (unit, where) or (None, '')."""
    pattern = re.compile(r"\b(?:depth|md|length)?\s*units?\s*[:=]\s*\(?\s*([a-z][a-z .]*)",
                         re.IGNORECASE)
    for n, text in preamble:
        m = pattern.search(text)
        if not m:
            continue
        words = m.group(1).split()
        for candidate in (" ".join(words[:2]), words[0] if words else ""):
            unit = _length_unit(candidate) if candidate else None
            if unit:
                return unit, f"preamble ({loc.row(n)}: '{text.strip()[:60]}')"
    return None, ""


def _read_table(header_cells, header_no: int, body, preamble, loc: _Locator,
                notes: list[str], strict_width: bool) -> _Raw:
    """Read the data rows below a detected header.

    header_cells: the header row's cells; header_no: its 1-based line/row number.
    body: [(line_no, cells), ...] for every line/row after the header.
    preamble: [(line_no, text), ...] for the lines/rows above the header (unit hints).
    strict_width: refuse data rows with non-empty cells beyond the header's last column
    (delimited formats: catches decimal commas in a comma-separated file).
    """
    md_col, inc_col, azi_col = _choose_columns(_match_columns(header_cells),
                                               loc.row(header_no), notes)
    cols = (md_col, inc_col, azi_col)
    roles = ("measured depth", "inclination", "azimuth")
    header_where = loc.row(header_no)
    md_unit = _header_unit(md_col, header_where, "length")
    md_unit_source = f"header '{md_col.text}'" if md_unit else ""
    angle_units = [_header_unit(c, header_where, "angle") for c in (inc_col, azi_col)]

    # A units row directly below the header ("m  deg  deg", "(ft) (°) (°)").
    start = 0
    if body and body[0][0] == header_no + 1 and _is_units_row(body[0][1], cols):
        n, cells = body[0]
        start = 1
        texts = [_cell_text(_cell(cells, c.index)) for c in cols]
        where = loc.row(n)
        if texts[0]:
            unit = _unit_of_kind(texts[0], f"{where} (units row), {loc.col(md_col)}", "length")
            if md_unit is None:
                md_unit, md_unit_source = unit, f"units row ({where})"
        for k, (col, text) in enumerate(zip(cols[1:], texts[1:])):
            if text:
                unit = _unit_of_kind(text, f"{where} (units row), {loc.col(col)}", "angle")
                angle_units[k] = angle_units[k] or unit
        notes.append(f"units row on {where} read")
    if md_unit is None:
        md_unit, md_unit_source = _unit_from_preamble(preamble, loc)

    # Collect the data rows; stop at the first blank line or footer text after data.
    rows: list[tuple[int, list]] = []
    stop = None  # (index in body, reason)
    for k in range(start, len(body)):
        n, cells = body[k]
        values = [_cell(cells, c.index) for c in cols]
        _check_fields(values, cols, roles, loc.row(n), loc)
        if all(_is_blank(v) for v in cells):
            if rows:
                stop = (k, f"blank {loc.row(n)[len('survey '):]}")
                break
            continue
        numeric = [_looks_numeric(v) for v in values]
        if numeric[0] or sum(numeric) >= 2:
            if len(rows) == MAX_SURVEY_STATIONS:  # before any number of the rows is parsed
                check_survey_stations(len(rows) + 1, f"survey below the header on {header_where} (at {loc.row(n)})")
            if strict_width and any(not _is_blank(v) for v in cells[len(header_cells):]):
                raise InputError(
                    f"{loc.row(n)}: {len(cells)} fields but the header on {header_where} has "
                    f"{len(header_cells)}; is a decimal comma used in a comma-separated file?")
            rows.append((n, values))
            continue
        text = " ".join(_cell_text(v) for v in cells if not _is_blank(v))
        if _RULE_LINE.fullmatch(text):  # "-----" separator lines
            if rows:
                stop = (k, f"separator {loc.row(n)[len('survey '):]}")
                break
            continue
        if rows:  # text after data: a footer such as "End of report"
            stop = (k, f"footer {loc.row(n)[len('survey '):]} "
                       f"('{text[:_FOOTER_NOTE_CHARS]}')")
            break
        # Text before any data: not a footer, so report it as a bad data row below.
        rows.append((n, values))

    if stop is not None:
        k, reason = stop
        rest = [cells for _, cells in body[k + 1:] if not all(_is_blank(v) for v in cells)]
        # A blank line followed by nothing is just the end of the file: no note for that.
        if rest or not reason.startswith("blank"):
            note = f"data ends at {reason}"
            if rest:
                data_like = sum(all(_looks_numeric(_cell(c, col.index)) for col in cols)
                                for c in rest)
                note += f"; {len(rest)} later non-blank {loc.word}(s) ignored"
                if data_like:
                    note += f", {data_like} of which look like survey data"
            notes.append(note)

    if not rows:
        raise InputError(f"no survey data rows found below the header on {header_where}")
    if len(rows) < 2:
        raise InputError(f"only one survey data row ({loc.row(rows[0][0])}); "
                         f"at least two stations are needed")

    # Decimal mark: decided once for the whole file, from the text cells of the data rows.
    texts = [v for _, values in rows for v in values if isinstance(v, str)]
    decimal_comma = _uses_decimal_comma(texts)
    if decimal_comma:
        notes.append("decimal commas read (e.g. '1.234,5' = 1234.5)")

    out: list[list[float]] = [[], [], []]
    thousands_example = None  # first cell seen with a thousands separator, for the note
    for n, values in rows:
        for j, (value, col, role) in enumerate(zip(values, cols, roles)):
            number, thousands = _strict_number(value, decimal_comma, loc.row(n), role,
                                               loc.col(col))
            if thousands and thousands_example is None:
                thousands_example = f"'{value.strip()}' = {number:g}"
            out[j].append(number)
    if thousands_example:
        notes.append(f"thousands separators removed (e.g. {thousands_example})")

    return _Raw(out[0], out[1], out[2], md_unit, md_unit_source,
                angle_units[0] or "deg", angle_units[1] or "deg")


def _check_fields(values, cols, roles, where: str, loc: "_Locator") -> None:
    """Refuse a number-like cell in the MD/inc/azi columns too long to be a number, before any regex sees it.
    (Long text there, a rule line or a footer, is not refused: `_looks_numeric` calls it text.)"""
    for value, col, role in zip(values, cols, roles):
        if isinstance(value, str) and len(value.strip()) > MAX_FIELD_CHARS and \
                not value.strip().translate(_NUMBER_CHARS) and any(ch.isdigit() for ch in value):
            raise InputError(f"{where}: {role} cell is {len(value.strip())} characters long; a number has at "
                             f"most {MAX_FIELD_CHARS} ({loc.col(col)})")


_NUMBER_CHARS = str.maketrans("", "", "0123456789.,+-eE \t\u00a0\u202f")


def check_text_lines(lines: list[str], what: str = "survey") -> list[str]:
    """The lines without trailing whitespace; refuses a text with more than MAX_LINES lines or a line longer than
    MAX_LINE_CHARS (before any regex runs over it: the header regexes are quadratic in a line's length).
    Trailing blanks carry nothing (a trailing tab is an empty cell). `what` starts the messages ('survey',
    'measured-hookload'). Shared by the survey and hookload readers."""
    if len(lines) > MAX_LINES:
        raise InputError(f"{what} file has {len(lines):,} lines; the limit is {MAX_LINES:,}")
    lines = [line.rstrip() for line in lines]
    for i, line in enumerate(lines):
        if len(line) > MAX_LINE_CHARS:
            raise InputError(f"{what} line {i + 1} is {len(line):,} characters long; the limit is "
                             f"{MAX_LINE_CHARS:,}")
    return lines


def _strict_number(value, decimal_comma: bool, where: str, role: str, colref: str):
    """A cell that must hold a finite number; InputError naming the line and column if not."""
    if _is_blank(value):
        raise InputError(f"{where}: {role} is empty ({colref})")
    if isinstance(value, bool):
        number, thousands = None, False
    elif isinstance(value, (int, float)):
        number, thousands = float(value), False
        if not math.isfinite(number):
            number = None
    elif isinstance(value, str):
        number, thousands = _text_to_float(value, decimal_comma)
    else:  # a date or time in a spreadsheet cell
        number, thousands = None, False
    if number is None:
        raise InputError(f"{where}: {role} '{_cell_text(value)[:MAX_FIELD_CHARS]}' is not a number ({colref})")
    return number, thousands


# --------------------------------------------------------------------------------------------
# Text formats


def _decode(data: bytes) -> str:
    """Bytes to text: UTF-16 (with BOM), UTF-8 (with or without BOM), else Windows-1252."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError:
            raise InputError("survey file starts like UTF-16 text but is not valid UTF-16") from None
    if b"\x00" in data:
        raise InputError("survey file is not a text, spreadsheet or LAS file "
                         "(it contains binary data)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("cp1252", errors="replace")


def _glue_brackets(line: str) -> str:
    """'( ft )' -> '(ft)' so that whitespace splitting keeps a bracketed unit in one piece."""
    return re.sub(r"([(\[])\s+", r"\1", re.sub(r"\s+([)\]])", r"\1", line))


def _split_line(line: str, delimiter: str | None) -> list[str]:
    """Cells of one text line; delimiter None means runs of whitespace."""
    if delimiter is None:
        return _glue_brackets(line).split()
    if not line.strip():
        return []
    return [c.strip() for c in next(csv.reader([line], delimiter=delimiter))]


def _header_variants(line: str, delimiter: str | None, following: list[str]):
    """Ways to split a candidate header line, best first.

    For whitespace files the header names may contain single spaces ('Measured Depth'), so
    we try splitting on 2+ spaces, on single spaces with '(ft)' glued to its name, and on any
    space, and prefer the split whose field count matches the first data-looking line below.
    """
    if delimiter is not None:
        return [_split_line(line, delimiter)]
    stripped = line.strip()
    variants = [re.split(r"\s{2,}|\t", stripped),
                re.sub(r"\s+([(\[])", r"\1", _glue_brackets(stripped)).split(),
                stripped.split()]
    width = next((len(f) for f in (l.split() for l in following)
                  if f and _looks_numeric(f[0])), None)
    variants.sort(key=lambda v: len(v) != width)  # stable: keeps order among equals
    return variants


def _find_text_header(lines: list[str]):
    """(line index, delimiter, header cells) of the first line holding MD and Inc columns."""
    md_only_line = None
    for i, line in enumerate(lines[:HEADER_SCAN_LINES]):
        if not line.strip():
            continue
        delimiters = [d for d in ("\t", ";", ",") if d in line] + [None]
        for delimiter in delimiters:
            for cells in _header_variants(line, delimiter, lines[i + 1:i + 6]):
                found = _match_columns(cells)
                if found.is_header:
                    return i, delimiter, cells
                if (found.md or found.md_fallback) and md_only_line is None:
                    md_only_line = i + 1
    if md_only_line is not None:
        raise InputError(f"survey line {md_only_line}: a measured-depth column but no column "
                         f"for inclination found; expected a header such as 'Inc', "
                         f"'Inclination (deg)'")
    raise InputError(f"no column for measured depth found in the first {HEADER_SCAN_LINES} "
                     f"lines; expected a header such as 'MD', 'Measured Depth (ft)'")


def _read_text(text: str, notes: list[str]) -> _Raw:
    # Split on real line breaks only, so line numbers match a text editor's.
    lines = check_text_lines(re.split(r"\r\n|\r|\n", text))
    index, delimiter, header_cells = _find_text_header(lines)
    # Counted before any line is split or parsed (200 000 stations took two minutes to load in the dashboard).
    # HEADER_SCAN_LINES of room for a units row, rule lines and a footer; `_read_table` counts exactly.
    below = sum(1 for line in lines[index + 1:] if line)
    if below > MAX_SURVEY_STATIONS + HEADER_SCAN_LINES:
        raise InputError(f"survey file has {below:,} lines below the header on survey line {index + 1}; the "
                         f"limit is {MAX_SURVEY_STATIONS:,} stations")
    name = {"\t": "tab", ";": "semicolon", ",": "comma", None: "whitespace"}[delimiter]
    notes.append(f"header on survey line {index + 1}; {name}-separated")
    if index:
        notes.append(f"skipped {index} preamble line{'s' if index != 1 else ''}")
    body = [(i + 1, _split_line(lines[i], delimiter)) for i in range(index + 1, len(lines))]
    preamble = [(i + 1, lines[i]) for i in range(index)]
    return _read_table(header_cells, index + 1, body, preamble, _Locator(), notes,
                       strict_width=delimiter is not None)


# --------------------------------------------------------------------------------------------
# Spreadsheets


def _read_excel(data: bytes, notes: list[str]) -> _Raw:
    md_only = None
    for title, rows in workbook_sheets(data, "survey"):
        for k, (r, cells) in enumerate(rows[:HEADER_SCAN_LINES]):
            found = _match_columns(cells)
            if not found.is_header:
                if (found.md or found.md_fallback) and md_only is None:
                    md_only = f"survey row {r} (sheet '{title}')"
                continue
            notes.append(f"sheet '{title}', header on row {r}")
            if k:
                notes.append(f"skipped {k} title row{'s' if k != 1 else ''}")
            preamble = [(n, " ".join(_cell_text(v) for v in c if not _is_blank(v)))
                        for n, c in rows[:k]]
            return _read_table(cells, r, rows[k + 1:], preamble, _Locator(title), notes,
                               strict_width=False)
    if md_only is not None:
        raise InputError(f"{md_only}: a measured-depth column but no column for inclination "
                         f"found; expected a header such as 'Inc', 'Inclination (deg)'")
    raise InputError(f"no column for measured depth found in the first {HEADER_SCAN_LINES} rows "
                     f"of any sheet; expected a header such as 'MD', 'Measured Depth (ft)'")


def workbook_sheets(data: bytes, what: str = "survey"):
    """Yield (sheet title, rows) for each worksheet of an XLSX/XLSM workbook, in order, reading only the cells
    present in the file. Shared by the survey and hookload readers.

    rows: [(row number from 1, cells)] for every row up to the sheet's last, cells a list of values (str,
    int, float, bool, datetime or None) up to the row's last cell (at most MAX_SHEET_COLUMNS); a row missing
    from the file has no cells. The sheet's declared <dimension> is ignored: openpyxl pads every row to it,
    and 'A1:XFD5000' in a 5 KB file made 80 million cells (and a dimension smaller than the data dropped rows).

    Refuses (InputError starting with `what`, naming the sheet and row) a workbook that fails `check_workbook`,
    a sheet of more than MAX_LINES rows, a value beyond column MAX_SHEET_COLUMNS, a row holding more than
    MAX_LINE_CHARS characters of text (as a text line) and, counting each row to its last cell as read, more
    than MAX_SHEET_CELLS cells in all.
    """
    import openpyxl
    from openpyxl.utils import get_column_letter

    check_workbook(data, what)
    try:
        workbook = openpyxl.load_workbook(io.BytesIO(data), read_only=True, data_only=True)
    except Exception as exc:  # openpyxl raises many kinds for a damaged file
        raise InputError(f"{what} spreadsheet could not be opened: {str(exc)[:100]}") from None
    cells_read = 0
    try:
        for sheet in workbook.worksheets:
            sheet.reset_dimensions()  # rows as wide as their last cell present, not as the declared dimension
            rows = []
            try:
                for r, values in enumerate(sheet.iter_rows(values_only=True), start=1):
                    if r > MAX_LINES:
                        raise InputError(f"{what} sheet '{sheet.title}' has more than {MAX_LINES:,} rows; the "
                                         f"limit is {MAX_LINES:,}")
                    # Counted as read, padding included: a lone cell in column XFD makes a row of 16 384.
                    cells_read += len(values)
                    if cells_read > MAX_SHEET_CELLS:
                        raise InputError(f"{what} row {r} (sheet '{sheet.title}'): the workbook has more than "
                                         f"{MAX_SHEET_CELLS:,} cells (each row counted to its last cell); the "
                                         f"limit is {MAX_SHEET_CELLS:,}")
                    if len(values) > MAX_SHEET_COLUMNS:
                        extra = values[MAX_SHEET_COLUMNS:]
                        if extra.count(None) != len(extra):  # a value out there would be lost: refuse
                            col = MAX_SHEET_COLUMNS + 1 + next(i for i, v in enumerate(extra) if v is not None)
                            raise InputError(f"{what} row {r} (sheet '{sheet.title}'): a value in column "
                                             f"{get_column_letter(col)}; the reader takes columns A to "
                                             f"{get_column_letter(MAX_SHEET_COLUMNS)} ({MAX_SHEET_COLUMNS})")
                        values = values[:MAX_SHEET_COLUMNS]  # only empty (formatted) cells beyond
                    # A row is read like a text line (header and preamble regexes), so its text is bounded alike.
                    chars = sum(len(v) for v in values if isinstance(v, str))
                    if chars > MAX_LINE_CHARS:
                        raise InputError(f"{what} row {r} (sheet '{sheet.title}') holds {chars:,} characters of "
                                         f"text; the limit is {MAX_LINE_CHARS:,} (as for a line of a text file)")
                    rows.append((r, list(values)))
            except InputError:
                raise
            except Exception as exc:  # openpyxl raises many kinds for a damaged sheet
                raise InputError(f"{what} sheet '{sheet.title}' could not be read: {str(exc)[:100]}") from None
            yield sheet.title, rows
    finally:
        workbook.close()  # a read-only workbook keeps its zip open until closed


# A row or cell start tag, with or without a namespace prefix: "<c ", "<c/>", "<x:row>" (not "<cols>").
_ROW_OR_CELL = re.compile(rb"<(?:[A-Za-z_][\w.-]*:)?(row|c)[\s/>]")
_SCAN_CHUNK = 1 << 20  # bytes of a zip part decompressed at a time
_TAG_NAME_CHARS = 256  # a tag cut by a chunk boundary is carried to the next chunk (if it starts this near the end)


def check_workbook(data: bytes, what: str = "survey") -> None:
    """Refuse an XLSX workbook before openpyxl parses it: not a zip, unzipping to more than MAX_XLSX_UNPACKED
    bytes (a zip bomb), more than MAX_XLSX_ELEMENTS XML elements or MAX_SHEET_CELLS cells in all its parts, a
    row of more than MAX_SHEET_COLUMNS cells, or a part of more than MAX_LINES rows. Every part is counted (a
    worksheet may be stored under any name), streaming; the scan stops at the first limit passed.
    `what` starts the messages ('survey', 'measured-hookload')."""
    import zipfile
    import zlib

    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            infos = z.infolist()
            unpacked = sum(info.file_size for info in infos)  # from the directory: nothing unpacked yet
            if unpacked > MAX_XLSX_UNPACKED:
                raise InputError(f"{what} spreadsheet unpacks to {unpacked / 2**20:,.0f} MB; the limit is "
                                 f"{MAX_XLSX_UNPACKED // 2**20} MB")
            elements = cells = 0
            for info in infos:
                rows = row_cells = 0
                with z.open(info) as part:
                    tail = b""
                    while True:
                        chunk = part.read(_SCAN_CHUNK)
                        text = tail + chunk
                        # Hold back a tag that may be cut at the chunk's end (all of it at the part's end).
                        cut = text.rfind(b"<", max(0, len(text) - _TAG_NAME_CHARS)) if chunk else -1
                        tail, text = (text[cut:], text[:cut]) if cut >= 0 else (b"", text)
                        # Start tags, counted in C: every "<" but end tags, "<?xml" and "<!--" / "<![CDATA[".
                        elements += text.count(b"<") - text.count(b"</") - text.count(b"<?") - text.count(b"<!")
                        if elements > MAX_XLSX_ELEMENTS:
                            raise InputError(f"{what} spreadsheet has more than {MAX_XLSX_ELEMENTS:,} XML "
                                             f"elements; the limit is {MAX_XLSX_ELEMENTS:,}")
                        for name in _ROW_OR_CELL.findall(text):
                            if name == b"c":
                                cells += 1
                                row_cells += 1
                                if row_cells > MAX_SHEET_COLUMNS:
                                    raise InputError(f"{what} spreadsheet: a row of part '{info.filename[:80]}' "
                                                     f"has more than {MAX_SHEET_COLUMNS} cells; the limit is "
                                                     f"{MAX_SHEET_COLUMNS}")
                            elif name == b"row":
                                rows += 1
                                row_cells = 0
                                if rows > MAX_LINES:
                                    raise InputError(f"{what} spreadsheet: part '{info.filename[:80]}' has more "
                                                     f"than {MAX_LINES:,} rows; the limit is {MAX_LINES:,}")
                        if cells > MAX_SHEET_CELLS:
                            raise InputError(f"{what} spreadsheet has more than {MAX_SHEET_CELLS:,} cells; the "
                                             f"limit is {MAX_SHEET_CELLS:,}")
                        if not chunk:
                            break
    except InputError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, NotImplementedError, EOFError, OSError,
            ValueError, RuntimeError):  # a damaged or encrypted part, an unknown compression
        raise InputError(f"{what} spreadsheet could not be opened: not a valid .xlsx (zip) file") from None


# --------------------------------------------------------------------------------------------
# LAS


_LAS3_VERSION = re.compile(r"^\s*VERS\s*\.\s*3(\.\d*)?\s*:", re.IGNORECASE | re.MULTILINE)
_LAS_WRAPPED = re.compile(r"^[ \t]*WRAP[ \t]*\.[ \t]*YES", re.IGNORECASE | re.MULTILINE)


def _read_las(text: str, notes: list[str]) -> _Raw:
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
    found = _match_columns(mnemonics)
    if not (found.md or found.md_fallback):
        raise InputError("LAS ~Curve section: no curve for measured depth found; expected "
                         "a mnemonic such as 'DEPT', 'MD' or 'DMEA'")
    if not found.inc:
        raise InputError("LAS ~Curve section: no curve for inclination found; expected "
                         "a mnemonic such as 'INC', 'INCL' or 'DEVI'")
    md_col, inc_col, azi_col = _choose_columns(found, "LAS ~Curve section", [])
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
        md_unit = _unit_of_kind(md_curve.unit.strip(), f"LAS curve '{md_curve.mnemonic}'",
                                "length")
        md_unit_source = f"LAS curve '{md_curve.mnemonic}' unit"
    elif "STRT" in las.well and str(las.well["STRT"].unit).strip():
        md_unit = _unit_of_kind(las.well["STRT"].unit.strip(), "LAS ~Well STRT", "length")
        md_unit_source = "LAS ~Well STRT unit"
    angle_units = []
    for col in (inc_col, azi_col):
        unit = curves[col.index].unit.strip()
        angle_units.append(_unit_of_kind(unit, f"LAS curve '{curves[col.index].mnemonic}'",
                                         "angle") if unit else "deg")
    return _Raw(values[0], values[1], values[2], md_unit, md_unit_source or "",
                angle_units[0], angle_units[1])


# --------------------------------------------------------------------------------------------
# Entry points


def _load_bytes(source, filename: str | None) -> tuple[bytes, str | None]:
    """The file's bytes and a filename (for its extension); refuses oversized files."""
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        _check_size(len(data))
        return data, filename
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        try:
            _check_size(path.stat().st_size)  # before reading a huge file into memory
            data = path.read_bytes()
        except FileNotFoundError:
            raise InputError(f"survey file '{path}' not found") from None
        except IsADirectoryError:
            raise InputError(f"survey file '{path}' is a directory") from None
        _check_size(len(data))
        return data, filename or path.name
    raise TypeError(f"read_survey() needs a path or bytes, not {type(source).__name__}")


def _check_size(size: int) -> None:
    if size > MAX_SURVEY_BYTES:
        mb = size / (1024 * 1024)
        shown = f"{mb:.1f}" if mb >= 5.05 else f"{mb:.3f}"  # never show "5.0 MB" as too big
        raise InputError(f"survey file is {shown} MB; the limit is "
                         f"{MAX_SURVEY_BYTES // (1024 * 1024)} MB")


def _detect_format(data: bytes, filename: str | None) -> str:
    """'excel', 'las' or 'text', from the content first and the extension second."""
    ext = Path(filename).suffix.lower() if filename else ""
    if data.startswith(b"PK\x03\x04"):
        return "excel"
    if data.startswith(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"):  # OLE2: Excel 97-2003 .xls
        raise InputError("legacy Excel .xls files cannot be read; save the survey as .xlsx "
                         "or CSV")
    if ext in (".xlsx", ".xlsm"):
        raise InputError(f"survey file has extension {ext} but is not an Excel workbook")
    # ".xls" that is not OLE2 is often text (a TSV/CSV saved with an .xls name): read as text.
    if ext == ".las":
        return "las"
    head = data[:4096].lstrip(b"\xef\xbb\xbf \t\r\n")
    if head[:2].upper() == b"~V":
        return "las"
    return "text"


def read_survey(source, filename: str | None = None, md_unit: str | None = None) -> SurveyTable:
    """Read a survey export (CSV/TSV/TXT/semicolon, XLSX, LAS) into metres and degrees.

    source: a path (str or Path), or the bytes of an uploaded file; `filename` then gives
        the extension (optional: the format is also sniffed from the content).
    md_unit: MD unit to use when the file states none ("m", "ft", "usft", "feet", ...).
        A unit stated in the file wins; a disagreeing `md_unit` is noted, not applied.

    Returns a SurveyTable with md in m and inc/azi in degrees (float64, equal length).
    Raises InputError naming the line/row and column for any problem with the file.
    """
    data, name = _load_bytes(source, filename)
    if md_unit is not None and _length_unit(md_unit) is None:
        raise InputError(f"md_unit '{md_unit}' is not recognised; use 'm', 'ft' or 'usft'")
    arg_unit = _length_unit(md_unit) if md_unit is not None else None
    if not data.strip():
        raise InputError("survey file is empty")

    notes: list[str] = []
    kind = _detect_format(data, name)
    if kind == "excel":
        raw = _read_excel(data, notes)
    elif kind == "las":
        raw = _read_las(_decode(data), notes)
    else:
        raw = _read_text(_decode(data), notes)

    # MD unit: the file's (header, units row, preamble, LAS curve), else md_unit, else metres.
    if raw.md_unit is not None:
        unit = raw.md_unit
        notes.append(f"MD unit {unit} from {raw.md_unit_source}")
        if arg_unit is not None and arg_unit != unit:
            notes.append(f"md_unit='{md_unit}' ignored: the file states {unit}")
    elif arg_unit is not None:
        unit = arg_unit
        notes.append(f"no MD unit in the file; md_unit='{md_unit}' used")
    else:
        unit = "m"
        notes.append("no MD unit found in the file; metres assumed")
    factor = _MD_FACTOR[unit]
    if unit != "m":
        notes.append(f"MD converted from {unit} to m (x {factor:.10g})")

    md = np.asarray(raw.md, dtype=np.float64) * factor
    angles = []
    for values, angle_unit, role in ((raw.inc, raw.inc_unit, "inclination"),
                                     (raw.azi, raw.azi_unit, "azimuth")):
        a = np.asarray(values, dtype=np.float64)
        if angle_unit != "deg":
            a = a * _ANGLE_FACTOR[angle_unit]
            notes.append(f"{role} converted from {_ANGLE_NAME[angle_unit]} to degrees")
        angles.append(a)
    return SurveyTable(md=md, inc=angles[0], azi=angles[1], source_md_unit=unit,
                       notes=tuple(notes))


def write_survey_csv(table_or_arrays, path) -> Path:
    """Write `md_m,inc_deg,azi_deg` (m, degrees) with a header line; returns the path.

    table_or_arrays: a SurveyTable, a mapping with keys 'md', 'inc', 'azi', or a sequence
    (md, inc, azi) of equal-length arrays. Values are written with full float precision.
    """
    if isinstance(table_or_arrays, SurveyTable):
        columns = (table_or_arrays.md, table_or_arrays.inc, table_or_arrays.azi)
    elif isinstance(table_or_arrays, Mapping):
        columns = (table_or_arrays["md"], table_or_arrays["inc"], table_or_arrays["azi"])
    else:
        columns = tuple(table_or_arrays)
        if len(columns) != 3:
            raise InputError("write_survey_csv needs (md, inc, azi): three arrays")
    md, inc, azi = (np.asarray(c, dtype=np.float64).ravel() for c in columns)
    if not (md.size == inc.size == azi.size):
        raise InputError(f"write_survey_csv: md, inc and azi lengths differ "
                         f"({md.size}, {inc.size}, {azi.size})")
    path = Path(path)
    with path.open("w", encoding="utf-8", newline="") as f:
        f.write("md_m,inc_deg,azi_deg\n")
        for a, b, c in zip(md, inc, azi):
            # repr() of a Python float is the shortest string that reads back exactly.
            f.write(f"{float(a)!r},{float(b)!r},{float(c)!r}\n")
    return path
