"""Tests for engine.readers.surveys: reading survey exports into metres/degrees, and errors.

The fixture files in tests/data/surveys/ were made by tests/data/surveys/make_survey_files.py
(seeded, so re-running it reproduces them). The known values below were copied from the files
as a person reading them would see them.
"""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import DATA as TEST_DATA
from engine.errors import InputError
from engine.readers.surveys import SurveyTable, read_survey, write_survey_csv
from engine.readers.tables import FT_TO_M, MAX_SURVEY_BYTES, USFT_TO_M

DATA = TEST_DATA / "surveys"


def _notes(table: SurveyTable) -> str:
    return "\n".join(table.notes)


def _check_arrays(table: SurveyTable, n: int) -> None:
    for a in (table.md, table.inc, table.azi):
        assert isinstance(a, np.ndarray)
        assert a.dtype == np.float64
        assert a.shape == (n,)


# ------------------------------------------------------------------------------------------
# Real-looking exports


def test_compass_survey_report_in_feet():
    """Compass 'Survey Report' CSV: 11 preamble lines skipped, header with '( ft )' units,
    grid azimuth column used, footer ignored; MD equals the file's ft values x 0.3048 and
    Inc/Azi equal the file's values (parsed here independently with the csv module)."""
    path = DATA / "compass_survey_report_ft.csv"
    lines = path.read_text(encoding="utf-8").splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("Measured Depth")) + 1
    end = lines.index("", start)
    rows = [[float(v) for v in r[:3]] for r in csv.reader(lines[start:end])]
    expected = np.array(rows)

    table = read_survey(path)

    _check_arrays(table, 51)
    assert table.source_md_unit == "ft"
    np.testing.assert_allclose(table.md, expected[:, 0] * 0.3048, rtol=1e-12)
    np.testing.assert_array_equal(table.inc, expected[:, 1])
    np.testing.assert_array_equal(table.azi, expected[:, 2])
    assert table.md[-1] == pytest.approx(6000.0 * 0.3048)  # last station, 6000 ft
    notes = _notes(table)
    assert "skipped 11 preamble lines" in notes
    assert "column 'Azimuth Grid ( deg )' used as azimuth" in notes
    assert "MD converted from ft" in notes
    assert "data ends at blank line 64" in notes  # before "End of report"


def test_mwd_contractor_csv_in_metres():
    """MWD contractor CSV (CRLF, 'MD[m],Incl[deg],Azim[deg]', comment column with text):
    47 stations, MD in m unchanged, known values at the tie-in, line 24 and the last line."""
    table = read_survey(DATA / "mwd_contractor_m.csv")

    _check_arrays(table, 47)
    assert table.source_md_unit == "m"
    assert (table.md[0], table.inc[0], table.azi[0]) == (0.0, 0.0, 0.0)
    assert (table.md[1], table.inc[1], table.azi[1]) == (140.0, 0.53, 50.53)
    assert (table.md[19], table.inc[19], table.azi[19]) == (900.0, 49.00, 248.52)  # line 24
    assert (table.md[-1], table.inc[-1], table.azi[-1]) == (1710.0, 89.59, 248.29)
    assert "column 'Incl[deg]' used as inclination" in _notes(table)
    assert "converted" not in _notes(table)


def test_tsv_with_units_row():
    """Gyro TSV whose units ('ft deg deg ...') are on the row under the header: the unit is
    taken from that row, MD is converted from ft, and 'Azi True' is used as azimuth."""
    table = read_survey(DATA / "gyro_units_row.tsv")

    _check_arrays(table, 46)
    assert table.source_md_unit == "ft"
    assert table.md[1] == pytest.approx(500.0 * FT_TO_M, rel=1e-12)
    assert (table.inc[1], table.azi[1]) == (0.35, 227.60)
    assert table.md[19] == pytest.approx(3500.0 * FT_TO_M, rel=1e-12)  # file line 25
    assert (table.inc[19], table.azi[19]) == (45.42, 11.64)
    assert table.md[-1] == pytest.approx(6050.0 * FT_TO_M, rel=1e-12)
    notes = _notes(table)
    assert "units row on survey line 5" in notes
    assert "column 'Azi True' used as azimuth (true north)" in notes


