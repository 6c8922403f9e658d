"""XLSX/XLSM workbooks (openpyxl), bounded before and while openpyxl reads them.

`check_workbook` refuses a workbook before openpyxl parses it: its unzipped size (a zip bomb unpacks to GBs),
and the XML elements, cells, rows and cells per row in all its parts, counted streaming. `workbook_sheets` then
yields each sheet's rows as read, cells only up to a row's last one present (the declared <dimension> is
ignored). Both are shared by the survey and hookload readers; `survey_table` finds the survey header on the
first sheet that has one and returns the `tables.Table` below it.

Legacy binary .xls files are not read (`surveys.read_survey` refuses them with a hint).
"""
from __future__ import annotations

import io
import re

from engine.errors import InputError
from engine.readers.stations import match_columns
from engine.readers.tables import (HEADER_SCAN_LINES, MAX_LINE_CHARS, MAX_LINES, Locator, Table, cell_text,
                                   is_blank)

MAX_XLSX_UNPACKED = 64 * 1024 * 1024  # bytes of a workbook once unzipped (a zip bomb unpacks to GBs)
# Spreadsheets: the unzipped size alone does not bound openpyxl, which holds a whole row in memory (one row of a
# million empty cells is 5 KB zipped, 350 MB parsed) and pads rows to the sheet's declared <dimension>. So the
# XML is counted before openpyxl reads it, and the rows as read. Survey exports have tens of columns.
MAX_SHEET_COLUMNS = 256  # cells present in one spreadsheet row, and the last column read (IV)
MAX_SHEET_CELLS = 500_000  # cells of a workbook (openpyxl reads 500 000 in about 4 s); 10 000 stations x 50 columns
MAX_XLSX_ELEMENTS = 2_000_000  # XML elements in all parts (a cell is 2 or 3: <c>, <v>; styles, strings on top)


def survey_table(data: bytes, notes: list[str]) -> Table:
    """The survey table of a workbook: the first header row (within HEADER_SCAN_LINES rows) on any sheet, the
    title rows above it (preamble) and the rows below; notes the sheet, the header row and the rows skipped."""
    md_only = None
    for title, rows in workbook_sheets(data, "survey"):
        for k, (r, cells) in enumerate(rows[:HEADER_SCAN_LINES]):
            found = match_columns(cells)
            if not found.is_header:
                if (found.md or found.md_fallback) and md_only is None:
                    md_only = f"survey row {r} (sheet '{title}')"
                continue
            notes.append(f"sheet '{title}', header on row {r}")
            if k:
                notes.append(f"skipped {k} title row{'s' if k != 1 else ''}")
            preamble = [(n, " ".join(cell_text(v) for v in c if not is_blank(v)))
                        for n, c in rows[:k]]
            return Table(cells, r, rows[k + 1:], preamble, Locator(title), strict_width=False)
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

