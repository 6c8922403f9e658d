"""The survey columns of a table: which are measured depth, inclination and azimuth, in which units, and the
stations in the rows below the header.

* Column names as exports write them ('MD', 'Measured Depth (ft)', 'Incl', 'Azimuth Grid'), compared after
  lower-casing and dropping spaces and punctuation; with several azimuths, true north is preferred to grid and
  grid to magnetic. `match_columns` is how a format reader recognises the header row.
* Units from the header, from a units row right under it, or from a 'Depth Units: ft' line above it.
* `read_stations` reads the rows of a `tables.Table` until the first blank line, separator or footer after the
  data, in the file's units (`Stations`); `surveys.read_survey` converts them to metres and degrees.

Every problem raises `engine.errors.InputError` naming the line (or row and sheet) and the column.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

from engine.errors import InputError
from engine.limits import MAX_SURVEY_STATIONS, check_survey_stations
from engine.readers.tables import (MAX_FIELD_CHARS, Column, Locator, Table, cell, cell_text, is_blank, is_unit,
                                   length_unit, looks_numeric, parse_header_cell, text_to_float, unit_of_kind,
                                   uses_decimal_comma)

_MD_NAMES = {"md", "measureddepth", "mdepth", "depthmd", "dept", "dmea", "measdepth"}
_MD_FALLBACK_NAMES = {"depth"}  # used only when no clearer MD column exists
_INC_NAMES = {"inc", "incl", "inclination", "angle", "holeangle", "devi", "deviation",
              "inkl", "inklination"}
_AZI_NAMES = {"azi", "azim", "azimuth", "az", "azm", "direction", "dir", "hazi", "azimut"}
_AZI_RANK = {"true": 0, None: 1, "grid": 2, "magnetic": 3}  # by the azimuth's qualifier; lower is preferred

_RULE_LINE = re.compile(r"[\s\-=_*~+|#.,;:]*")  # "-------", "=====", "|---|---|"
_FOOTER_NOTE_CHARS = 40


@dataclass(frozen=True)
class Stations:
    """Values as in the file, before unit conversion."""

    md: list[float]
    inc: list[float]
    azi: list[float]
    md_unit: str | None  # "m" / "ft" / "usft" found in the file, or None
    md_unit_source: str  # where it was found, for notes
    inc_unit: str  # "deg" / "rad" / "gon"
    azi_unit: str


# --------------------------------------------------------------------------------------------
# Column choice


@dataclass
class Columns:
    """The header cells that name a measured depth, an inclination or an azimuth, in the row's order."""

    md: list[Column]
    md_fallback: list[Column]
    inc: list[Column]
    azi: list[Column]

    @property
    def is_header(self) -> bool:
        return bool((self.md or self.md_fallback) and self.inc)


def match_columns(cells) -> Columns:
    """The survey columns among a row's cells (a header row has at least a depth and an inclination)."""
    found = Columns([], [], [], [])
    for i, value in enumerate(cells):
        col = parse_header_cell(i, value)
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


def choose_columns(found: Columns, header_where: str, notes: list[str]):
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
# Units


def _header_unit(col: Column, where: str, kind: str) -> str | None:
    """Canonical unit of a header's unit text (None if it has none); refuse wrong kinds."""
    if col.unit is None:
        return None
    return unit_of_kind(col.unit, f"{where}, column '{col.text}'", kind)


def _is_units_row(cells, cols: tuple[Column, ...]) -> bool:
    """A row right under the header whose MD/inc/azi cells are units ('ft', '(°)', ...)."""
    values = [cell(cells, c.index) for c in cols]
    if any(looks_numeric(v) for v in values):
        return False
    return any(not is_blank(v) and is_unit(str(v), include_odd=True) for v in values)


def _unit_from_preamble(preamble: list[tuple[int, str]], loc: Locator):
    """Look for 'Depth Units: ft' style lines above the header; (unit, where) or (None, '')."""
    pattern = re.compile(r"\b(?:depth|md|length)?\s*units?\s*[:=]\s*\(?\s*([a-z][a-z .]*)",
                         re.IGNORECASE)
    for n, text in preamble:
        m = pattern.search(text)
        if not m:
            continue
        words = m.group(1).split()
        for candidate in (" ".join(words[:2]), words[0] if words else ""):
            unit = length_unit(candidate) if candidate else None
            if unit:
                return unit, f"preamble ({loc.row(n)}: '{text.strip()[:60]}')"
    return None, ""