def test_semicolon_csv_with_decimal_commas():
    """European semicolon CSV in Windows-1252 with decimal commas and '.' thousands
    ('1.050,00' is 1050.0 m): values as in the file, unit m from 'MD [m]'."""
    table = read_survey(DATA / "semicolon_decimal_comma.csv")

    _check_arrays(table, 45)
    assert table.source_md_unit == "m"
    assert (table.md[1], table.inc[1], table.azi[1]) == (150.0, 0.27, 195.10)
    assert (table.md[19], table.inc[19], table.azi[19]) == (1050.0, 44.87, 304.26)  # line 25
    assert (table.md[-1], table.inc[-1], table.azi[-1]) == (1950.0, 89.02, 305.55)
    assert "decimal commas" in _notes(table)


def test_xlsx_with_title_block_prefers_true_azimuth():
    """XLSX with a 6-row title block (merged title, well data), header on row 7 with both
    'Azi Grid (°)' and 'Azi True (°)', and a footer row: true azimuth is used and noted."""
    table = read_survey(DATA / "survey_title_block.xlsx")

    _check_arrays(table, 44)
    assert table.source_md_unit == "m"
    assert (table.md[1], table.inc[1], table.azi[1]) == (150.0, 0.11, 156.45)  # row 9
    assert (table.md[19], table.inc[19], table.azi[19]) == (930.0, 48.73, 159.85)  # row 27
    assert (table.md[-1], table.inc[-1], table.azi[-1]) == (1650.0, 90.2, 159.48)  # row 51
    notes = _notes(table)
    assert "skipped 6 title rows" in notes
    assert "column 'Azi True (°)' used as azimuth (true north); ignored 'Azi Grid (°)'" in notes


def test_xlsx_from_uploaded_bytes_matches_path():
    """The same XLSX given as bytes (an upload), with or without a filename, reads the same."""
    from_path = read_survey(DATA / "survey_title_block.xlsx")
    blob = (DATA / "survey_title_block.xlsx").read_bytes()
    for name in ("upload.xlsx", None):
        from_bytes = read_survey(blob, filename=name)
        np.testing.assert_array_equal(from_bytes.md, from_path.md)
        np.testing.assert_array_equal(from_bytes.azi, from_path.azi)


def test_las_survey():
    """LAS 2.0 with DEPT.M / INCL.DEG / AZIM.DEG curves: 41 stations, unit m from the curve."""
    table = read_survey(DATA / "survey_las20.las")

    _check_arrays(table, 41)
    assert table.source_md_unit == "m"
    assert (table.md[1], table.inc[1], table.azi[1]) == (250.0, 0.46, 117.32)
    assert (table.md[19], table.inc[19], table.azi[19]) == (1010.0, 50.29, 44.94)  # line 48
    assert (table.md[-1], table.inc[-1], table.azi[-1]) == (1640.0, 88.26, 44.47)


def test_las_detected_from_content_of_bytes():
    """LAS bytes without a filename are recognised by their leading '~V'."""
    table = read_survey((DATA / "survey_las20.las").read_bytes())
    assert len(table.md) == 41


def test_whitespace_txt_with_units_row_and_rules():
    """Fixed-column TXT: multi-word header names ('Measured Depth'), a '(m) (°) (°)' units
    row, dashed rule lines and an 'End of survey' footer."""
    table = read_survey(DATA / "survey_whitespace.txt")

    _check_arrays(table, 44)
    assert table.source_md_unit == "m"
    assert (table.md[1], table.inc[1], table.azi[1]) == (100.0, 0.12, 342.22)
    assert (table.md[19], table.inc[19], table.azi[19]) == (780.0, 46.76, 74.52)  # line 26
    assert (table.md[-1], table.inc[-1], table.azi[-1]) == (1500.0, 86.37, 74.65)
    assert "column 'Measured Depth' used as measured depth" in _notes(table)


# ------------------------------------------------------------------------------------------
# Bad files


