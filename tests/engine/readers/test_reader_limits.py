"""The survey and hookload readers bound their work, and the dashboard reads uploads off its event loop.

Each hostile file is small (kilobytes) and is either read correctly or refused by name, quickly and with bounded
memory. Times and memory are bounds, not benchmarks: each is many times what the bounded reader takes on a quiet
machine (so a loaded box passes) and far below what the unbounded reader took. Memory is Python's own
(tracemalloc peak, in a second run), which is where openpyxl's padded rows lived.

Spreadsheets are written by hand with zipfile, so that a sheet can declare a <dimension> unlike its cells, or
hold rows that no spreadsheet program would write.
"""
from __future__ import annotations

import io
import threading
import time
import tracemalloc
import zipfile
from types import SimpleNamespace

import pytest

from conftest import STUDY_CASE as STUDY
from engine.readers import hookloads
from engine.errors import InputError
from engine.readers.hookloads import read_measured
from engine.limits import MAX_HOOKLOAD_POINTS, MAX_SURVEY_STATIONS
from engine.readers.excel import MAX_SHEET_CELLS
from engine.readers.surveys import read_survey

MB = 2**20

_CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="xml" ContentType="application/xml"/>'
    '<Override PartName="/xl/workbook.xml" '
    'ContentType="application/vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml"/>'
    '<Override PartName="/xl/worksheets/sheet1.xml" '
    'ContentType="application/vnd.openxmlformats-officedocument.spreadsheetml.worksheet+xml"/>'
    '<Override PartName="/xl/sharedStrings.xml" '
    'ContentType="application/vnd.openxmlformats-officedocument.spreadsheetml.sharedStrings+xml"/>'
    '</Types>')
_ROOT_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    '<Relationship Id="rId1" Type="http://schemas.openxmlformats.org/officeDocument/2006/relationships/'
    'officeDocument" Target="xl/workbook.xml"/></Relationships>')
_WORKBOOK_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    '<Relationship Id="rId1" Type="http://schemas.openxmlformats.org/officeDocument/2006/relationships/worksheet" '
    'Target="worksheets/sheet1.xml"/>'
    '<Relationship Id="rId2" Type="http://schemas.openxmlformats.org/officeDocument/2006/relationships/'
    'sharedStrings" Target="sharedStrings.xml"/></Relationships>')


def _column(n: int) -> str:
    """Spreadsheet column letters of 1-based column n (1 -> A, 16384 -> XFD)."""
    letters = ""
    while n:
        n, r = divmod(n - 1, 26)
        letters = chr(65 + r) + letters
    return letters


def _cell(ref: str, value) -> str:
    if value is None:
        return f'<c r="{ref}"/>'
    if isinstance(value, str):
        return f'<c r="{ref}" t="inlineStr"><is><t>{value}</t></is></c>'
    return f'<c r="{ref}"><v>{value!r}</v></c>'


def _rows_xml(rows) -> str:
    return "".join(f'<row r="{r}">' + "".join(_cell(f"{_column(c)}{r}", v) for c, v in enumerate(row, 1))
                   + "</row>" for r, row in enumerate(rows, 1))


def _xlsx(sheet_data: str, dimension: str | None = None, shared_strings: str = "", title: str = "Survey") -> bytes:
    """A one-sheet workbook whose sheetData is `sheet_data` (XML), declaring `dimension` if given."""
    dim = f'<dimension ref="{dimension}"/>' if dimension else ""
    sheet = ('<?xml version="1.0" encoding="UTF-8" standalone="yes"?>'
             '<worksheet xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main">'
             f"{dim}<sheetData>{sheet_data}</sheetData></worksheet>")
    workbook = ('<?xml version="1.0" encoding="UTF-8"?>'
                '<workbook xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main" '
                'xmlns:r="http://schemas.openxmlformats.org/officeDocument/2006/relationships">'
                f'<sheets><sheet name="{title}" sheetId="1" r:id="rId1"/></sheets></workbook>')
    strings = ('<?xml version="1.0" encoding="UTF-8"?>'
               '<sst xmlns="http://schemas.openxmlformats.org/spreadsheetml/2006/main">'
               f"{shared_strings}</sst>")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, text in (("[Content_Types].xml", _CONTENT_TYPES), ("_rels/.rels", _ROOT_RELS),
                           ("xl/workbook.xml", workbook), ("xl/_rels/workbook.xml.rels", _WORKBOOK_RELS),
                           ("xl/sharedStrings.xml", strings), ("xl/worksheets/sheet1.xml", sheet)):
            z.writestr(name, text)
    return buf.getvalue()


def _survey_rows(n: int):
    return [["MD (m)", "Inc (deg)", "Azi (deg)"]] + [[10.0 * i, 0.01 * i, 30.0] for i in range(n)]


