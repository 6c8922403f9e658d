"""What every reader of a rig or survey export shares: the bounds on a file, its bytes as text lines, unit words,
header cells, number cells, and the `Table` a format reader hands on.

* Bounds, checked before any regex or float parsing runs over the text: bytes (`MAX_SURVEY_BYTES`), lines
  (`MAX_LINES`) and line length (`MAX_LINE_CHARS`), the length of a number cell and of a column name, and how far
  down the header may be (`HEADER_SCAN_LINES`). Spreadsheets have further bounds of their own (`excel`).
* Units: the spellings of metres, feet and US survey feet (`LENGTH_TO_M`), degrees, radians and gon, found in a
  header ('Measured Depth (ft)', 'Inc [deg]') or a units row.
* Numbers: whether a cell was meant as a number, the decimal mark of a file ('12,5' or '12.5'), thousands
  separators; NaN, infinities and '1_000' are not numbers.
* `Table`: the header row of a file, the rows above and below it and how to name a line or row in messages.
  Each format module (`text`, `excel`) finds the header in its file and returns a Table; `stations` reads the
  survey columns out of it, whatever the file was.

Every refusal is an `engine.errors.InputError`. `check_text_lines` starts its messages with the `what` its caller
passes ('survey', 'measured-hookload'); `load_bytes` and `decode` speak of a 'survey file' whoever calls them.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

from engine.errors import InputError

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

FT_TO_M = 0.3048
USFT_TO_M = 1200.0 / 3937.0
LENGTH_TO_M = {"m": 1.0, "ft": FT_TO_M, "usft": USFT_TO_M}  # metres per unit, by `length_unit` name


# --------------------------------------------------------------------------------------------
# A file's bytes and lines


def load_bytes(source, filename: str | None) -> tuple[bytes, str | None]:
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


def decode(data: bytes) -> str:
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


# --------------------------------------------------------------------------------------------
# Units. Compared after lower-casing and dropping spaces and punctuation ("( ft )" -> "ft").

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


def norm_unit(text: str) -> str:
    """`text` lower-cased without spaces, dots, brackets, '_' and '-': 'US Survey ft.' -> 'ussurveyft'."""
    return re.sub(r"[\s.()\[\]{}_\-]", "", str(text).lower())


def length_unit(text) -> str | None:
    """'m', 'ft' or 'usft' for a recognised length-unit spelling, else None."""
    return _LENGTH_UNITS.get(norm_unit(text))


def angle_unit(text) -> str | None:
    """'deg', 'rad' or 'gon' for a recognised angle-unit spelling, else None."""
    return _ANGLE_UNITS.get(norm_unit(text))


def is_unit(text, include_odd=False) -> bool:
    """True for a length or angle unit; with `include_odd`, also for an ambiguous or unsupported one (so that
    'Inc (grad)' is read as a unit the reader then refuses, not as part of a column name)."""
    key = norm_unit(text)
    if key in _LENGTH_UNITS or key in _ANGLE_UNITS:
        return True
    return include_odd and key in (_AMBIGUOUS_UNITS | _UNSUPPORTED_UNITS)


def unit_of_kind(text: str, where: str, kind: str) -> str:
    """The canonical unit of `text` for `kind` ('length' or 'angle'); InputError starting with `where` if it is
    ambiguous, of the other kind or unknown."""
    canon = length_unit(text) if kind == "length" else angle_unit(text)
    if canon is not None:
        return canon
    key = norm_unit(text)
    if key in _AMBIGUOUS_UNITS:
        raise InputError(f"{where}: unit '{text}' is ambiguous (degrees or gon?); "
                         f"write 'deg' or 'gon'")
    expected = "m, ft or usft" if kind == "length" else "deg, rad or gon"
    raise InputError(f"{where}: unit '{text}' is not supported here; expected {expected}")


# --------------------------------------------------------------------------------------------
# Header cells: 'Azimuth Grid ( deg )' is the name 'azimuth', the qualifier 'grid' and the unit 'deg'.

BRACKETED = re.compile(r"[(\[{<]([^)\]}>]*)[)\]}>]")  # "(ft)", "[deg]", "{m}", "<ft>"; group 1 is inside
_WORD = re.compile(r"[a-z0-9]+|[°º]")
# Words that qualify an azimuth ("Azimuth Grid", "Azi (true)").
_QUALIFIERS = {"true": "true", "tn": "true", "grid": "grid", "gn": "grid",
               "mag": "magnetic", "magnetic": "magnetic", "mn": "magnetic"}
# Depth-reference words that may follow a column name ("MD RKB", "MD (RKB)").
_DATUM_WORDS = {"rkb", "kb", "rt", "df", "dfe", "msl", "gl"}


@dataclass
class Column:
    index: int  # 0-based position in the row
    text: str  # the header as written
    key: str  # normalised name, e.g. "measureddepth"
    qualifier: str | None  # "true", "grid", "magnetic" or None
    unit: str | None  # unit text from the header, e.g. "ft", "°"; None if none


def parse_header_cell(index: int, value) -> Column | None:
    """Split a header cell such as 'Azimuth Grid ( deg )' into name key, qualifier and unit; None if blank or
    longer than MAX_HEADER_CHARS."""
    if value is None or not str(value).strip() or len(str(value)) > MAX_HEADER_CHARS:
        return None
    text = " ".join(str(value).split())
    low = text.lower()
    unit = qualifier = None
    for part in BRACKETED.findall(low):  # "(ft)", "[deg]", "(grid)", "(ft RKB)"
        if is_unit(part, include_odd=True):
            unit = part.strip()
            continue
        for word in _WORD.findall(part):
            if word in _QUALIFIERS:
                qualifier = _QUALIFIERS[word]
            elif unit is None and is_unit(word, include_odd=True):
                unit = word
    words = _WORD.findall(BRACKETED.sub(" ", low))
    if unit is None and len(words) > 1 and is_unit(words[-1]):  # "MD ft", "inc_deg"
        unit = words.pop()
    name = []
    for word in words:
        if word in _QUALIFIERS:
            qualifier = _QUALIFIERS[word]
        elif word not in _DATUM_WORDS:
            name.append(word)
    return Column(index, text, "".join(name), qualifier, unit)


# --------------------------------------------------------------------------------------------
# Number cells. _LOOSE_NUMBER decides whether a cell was *meant* as a number (then it must parse);
# _NUMBER is what float() is allowed to see (no "nan", "inf", "1_000").

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_LOOSE_NUMBER = re.compile(r"[+-]?[\d.,\s]*\d[\d.,\s]*(?:[eE][+-]?\d+)?")
_THOUSANDS_COMMA = re.compile(r"[+-]?\d{1,3}(?:[, ]\d{3})+(?:\.\d*)?")  # 1,234.5
_THOUSANDS_DOT = re.compile(r"[+-]?\d{1,3}(?:[. ]\d{3})+(?:,\d*)?")  # 1.234,5


def is_blank(value) -> bool:
    return value is None or (isinstance(value, str) and not value.strip())


def looks_numeric(value) -> bool:
    """True if the cell was evidently meant as a number (even a badly written one)."""
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return True
    # Longer cells are never numbers (and _LOOSE_NUMBER backtracks on them): the stations reader refuses them.
    return isinstance(value, str) and len(value) <= 4 * MAX_FIELD_CHARS and \
        bool(_LOOSE_NUMBER.fullmatch(value.strip()))


def uses_decimal_comma(texts) -> bool:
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


def text_to_float(text: str, decimal_comma: bool) -> tuple[float | None, bool]:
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


def cell(cells, index):
    """The value at `index`, None past the row's end."""
    return cells[index] if index < len(cells) else None