def test_bad_non_numeric_inclination():
    """'n/a' in the inclination column on file line 14 -> InputError naming line 14, the
    inclination column 'Inc (deg)' and the bad value."""
    with pytest.raises(InputError) as err:
        read_survey(DATA / "bad_non_numeric_inc.csv")
    message = str(err.value)
    assert "line 14" in message
    assert "inclination" in message and "'Inc (deg)'" in message
    assert "'n/a' is not a number" in message


def test_bad_no_md_column():
    """A header with TVD but no MD -> InputError saying no measured-depth column was found
    (TVD is not taken for MD)."""
    with pytest.raises(InputError, match="no column for measured depth found"):
        read_survey(DATA / "bad_no_md_column.csv")


def test_bad_single_data_row():
    """Only one station (line 5) -> InputError naming the line and asking for two stations."""
    with pytest.raises(InputError, match=r"only one survey data row \(survey line 5\)"):
        read_survey(DATA / "bad_single_row.csv")


@pytest.mark.parametrize("text, line, column, reason", [
    ("MD,Inc,Azi\n0,0,0\n100,NaN,45\n", 3, "'Inc'", "'NaN' is not a number"),
    ("MD,Inc,Azi\n0,0,0\n100,1.5,\n", 3, "'Azi'", "azimuth is empty"),
    ("MD,Inc,Azi\n0,0,0\n100,1.5,45\n1x0,2,45\n", 4, "'MD'", "'1x0' is not a number"),
    ("MD,Inc,Azi\n0,0,0\nabc,2,45\n", 3, "'MD'", "measured depth 'abc' is not a number"),
    ("MD;Inc;Azi\n0;0;0\n100;1,5;4O,5\n", 3, "'Azi'", "'4O,5' is not a number"),
    ("MD\tInc\tAzi\n0\t0\t0\n100\tinf\t45\n", 3, "'Inc'", "'inf' is not a number"),
])
def test_bad_cells_name_line_and_column(text, line, column, reason):
    """A bad MD/Inc/Azi cell (NaN, empty, typo, inf) -> InputError with the 1-based line
    number, the column header and the reason."""
    with pytest.raises(InputError) as err:
        read_survey(text.encode(), filename="survey.csv")
    message = str(err.value)
    assert f"survey line {line}:" in message
    assert column in message
    assert reason in message


def test_bad_cell_in_xlsx_names_row_and_column(tmp_path):
    """A text cell in the inclination column of a spreadsheet -> InputError naming the
    spreadsheet row, the sheet, the column letter and header."""
    import openpyxl

    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Sheet1"
    ws.append(["Survey listing"])
    ws.append(["MD (ft)", "Incl", "Azim"])
    ws.append([0, 0, 0])
    ws.append([100, "1.2.5", 45])
    path = tmp_path / "bad.xlsx"
    wb.save(path)
    with pytest.raises(InputError) as err:
        read_survey(path)
    message = str(err.value)
    assert "row 4 (sheet 'Sheet1')" in message
    assert "column B 'Incl'" in message
    assert "'1.2.5' is not a number" in message


def test_las_null_value_names_line():
    """A -999.25 (NULL) inclination in the LAS ~A section -> InputError with its file line."""
    text = (DATA / "survey_las20.las").read_text()
    assert "      530.00        3.05" in text  # station on line 32
    bad = text.replace("      530.00        3.05", "      530.00     -999.25")
    with pytest.raises(InputError, match=r"survey line 32: inclination is missing .*'INCL'"):
        read_survey(bad.encode(), filename="bad.las")


