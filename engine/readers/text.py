"""Delimited text exports: CSV (``,``), TSV (tab), semicolon CSV (European exports, possibly with decimal commas
and ``.`` thousands separators) and whitespace-separated TXT.

`split_line` cuts one line into cells (shared with the hookload reader). `survey_table` finds the survey header
in the first `HEADER_SCAN_LINES` lines, past any title block, trying each delimiter the line holds (and, for
whitespace, names with single spaces such as 'Measured Depth'), and returns the `tables.Table` below it. Line
numbers in messages are those of a text editor: only real line breaks split lines.
"""
from __future__ import annotations

import csv
import re

from engine.errors import InputError
from engine.limits import MAX_SURVEY_STATIONS
from engine.readers.stations import match_columns
from engine.readers.tables import HEADER_SCAN_LINES, Locator, Table, check_text_lines, looks_numeric


def _glue_brackets(line: str) -> str:
    """'( ft )' -> '(ft)' so that whitespace splitting keeps a bracketed unit in one piece."""
    return re.sub(r"([(\[])\s+", r"\1", re.sub(r"\s+([)\]])", r"\1", line))


def split_line(line: str, delimiter: str | None) -> list[str]:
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
        return [split_line(line, delimiter)]
    stripped = line.strip()
    variants = [re.split(r"\s{2,}|\t", stripped),
                re.sub(r"\s+([(\[])", r"\1", _glue_brackets(stripped)).split(),
                stripped.split()]
    width = next((len(f) for f in (l.split() for l in following)
                  if f and looks_numeric(f[0])), None)
    variants.sort(key=lambda v: len(v) != width)  # stable: keeps order among equals
    return variants


def _find_header(lines: list[str]):
    """(line index, delimiter, header cells) of the first line holding MD and Inc columns."""
    md_only_line = None
    for i, line in enumerate(lines[:HEADER_SCAN_LINES]):
        if not line.strip():
            continue
        delimiters = [d for d in ("\t", ";", ",") if d in line] + [None]
        for delimiter in delimiters:
            for cells in _header_variants(line, delimiter, lines[i + 1:i + 6]):
                found = match_columns(cells)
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


def survey_table(text: str, notes: list[str]) -> Table:
    """The survey table of a text export: its header line, the lines above (preamble) and below; notes the
    header's line and delimiter."""
    # Split on real line breaks only, so line numbers match a text editor's.
    lines = check_text_lines(re.split(r"\r\n|\r|\n", text))
    index, delimiter, header_cells = _find_header(lines)
    # Counted before any line is split or parsed (200 000 stations took two minutes to load in the dashboard).
    # HEADER_SCAN_LINES of room for a units row, rule lines and a footer; `read_stations` counts exactly.
    below = sum(1 for line in lines[index + 1:] if line)
    if below > MAX_SURVEY_STATIONS + HEADER_SCAN_LINES:
        raise InputError(f"survey file has {below:,} lines below the header on survey line {index + 1}; the "
                         f"limit is {MAX_SURVEY_STATIONS:,} stations")
    name = {"\t": "tab", ";": "semicolon", ",": "comma", None: "whitespace"}[delimiter]
    notes.append(f"header on survey line {index + 1}; {name}-separated")
    if index:
        notes.append(f"skipped {index} preamble line{'s' if index != 1 else ''}")
    body = [(i + 1, split_line(lines[i], delimiter)) for i in range(index + 1, len(lines))]
    preamble = [(i + 1, lines[i]) for i in range(index)]
    return Table(header_cells, index + 1, body, preamble, Locator(), strict_width=delimiter is not None)