def _measured(fn):
    """(result or InputError, seconds, peak MB of Python memory) of fn(), run twice: timed alone, then under
    tracemalloc (which slows zip reading twentyfold)."""
    def run():
        try:
            return fn()
        except InputError as exc:
            return exc

    t0 = time.perf_counter()
    out = run()
    seconds = time.perf_counter() - t0
    tracemalloc.start()
    try:
        run()
        peak = tracemalloc.get_traced_memory()[1] / MB
    finally:
        tracemalloc.stop()
    return out, seconds, peak


# ---------------------------------------------------------------------------------------- spreadsheets
def test_declared_dimension_does_not_pad_the_rows():
    """A 3 000-station sheet declaring A1:XFD3001 (16 384 columns) reads its three columns: all stations, in
    well under 10 s and 40 MB. openpyxl padded every row to the declared width: 390 MB and seconds."""
    data = _xlsx(_rows_xml(_survey_rows(3000)), dimension="A1:XFD3001")
    assert len(data) < 100_000
    table, seconds, peak = _measured(lambda: read_survey(data, "wide.xlsx"))
    assert not isinstance(table, Exception), table
    assert len(table.md) == 3000 and table.md[-1] == pytest.approx(29990.0)
    assert seconds < 10 and peak < 40, (seconds, peak)


def test_declared_dimension_smaller_than_the_data_drops_no_row():
    """A sheet declaring A1:C10 but holding 100 stations gives 100 (openpyxl stopped at the declared row 10)."""
    data = _xlsx(_rows_xml(_survey_rows(100)), dimension="A1:C10")
    assert len(read_survey(data, "short.xlsx").md) == 100


def test_row_of_a_million_empty_cells_is_refused_before_parsing():
    """One row of 1 000 000 `<c/>` (5 KB zipped) is refused by name from the XML count, < 5 s and < 20 MB;
    openpyxl built the whole row first (350 MB, 3.5 s)."""
    data = _xlsx(_rows_xml(_survey_rows(3)) + '<row r="5">' + "<c/>" * 1_000_000 + "</row>")
    out, seconds, peak = _measured(lambda: read_survey(data, "row.xlsx"))
    assert isinstance(out, InputError) and "has more than 256 cells" in str(out), out
    assert seconds < 5 and peak < 20, (seconds, peak)


def test_three_million_shared_strings_are_refused_before_openpyxl_loads_them():
    """51 MB of shared strings (under the 64 MB unzipped limit, 200 KB zipped) are refused by the element
    count, < 10 s and < 20 MB: openpyxl loads every shared string when it opens the workbook."""
    data = _xlsx(_rows_xml(_survey_rows(3)), shared_strings="<si><t>a</t></si>" * 3_000_000)
    out, seconds, peak = _measured(lambda: read_survey(data, "strings.xlsx"))
    assert isinstance(out, InputError) and "XML elements; the limit is" in str(out), out
    assert seconds < 10 and peak < 20, (seconds, peak)


def test_cells_beyond_column_iv_and_too_many_cells_are_refused_by_name():
    """A value in column XFD is refused naming it (the reader takes A to IV); rows of lone XFD cells, each
    padded to 16 384 as read, are refused by the cell count long before 5 000 rows are padded."""
    rows = _rows_xml(_survey_rows(3)) + f'<row r="5"><c r="XFD5"><v>1</v></c></row>'
    with pytest.raises(InputError, match=r"survey row 5 \(sheet 'Survey'\): a value in column XFD"):
        read_survey(_xlsx(rows), "far.xlsx")
    far = _rows_xml(_survey_rows(3)) + "".join(f'<row r="{r}"><c r="XFD{r}" s="0"/></row>' for r in range(5, 5005))
    out, seconds, peak = _measured(lambda: read_survey(_xlsx(far), "far.xlsx"))
    assert isinstance(out, InputError) and f"more than {MAX_SHEET_CELLS:,} cells" in str(out), out
    assert seconds < 10 and peak < 40, (seconds, peak)


def test_long_text_in_a_sheet_row_is_refused_quickly():
    """Rows of twenty 1 500-character '[[[…' cells are refused (a row holds at most 2 000 characters of text,
    as a text line), < 2 s; the header search's bracket regexes took about 1.5 s per such row."""
    rows = [["[" * 1500] * 20 for _ in range(5)] + _survey_rows(3)
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"survey row 1 \(sheet 'Survey'\) holds 30,000 characters of text"):
        read_survey(_xlsx(_rows_xml(rows)), "brackets.xlsx")
    assert time.perf_counter() - t0 < 2