@pytest.mark.parametrize("text, match", [
    ("", "survey file is empty"),
    ("\n\n  \n", "survey file is empty"),
    ("MD,Inc,Azi\n", "no survey data rows found below the header on survey line 1"),
    ("MD,Azi\n0,0\n10,5\n", "survey line 1: .*no column for inclination"),
    ("MD,Inc,TVD\n0,0,0\n10,1,10\n", "survey line 1: the header has no azimuth column"),
    ("Well A-1\n0,0,0\n100,1,2\n", "no column for measured depth found"),
    ("MD,Inc,Azi\n0,0,0\n100,5,1,5,45,0\n", "survey line 3: 6 fields .* decimal comma"),
    ("MD (km),Inc,Azi\n0,0,0\n1,1,1\n", "'km' is not supported"),
    ("MD,Inc (grad),Azi\n0,0,0\n1,1,1\n", "'grad' is ambiguous"),
])
def test_bad_structure(text, match):
    """Empty files, header without data, missing inclination/azimuth/MD columns, decimal
    commas inside a comma CSV, unsupported or ambiguous units -> InputError."""
    with pytest.raises(InputError, match=match):
        read_survey(text.encode(), filename="survey.csv")


def test_oversize_bytes_refused():
    """A 7.3 MB upload is refused before parsing: 'survey file is 7.3 MB; the limit is 5 MB'."""
    blob = b"MD,Inc,Azi\n" + b"0" * int(7.3 * 1024 * 1024)
    with pytest.raises(InputError, match=r"^survey file is 7\.3 MB; the limit is 5 MB$"):
        read_survey(blob, filename="big.csv")


def test_oversize_path_refused(tmp_path):
    """A file on disk just above MAX_SURVEY_BYTES is refused (without reading it); exactly
    MAX_SURVEY_BYTES is not refused for its size."""
    path = tmp_path / "big.csv"
    with path.open("wb") as f:
        f.truncate(MAX_SURVEY_BYTES + 1)  # sparse file
    with pytest.raises(InputError, match=r"survey file is 5\.000 MB; the limit is 5 MB"):
        read_survey(path)
    ok = tmp_path / "ok.csv"
    body = b"MD,Inc,Azi\n0,0,0\n100,1,2\n"
    ok.write_bytes(body + b" " * (MAX_SURVEY_BYTES - len(body)))
    assert len(read_survey(ok).md) == 2


def test_missing_file_and_legacy_xls():
    """A path that does not exist, and a legacy OLE2 .xls, give InputError with a hint."""
    with pytest.raises(InputError, match="not found"):
        read_survey(DATA / "does_not_exist.csv")
    with pytest.raises(InputError, match=r"legacy Excel \.xls .* save the survey as \.xlsx"):
        read_survey(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + b"\x00" * 512, filename="s.xls")


# ------------------------------------------------------------------------------------------
# Units, notes and other spellings


def test_units_usft_rad_gon_converted():
    """'MD (US ft)' is converted with 1200/3937 m/ft, 'Inc (rad)' and 'Azi (gon)' to degrees,
    and each conversion is noted."""
    text = "MD (US ft)\tInc (rad)\tAzi (gon)\n0\t0\t0\n1000\t0.5\t100\n"
    table = read_survey(text.encode(), filename="s.tsv")
    assert table.source_md_unit == "usft"
    assert table.md[1] == pytest.approx(1000 * USFT_TO_M, rel=1e-15)
    assert table.inc[1] == pytest.approx(math.degrees(0.5), rel=1e-15)
    assert table.azi[1] == pytest.approx(90.0, rel=1e-15)
    notes = _notes(table)
    assert "inclination converted from radians" in notes
    assert "azimuth converted from gon" in notes


def test_md_unit_argument_and_default():
    """With no unit in the file: md_unit='ft' is applied; without it metres are assumed and
    noted. A unit in the file wins over md_unit, and the disagreement is noted. An unknown
    md_unit is an InputError."""
    blob = b"MD,Inc,Azi\n0,0,0\n100,1,2\n"
    t_ft = read_survey(blob, filename="s.csv", md_unit="ft")
    assert t_ft.source_md_unit == "ft" and t_ft.md[1] == pytest.approx(30.48)
    t_m = read_survey(blob, filename="s.csv")
    assert t_m.source_md_unit == "m" and t_m.md[1] == 100.0
    assert "metres assumed" in _notes(t_m)
    t_hdr = read_survey(b"MD [m],Inc,Azi\n0,0,0\n100,1,2\n", filename="s.csv", md_unit="ft")
    assert t_hdr.md[1] == 100.0 and "md_unit='ft' ignored" in _notes(t_hdr)
    with pytest.raises(InputError, match="md_unit 'yd' is not recognised"):
        read_survey(blob, filename="s.csv", md_unit="yd")