def cell_text(value) -> str:
    """The cell as one line of text, runs of whitespace as one space; '' for None."""
    return "" if value is None else " ".join(str(value).split())


# --------------------------------------------------------------------------------------------
# A table as a format reader found it


class Locator:
    """Formats 'where' for messages: text line numbers or spreadsheet rows/columns."""

    def __init__(self, sheet: str | None = None):
        self.sheet = sheet
        self.word = "line" if sheet is None else "row"  # what the user counts in

    def row(self, n: int) -> str:
        if self.sheet is None:
            return f"survey line {n}"
        return f"survey row {n} (sheet '{self.sheet}')"

    def col(self, col: Column) -> str:
        if self.sheet is None:
            return f"column {col.index + 1} '{col.text}'"
        from openpyxl.utils import get_column_letter

        return f"column {get_column_letter(col.index + 1)} '{col.text}'"


@dataclass(frozen=True)
class Table:
    """A table found in a file: its header row, the rows above and below it, and how to name a place in it.

    Every format that holds a table (delimited text, a spreadsheet) is read by a module that finds the header and
    returns one of these, so the columns are chosen and the numbers read the same way whatever the file was.

    header: the header row's cells
    header_no: its line/row number, from 1
    body: [(line/row number, cells)] for every line/row after the header, blank ones included
    preamble: [(line/row number, text)] for the lines/rows above the header (units may be stated there)
    locator: names a line/row and a column in messages
    strict_width: refuse data rows with non-empty cells beyond the header's last column (delimited formats:
        catches decimal commas in a comma-separated file)
    """

    header: list
    header_no: int
    body: list[tuple[int, list]]
    preamble: list[tuple[int, str]]
    locator: Locator
    strict_width: bool