def test_hookload_workbook_has_the_survey_checks():
    """The hookload reader shares the survey's workbook checks: a valid workbook whose sheet unzips to
    ~80 MB is refused by its unzipped size in < 1 s, and a sheet declaring A1:XFD2001 reads its 2 000 points
    with bounded memory (before, it had no unzipped-size check and padded rows like the survey reader)."""
    bomb = _xlsx('<row><c><v>0</v></c></row>' * 3_000_000, title="HL")
    assert len(bomb) < 5 * MB
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"measured-hookload spreadsheet unpacks to .* MB; the limit is 64 MB"):
        read_measured(bomb, "bomb.xlsx")
    assert time.perf_counter() - t0 < 1.0
    rows = [["Bit depth (m)", "Hookload (kN)", "Mode"]] + [[100.0 + i, 500.0, "PU"] for i in range(2000)]
    data = _xlsx(_rows_xml(rows), dimension="A1:XFD2001", title="HL")
    measured, seconds, peak = _measured(lambda: read_measured(data, "hl.xlsx"))
    assert not isinstance(measured, Exception), measured
    assert len(measured) == 2000 and seconds < 10 and peak < 30, (seconds, peak)
    assert measured.notes[0] == "header on row 1 (sheet 'HL')"


# ---------------------------------------------------------------------------------------- text files
def test_long_bracket_lines_above_the_header_are_read_quickly():
    """60 lines of 1 999 '[' (the line limit is 2 000) before the header: the header search's bracket regexes
    are quadratic in a cell's length (17 s for the survey reader, 5.5 s for the hookload reader). Header cells
    longer than 100 characters are not column names, so both now answer in < 2 s."""
    data = (("[" * 1999 + "\n") * 60 + "MD,Inc,Azi\n0,0,0\n100,1,1\n").encode()
    for read in (read_survey, read_measured):
        t0 = time.perf_counter()
        with pytest.raises(InputError, match="in the first 60 lines"):
            read(data, "brackets.csv")
        assert time.perf_counter() - t0 < 2, read.__name__


def test_survey_station_limit_is_exact_and_checked_before_parsing():
    """MAX_SURVEY_STATIONS stations load; one more is refused naming the limit; 50 000 lines are refused from
    the line count, before any line is split, in < 1 s (they loaded, and 200 000 took two minutes in the
    dashboard)."""
    def text(n):
        return ("MD,Inc,Azi\n" + "".join(f"{0.5 * i:.1f},1,30\n" for i in range(n))).encode()

    assert len(read_survey(text(MAX_SURVEY_STATIONS), "max.csv").md) == MAX_SURVEY_STATIONS
    with pytest.raises(InputError, match=f"{MAX_SURVEY_STATIONS + 1:,} stations or more; the limit is "
                                         f"{MAX_SURVEY_STATIONS:,}"):
        read_survey(text(MAX_SURVEY_STATIONS + 1), "over.csv")
    big = text(50_000)
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=f"50,000 lines below the header on survey line 1; the limit is "
                                         f"{MAX_SURVEY_STATIONS:,} stations"):
        read_survey(big, "big.csv")
    assert time.perf_counter() - t0 < 1.0


def test_las_and_xlsx_surveys_over_the_station_limit_are_refused():
    """A LAS file of 50 000 stations is refused from its ~A line count before lasio parses it (< 1 s); an
    XLSX of MAX_SURVEY_STATIONS + 1 stations is refused naming the limit."""
    las = ("~V\nVERS. 2.0 :\nWRAP. NO :\n~W\nSTRT.M 0 :\nSTOP.M 1 :\nSTEP.M 0 :\nNULL. -999.25 :\n"
           "~C\nDEPT.M :\nINC.DEG :\nAZI.DEG :\n~A\n"
           + "".join(f"{0.5 * i:.1f} 1 30\n" for i in range(50_000))).encode()
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"LAS ~ASCII section: 50,000 stations or more; the limit is"):
        read_survey(las, "big.las")
    assert time.perf_counter() - t0 < 1.0
    data = _xlsx(_rows_xml(_survey_rows(MAX_SURVEY_STATIONS + 1)))
    with pytest.raises(InputError, match=f"{MAX_SURVEY_STATIONS + 1:,} stations or more"):
        read_survey(data, "big.xlsx")


