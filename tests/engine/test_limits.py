"""Hostile and careless input to the engine: each is refused quickly, with one message naming the problem.

Times are bounds, not benchmarks: each is ~100x what the refusal takes on a quiet machine, so a loaded CI
box passes, and each is far below what the unbounded code took (seconds to minutes).
"""
from __future__ import annotations

import io
import json
import os
import time
import zipfile

import pytest

from conftest import STUDY_CASE, straight_well_document
from engine import limits, study
from engine.case import NO_FILES, case_json, load_case, parse_case
from engine.errors import InputError
from engine.readers.surveys import read_survey
from engine.readers.tables import MAX_FIELD_CHARS, MAX_LINE_CHARS
from engine.units import to_si


# ------------------------------------------------------------------------------------------ quantities
@pytest.mark.parametrize("text", ["10**10**10 m", "10**10**10", "9**9**9 kN", "2**100000 m", "(10**9)**(10**9) m"])
def test_power_towers_are_refused_at_once(text):
    """pint evaluates '10**10**10 m' as a 10-billion-digit integer (minutes on the event loop); the grammar
    refuses it before pint sees it, well under 0.1 s."""
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="bit_depth: cannot read"):
        to_si(text, "length", "bit_depth")
    assert time.perf_counter() - t0 < 0.1


@pytest.mark.parametrize("text,dimension", [("60,5 kN", "force"), ("1.5,2 m", "length"), ("1,000 m", "length")])
def test_decimal_commas_are_refused_not_misread(text, dimension):
    """pint reads '60,5 kN' as 605 kN and '1.5,2 m' as 1.52 m; both are refused, with a hint."""
    with pytest.raises(InputError, match="use a decimal point"):
        to_si(text, dimension, "drilling.wob")


def test_an_angle_is_not_a_friction_factor():
    """'0.35 deg' is dimensionless to pint (0.0061); as a friction factor it is refused. '25 %' still works."""
    with pytest.raises(InputError, match="hole.friction_open: '0.35 deg' is not a plain number"):
        to_si("0.35 deg", "dimensionless", "hole.friction_open")
    assert to_si("25 %", "dimensionless", "hole.friction_open") == pytest.approx(0.25)


def test_long_quantity_text_is_refused_and_not_echoed():
    """A 100 000-character value is refused by its length; the message quotes at most 40 characters of it."""
    with pytest.raises(InputError) as err:
        to_si("1" * 100_000 + " m", "length", "bit_depth")
    assert "too long" in str(err.value) and len(str(err.value)) < 200


def test_units_still_read():
    """The grammar keeps what drillers write: units with powers, slashes, the degree sign, oilfield names."""
    assert to_si("13.5klbf", "force", "k") == pytest.approx(60050.99, rel=1e-6)
    assert to_si("15 lbf/100ft²", "pressure", "k") == pytest.approx(7.182, rel=1e-3)
    assert to_si("1e3 kg/m^3", "density", "k") == 1000.0
    assert to_si("2 bbl/min", "flow_rate", "k") == pytest.approx(0.0052996, rel=1e-4)
    assert to_si("30°", "angle", "k") == 30.0
    assert to_si("-5 m", "length", "k") == -5.0


def test_huge_integers_are_refused():
    """A JSON integer of 400 digits does not fit a float: refused (float() would raise OverflowError)."""
    with pytest.raises(InputError, match="too large"):
        to_si(10 ** 400, "length", "bit_depth")


# ------------------------------------------------------------------------------------------ surveys
def test_20k_digit_survey_cell_is_refused_fast():
    """A 20 000-digit MD cell made the number regex backtrack for ~13 s; the line bound refuses it at once."""
    data = b"MD,Inc,Azi\n0,0,0\n" + b"1" * 20_000 + b"x,1,1\n100,1,1\n"
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="survey line 3 is 20,005 characters long"):
        read_survey(data, "x.csv")
    assert time.perf_counter() - t0 < 0.5


def test_long_number_cell_is_refused_naming_row_and_column():
    data = b"MD,Inc,Azi\n0,0,0\n" + b"1" * (MAX_FIELD_CHARS + 60) + b",1,1\n100,1,1\n"
    with pytest.raises(InputError, match=r"survey line 3: measured depth cell is 100 characters long.*'MD'"):
        read_survey(data, "x.csv")


def test_long_runs_of_spaces_in_a_preamble_are_bounded():
    """A preamble line of 1 990 spaces then text reads in well under a second (quadratic regexes are bounded
    by MAX_LINE_CHARS); a longer one is refused."""
    ok = b"Well   x\n" + b" " * (MAX_LINE_CHARS - 10) + b"x\nMD Inc Azi\n0 0 0\n100 1 1\n"
    t0 = time.perf_counter()
    assert len(read_survey(ok, "x.txt").md) == 2
    assert time.perf_counter() - t0 < 1.0
    with pytest.raises(InputError, match="characters long"):
        read_survey(b"Well\n" + b" " * 30_000 + b"x\nMD Inc Azi\n0 0 0\n100 1 1\n", "x.txt")