def test_unit_from_preamble_line():
    """'Depth Units: Feet' above the header is used when the header has no unit."""
    text = "Well X-1\nDepth Units: Feet\n\nMD,Inc,Azi\n0,0,0\n100,1,2\n"
    table = read_survey(text.encode(), filename="s.csv")
    assert table.source_md_unit == "ft"
    assert table.md[1] == pytest.approx(100 * FT_TO_M)


def test_thousands_separators_and_footer():
    """'1,234.5' in a whitespace TXT reads as 1234.5 (noted); a 'Total: ...' footer line ends
    the data and is noted; single-spaced 'MD (ft) Inc (deg) Azi (deg)' header is split right."""
    text = ("MD (ft) Inc (deg) Azi (deg) TVD (ft)\n"
            "   0.0   0.00   0.00     0.0\n"
            "1,234.5  12.50  45.00  1,230.1\n"
            "2,000.0  30.00  46.00  1,960.0\n"
            "Total: 3 stations\n")
    table = read_survey(text.encode(), filename="s.txt")
    np.testing.assert_allclose(table.md, np.array([0.0, 1234.5, 2000.0]) * FT_TO_M, rtol=1e-15)
    np.testing.assert_array_equal(table.inc, [0.0, 12.5, 30.0])
    notes = _notes(table)
    assert "thousands separators removed" in notes
    assert "data ends at footer line 5 ('Total: 3 stations')" in notes


def test_blank_line_ends_data_and_is_noted():
    """Data stops at the first blank line after data; later data-like lines are reported in
    the notes, not read."""
    table = read_survey(b"MD,Inc,Azi\n0,0,0\n100,1,2\n\n200,3,4\n", filename="s.csv")
    assert table.md.tolist() == [0.0, 100.0]
    assert "data ends at blank line 4; 1 later non-blank line(s) ignored, 1 of which look " \
           "like survey data" in _notes(table)


@pytest.mark.parametrize("header, azi_expected, note", [
    ("MD,Inc,Azimuth Grid,Azimuth True", 3.0, "'Azimuth True' used as azimuth (true north)"),
    ("MD,Inc,Azi (grid),Azi", 3.0, "'Azi' used as azimuth; ignored 'Azi (grid)'"),
    ("MD RKB (m),Incl.,DIR", 2.0, "'DIR' used as azimuth"),
    ("Depth MD,Angle,Direction", 2.0, "'Direction' used as azimuth"),
])
def test_azimuth_choice(header, azi_expected, note):
    """True azimuth beats unqualified beats grid; the choice is noted; other spellings work."""
    width = header.count(",") + 1
    rows = ",".join(["0"] * width) + "\n" + ",".join(["100", "1", "2", "3"][:width]) + "\n"
    table = read_survey(f"{header}\n{rows}".encode(), filename="s.csv")
    assert table.azi[1] == azi_expected
    assert note in _notes(table)


def test_utf16_and_bom_text():
    """UTF-16 (Windows 'Unicode text') and UTF-8 with BOM exports are decoded."""
    text = "MD (m)\tInc (°)\tAzi (°)\r\n0\t0\t0\r\n100\t1\t2\r\n"
    for blob in (text.encode("utf-16"), text.encode("utf-8-sig")):
        table = read_survey(blob, filename="s.txt")
        assert table.md.tolist() == [0.0, 100.0] and table.azi.tolist() == [0.0, 2.0]


# ------------------------------------------------------------------------------------------
# Writing and round trips