# --------------------------------------------------------------------------------------------
# The data rows


def read_stations(table: Table, notes: list[str]) -> Stations:
    """Read the survey stations in the data rows below the table's header, in the file's units; notes what was
    found (columns, units, where the data ends)."""
    header_cells, header_no, body, loc = table.header, table.header_no, table.body, table.locator
    md_col, inc_col, azi_col = choose_columns(match_columns(header_cells), loc.row(header_no), notes)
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
        texts = [cell_text(cell(cells, c.index)) for c in cols]
        where = loc.row(n)
        if texts[0]:
            unit = unit_of_kind(texts[0], f"{where} (units row), {loc.col(md_col)}", "length")
            if md_unit is None:
                md_unit, md_unit_source = unit, f"units row ({where})"
        for k, (col, text) in enumerate(zip(cols[1:], texts[1:])):
            if text:
                unit = unit_of_kind(text, f"{where} (units row), {loc.col(col)}", "angle")
                angle_units[k] = angle_units[k] or unit
        notes.append(f"units row on {where} read")
    if md_unit is None:
        md_unit, md_unit_source = _unit_from_preamble(table.preamble, loc)

    # Collect the data rows; stop at the first blank line or footer text after data.
    rows: list[tuple[int, list]] = []
    stop = None  # (index in body, reason)
    for k in range(start, len(body)):
        n, cells = body[k]
        values = [cell(cells, c.index) for c in cols]
        _check_fields(values, cols, roles, loc.row(n), loc)
        if all(is_blank(v) for v in cells):
            if rows:
                stop = (k, f"blank {loc.row(n)[len('survey '):]}")
                break
            continue
        numeric = [looks_numeric(v) for v in values]
        if numeric[0] or sum(numeric) >= 2:
            if len(rows) == MAX_SURVEY_STATIONS:  # before any number of the rows is parsed
                check_survey_stations(len(rows) + 1, f"survey below the header on {header_where} (at {loc.row(n)})")
            if table.strict_width and any(not is_blank(v) for v in cells[len(header_cells):]):
                raise InputError(
                    f"{loc.row(n)}: {len(cells)} fields but the header on {header_where} has "
                    f"{len(header_cells)}; is a decimal comma used in a comma-separated file?")
            rows.append((n, values))
            continue
        text = " ".join(cell_text(v) for v in cells if not is_blank(v))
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
        rest = [cells for _, cells in body[k + 1:] if not all(is_blank(v) for v in cells)]
        # A blank line followed by nothing is just the end of the file: no note for that.
        if rest or not reason.startswith("blank"):
            note = f"data ends at {reason}"
            if rest:
                data_like = sum(all(looks_numeric(cell(c, col.index)) for col in cols)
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
    decimal_comma = uses_decimal_comma(texts)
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

    return Stations(out[0], out[1], out[2], md_unit, md_unit_source,
                    angle_units[0] or "deg", angle_units[1] or "deg")


_NUMBER_CHARS = str.maketrans("", "", "0123456789.,+-eE \t\u00a0\u202f")


def _check_fields(values, cols, roles, where: str, loc: Locator) -> None:
    """Refuse a number-like cell in the MD/inc/azi columns too long to be a number, before any regex sees it.
    (Long text there, a rule line or a footer, is not refused: `looks_numeric` calls it text.)"""
    for value, col, role in zip(values, cols, roles):
        if isinstance(value, str) and len(value.strip()) > MAX_FIELD_CHARS and \
                not value.strip().translate(_NUMBER_CHARS) and any(ch.isdigit() for ch in value):
            raise InputError(f"{where}: {role} cell is {len(value.strip())} characters long; a number has at "
                             f"most {MAX_FIELD_CHARS} ({loc.col(col)})")


def _strict_number(value, decimal_comma: bool, where: str, role: str, colref: str):
    """A cell that must hold a finite number; InputError naming the line and column if not."""
    if is_blank(value):
        raise InputError(f"{where}: {role} is empty ({colref})")
    if isinstance(value, bool):
        number, thousands = None, False
    elif isinstance(value, (int, float)):
        number, thousands = float(value), False
        if not math.isfinite(number):
            number = None
    elif isinstance(value, str):
        number, thousands = text_to_float(value, decimal_comma)
    else:  # a date or time in a spreadsheet cell
        number, thousands = None, False
    if number is None:
        raise InputError(f"{where}: {role} '{cell_text(value)[:MAX_FIELD_CHARS]}' is not a number ({colref})")
    return number, thousands