def test_xlsx_zip_bomb_is_refused_before_unpacking():
    """A workbook whose sheet unpacks to ~100 MB (3 M rows) is refused from the zip's directory, in < 1 s."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("[Content_Types].xml", "<Types/>")
        z.writestr("xl/worksheets/sheet1.xml", "<row><c><v>0</v></c></row>" * 3_000_000)
    data = buf.getvalue()
    assert len(data) < 5 * 2**20
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="unpacks to .* MB; the limit is 64 MB"):
        read_survey(data, "bomb.xlsx")
    assert time.perf_counter() - t0 < 1.0


def test_odd_utf16_is_refused():
    with pytest.raises(InputError, match="not valid UTF-16"):
        read_survey(b"\xff\xfeM\x00D\x00,", "x.csv")


# ------------------------------------------------------------------------------------------ case files
def _doc_with_survey_file(name):
    doc = straight_well_document()
    doc["survey"] = {"file": name}
    return doc


@pytest.mark.parametrize("name", ["/etc/passwd", "../../../../etc/hostname", "/dev/zero", "survey.csv", None])
def test_uploaded_case_may_not_name_a_file(name):
    """In the dashboard (NO_FILES) every survey.file is refused with the same message: it reveals nothing about
    which paths exist."""
    with pytest.raises(InputError) as err:
        parse_case(_doc_with_survey_file(name), base_dir=NO_FILES)
    assert str(err.value) == ("survey.file: a case opened here must carry its survey inline ('stations'); "
                              "upload the survey file in the Trajectory tab instead")


@pytest.mark.parametrize("name", ["/dev/zero", "/dev/urandom", "/tmp"])
def test_cli_survey_file_must_be_a_regular_file(name):
    with pytest.raises(InputError, match="is not a regular file"):
        parse_case(_doc_with_survey_file(name), base_dir="/")


def test_cli_survey_file_fifo_does_not_block(tmp_path):
    fifo = tmp_path / "survey.csv"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="is not a regular file"):
        parse_case(_doc_with_survey_file("survey.csv"), base_dir=tmp_path)


def test_case_file_from_a_device_or_too_big(tmp_path):
    with pytest.raises(InputError, match="not a regular file"):
        load_case("/dev/zero")
    big = tmp_path / "big.json"
    with big.open("wb") as f:
        f.truncate(11 * 2**20)
    with pytest.raises(InputError, match="the limit is 10 MB"):
        load_case(big)


@pytest.mark.parametrize("data,message", [
    (b"[" * 100_000 + b"]" * 100_000, "nests too deeply"),
    (b'{"a": ' + b"9" * 5000 + b"}", "number too long"),
    ("{\"name\": \"Müller\"}".encode("latin-1"), "not UTF-8 text"),
])
def test_case_json_refusals(data, message):
    with pytest.raises(InputError, match=message):
        case_json(data, "x.json")


def test_utf16_case_reads():
    doc = json.loads(STUDY_CASE.read_text())
    assert case_json(json.dumps(doc).encode("utf-16"), "x.json") == doc


def test_mud_denser_than_the_string_is_refused():
    """Mud at least as dense as a component makes it float (a hookload of -2 MN): refused, naming both."""
    doc = straight_well_document()
    doc["string"][0]["density"] = 1500.0
    doc["mud"]["density"] = 1600.0
    with pytest.raises(InputError, match=r"mud.density: 1600 kg/m³ is not less than string\[0\].density 1500"):
        parse_case(doc)


def test_long_names_are_refused():
    doc = straight_well_document()
    doc["name"] = "x" * 10_000
    with pytest.raises(InputError, match="name: 10,000 characters; at most 200"):
        parse_case(doc)


# ------------------------------------------------------------------------------------------ run cost
@pytest.mark.parametrize("changes,message", [
    ({"numerics.element_length": 0.05}, "numerics.element_length: the run would need about"),
    ({"numerics.duration": 3600, "numerics.sample_interval": 1e-5}, "360,000,000 samples; the limit is"),
    ({"oscillator.shock_tool_stiffness": 1e11, "oscillator.linear_mass": 1.0}, "node-steps; the limit is"),
])
def test_run_cost_is_refused_before_the_run(study_case, changes, message):
    """Each of these ran for hours or took > 4 GB; now refused in well under a second, naming the input."""
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=message):
        study.build_model(study_case.with_values(changes))
    assert time.perf_counter() - t0 < 2.0


def test_thin_slow_pipe_at_200_hz_is_refused_before_the_mesh_is_built():
    """A thin pipe of slow material at 200 Hz is refined to millimetre elements (> 4 GB): refused by the node
    estimate, naming the frequency."""
    doc = straight_well_document(depth=5000.0)
    doc["string"][0].update(youngs_modulus=1e9, linear_mass=35.0)
    doc["oscillator"].update(frequency=200.0, youngs_modulus=1e9)
    with pytest.raises(InputError, match="oscillator.frequency .*mesh nodes; the limit is 20,000"):
        study.build_model(parse_case(doc))


def test_study_case_is_within_the_limits(study_case):
    m = study.build_model(study_case)
    cost = limits.check_run(m.n_nodes, m.dt, study_case.numerics.longest, study_case.numerics.sample_interval)
    assert cost.node_steps < limits.MAX_NODE_STEPS / 10


def test_sweep_size_is_limited(study_case):
    with pytest.raises(InputError, match="the sweep needs 2,000 runs .* the limit is 500"):
        study.sweep(study_case, "oscillator.frequency", [10.0] * 100, series=("oscillator.force_amplitude",
                                                                                [1e4] * 20))