def test_hookload_point_limit():
    """MAX_HOOKLOAD_POINTS points load; one more is refused naming the limit; 50 000 lines are refused from
    the line count in < 1 s (the hookload reader had no line limits at all)."""
    def text(n):
        return ("Bit depth (m),Hookload (kN),Mode\n" + "".join(f"{100 + i},500,PU\n" for i in range(n))).encode()

    assert len(read_measured(text(MAX_HOOKLOAD_POINTS), "max.csv")) == MAX_HOOKLOAD_POINTS
    with pytest.raises(InputError, match=f"{MAX_HOOKLOAD_POINTS + 1:,} data rows below the header on line 1; "
                                         f"the limit is {MAX_HOOKLOAD_POINTS:,}"):
        read_measured(text(MAX_HOOKLOAD_POINTS + 1), "over.csv")
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=f"non-blank lines, so more than {MAX_HOOKLOAD_POINTS:,} data rows"):
        read_measured(text(50_000), "big.csv")
    assert time.perf_counter() - t0 < 1.0
    with pytest.raises(InputError, match="measured-hookload line 2 is 3,000 characters long"):
        read_measured(b"Bit depth (m),Hookload (kN),Mode\n" + b"1" * 3000 + b"\n", "long.csv")


# ---------------------------------------------------------------------------------------- dashboard
@pytest.fixture(scope="module")
def app():
    from dashboard.app import App

    return App()


def _served_doc(monkeypatch):
    """A bokeh Document that looks served (it has a session context) and queues its next-tick callbacks,
    so `uploads.off_loop` takes its threaded path; returns (doc, queue)."""
    from bokeh.document import Document

    doc, queue = Document(), []
    context = SimpleNamespace(id="test-session", server_context=None, request=None)
    monkeypatch.setattr(doc, "_session_context", lambda: context)
    monkeypatch.setattr(doc, "add_next_tick_callback", queue.append)
    return doc, queue


def _run_ticks(doc, queue, timeout=20.0):
    """Wait for the worker's answer and run it as the event loop would."""
    from panel.io.state import set_curdoc

    t0 = time.perf_counter()
    while not queue and time.perf_counter() - t0 < timeout:
        time.sleep(0.01)
    assert queue, "the worker thread did not answer"
    with set_curdoc(doc):
        while queue:
            queue.pop(0)()


def test_hookload_upload_is_read_in_a_worker_thread(app, monkeypatch):
    """Served, a hookload upload is read in a worker thread, not in the upload callback; the points appear when
    the answer comes back on the event loop. A refused file then keeps them and says why, by name."""
    from panel.io.state import set_curdoc

    view = app.torque_drag
    threads = []
    real = hookloads.read_measured

    def spy(data, filename=None):
        threads.append(threading.current_thread())
        return real(data, filename)

    monkeypatch.setattr(hookloads, "read_measured", spy)
    doc, queue = _served_doc(monkeypatch)
    good = b"Bit depth (m),Hookload (kN),Mode\n3000,500,PU\n3100,510,PU\n"
    view.upload.filename = "rig.csv"
    with set_curdoc(doc):
        view._on_upload(SimpleNamespace(new=good))
    _run_ticks(doc, queue)
    assert threads and threads[-1] is not threading.main_thread()
    assert view.measured is not None and len(view.measured) == 2
    too_many = ("Bit depth (m),Hookload (kN),Mode\n"
                + "".join(f"{100 + i},500,PU\n" for i in range(MAX_HOOKLOAD_POINTS + 1))).encode()
    view.upload.filename = "huge.csv"
    with set_curdoc(doc):
        view._on_upload(SimpleNamespace(new=too_many))
    _run_ticks(doc, queue)
    assert threads[-1] is not threading.main_thread()
    assert len(view.measured) == 2 and app.session.alert_kind == "danger"
    assert "previous points kept" in app.session.alert and f"the limit is {MAX_HOOKLOAD_POINTS:,}" in app.session.alert


def test_survey_upload_over_the_station_limit_keeps_the_trajectory(app):
    """A survey upload of 50 000 stations is refused with the reader's message; the trajectory stays."""
    view = app.trajectory
    before = app.session.trajectory
    big = ("MD,Inc,Azi\n" + "".join(f"{0.5 * i:.1f},1,30\n" for i in range(50_000))).encode()
    view._on_upload(SimpleNamespace(new={"big.csv": big}))
    assert app.session.trajectory is before and app.session.alert_kind == "danger"
    assert "refused, previous trajectory kept" in app.session.alert
    assert f"the limit is {MAX_SURVEY_STATIONS:,} stations" in app.session.alert


def test_inline_survey_of_too_many_stations_is_refused_before_its_rows_are_read():
    """A case whose inline survey has 550 000 stations (the probe's: it froze the dashboard's loop 15 s, every
    later edit 36 s) is refused by name, in well under a second: the count is checked before the rows."""
    import time

    from engine.case import load_case, parse_case

    doc = load_case(STUDY).document
    doc["survey"] = {"stations": [[0.0, 0.0, 0.0]] * 550_000}
    t0 = time.monotonic()
    with pytest.raises(InputError, match=r"survey.stations: 550,000 stations or more; the limit is 10,000"):
        parse_case(doc)
    assert time.monotonic() - t0 < 1.0