def test_write_survey_csv_round_trip(tmp_path):
    """write_survey_csv writes 'md_m,inc_deg,azi_deg' and read_survey reads it back exactly,
    from a SurveyTable, from a tuple of arrays and from a mapping."""
    table = read_survey(DATA / "compass_survey_report_ft.csv")
    path = write_survey_csv(table, tmp_path / "out.csv")
    assert path.read_text().splitlines()[0] == "md_m,inc_deg,azi_deg"
    back = read_survey(path)
    assert back.source_md_unit == "m"
    np.testing.assert_array_equal(back.md, table.md)
    np.testing.assert_array_equal(back.inc, table.inc)
    np.testing.assert_array_equal(back.azi, table.azi)
    write_survey_csv((table.md, table.inc, table.azi), tmp_path / "t.csv")
    write_survey_csv({"md": table.md, "inc": table.inc, "azi": table.azi}, tmp_path / "d.csv")
    assert (tmp_path / "t.csv").read_text() == (tmp_path / "d.csv").read_text() \
        == path.read_text()
    with pytest.raises(InputError, match="lengths differ"):
        write_survey_csv(([0.0, 1.0], [0.0], [0.0, 1.0]), tmp_path / "bad.csv")


MD_HEADERS = ["MD", "MD[{u}]", "MD ({u})", "Measured Depth ( {u} )", "Measured Depth",
              "MDepth", "Depth MD", "DEPT", "DMEA", "md_{u}"]
INC_HEADERS = ["Inc", "Incl", "Inclination", "INC (deg)", "Incl.", "Angle", "Inc [°]"]
AZI_HEADERS = ["Azi", "Azim", "Azimuth", "Azimuth Grid ( deg )", "Azimuth True", "Azi (grid)",
               "AZ", "Direction", "DIR"]
UNITS = {"m": 1.0, "ft": FT_TO_M, "usft": USFT_TO_M, "feet": FT_TO_M}

finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def surveys(draw):
    n = draw(st.integers(min_value=2, max_value=40))
    start = draw(st.floats(min_value=0.0, max_value=5000.0, **finite))
    steps = draw(st.lists(st.floats(min_value=0.01, max_value=500.0, **finite),
                          min_size=n - 1, max_size=n - 1))
    md = np.concatenate([[start], start + np.cumsum(steps)])
    inc = draw(st.lists(st.floats(min_value=0.0, max_value=180.0, **finite),
                        min_size=n, max_size=n))
    azi = draw(st.lists(st.floats(min_value=0.0, max_value=360.0, exclude_max=True, **finite),
                        min_size=n, max_size=n))
    return md, np.array(inc), np.array(azi)


@settings(max_examples=150, deadline=None)
@given(survey=surveys(), md_header=st.sampled_from(MD_HEADERS),
       inc_header=st.sampled_from(INC_HEADERS), azi_header=st.sampled_from(AZI_HEADERS),
       unit=st.sampled_from(sorted(UNITS)), delimiter=st.sampled_from([",", "\t", ";", "  "]),
       preamble=st.integers(min_value=0, max_value=8), extra_column=st.booleans())
def test_round_trip_random_survey(survey, md_header, inc_header, azi_header, unit, delimiter,
                                  preamble, extra_column):
    """A random survey (strictly increasing MD, inc in [0, 180], azi in [0, 360)) written as
    CSV/TSV/semicolon/two-space-separated text with a random header spelling, MD unit,
    preamble and an extra TVD column reads back to within 1e-9 relative (MD in metres)."""
    md, inc, azi = survey
    header_md = md_header.format(u=unit)
    has_unit = "{u}" in md_header
    names = [header_md, inc_header, azi_header] + (["TVD"] if extra_column else [])
    lines = [f"Preamble line {k}: Demo Well" for k in range(preamble)]
    lines.append(delimiter.join(names))
    for row in zip(md, inc, azi):
        cells = [repr(float(v)) for v in row] + (["0.0"] if extra_column else [])
        lines.append(delimiter.join(cells))
    blob = ("\n".join(lines) + "\n").encode()

    # A file without a unit gets it from md_unit; the reader must not need that otherwise.
    table = read_survey(blob, filename="random.csv", md_unit=None if has_unit else unit)

    np.testing.assert_allclose(table.md, md * UNITS[unit], rtol=1e-9, atol=0)
    np.testing.assert_allclose(table.inc, inc, rtol=1e-9, atol=0)
    np.testing.assert_allclose(table.azi, azi, rtol=1e-9, atol=0)
    assert table.source_md_unit == {"feet": "ft"}.get(unit, unit)
