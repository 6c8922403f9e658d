"""The case file: units at the edge, validation naming the key, round trip, and the component library."""
import json
import math

import pytest

from engine.case import load_case, parse_case, save_case, set_in_document
from engine.errors import InputError
from engine.well.string import STEEL_RHO, Component, insert_oscillator, lay_out, load_library
from engine.units import to_si

from conftest import STUDY_CASE, deep, straight_well_document


@pytest.fixture()
def doc():
    return straight_well_document()


def test_study_case_loads_in_si(study_case):
    """The shipped case: units converted at load (60 kN -> 60000 N, 6.5 m/h -> 1.806e-3 m/s, 23.52 lb/ft ->
    35.0 kg/m), string from the bit up reaching the surface, tool 201 m behind the bit."""
    c = study_case
    assert c.drilling.wob == 60e3
    assert c.drilling.rop_ref == pytest.approx(6.5 / 3600)
    assert c.string[1].linear_mass == pytest.approx(23.52 * 0.45359237 / 0.3048)
    assert c.hole.bit_diameter == pytest.approx(0.2159)
    assert c.oscillator.distance_from_bit == 201.0
    assert c.mud.plastic_viscosity == pytest.approx(0.035)
    segs = lay_out(c.string, c.bit_depth)
    assert segs[-1].top == c.bit_depth
    assert c.string[0].length == pytest.approx(3 * 9.14)


@pytest.mark.parametrize("text,dimension,si", [
    ("60 kN", "force", 60e3), ("13.5 klbf", "force", 13.5e3 * 4.4482216152605), ("6.5 m/h", "speed", 6.5 / 3600),
    ("19.5 lb/ft", "linear_mass", 19.5 * 1.48816394), ("10.4 ppg", "density", 10.4 * 119.826427),
    ("9.5 in", "length", 0.2413), ("35 cP", "viscosity", 0.035), ("18Hz", "frequency", 18.0),
    ("2e7 N/m", "stiffness", 2e7), ("600 gpm", "flow_rate", 600 * 3.785411784e-3 / 60), ("75", "length", 75.0),
])
def test_units_convert_to_si(text, dimension, si):
    """Field and SI spellings convert to SI base units (reference factors from NIST SP 811), to 1e-6."""
    assert to_si(text, dimension, "k") == pytest.approx(si, rel=1e-6)


@pytest.mark.parametrize("path,value,match", [
    ("drilling.wob", "60 kg", "drilling.wob: '60 kg' is not a force"),
    ("hole.friction_open", 1.5, "hole.friction_open: 1.5 is above the allowed maximum"),
    ("oscillator.frequency", "fast", "oscillator.frequency: cannot read 'fast'"),
    ("oscillator.force_model", "magic", "oscillator.force_model: 'magic' is not one of pulser, pump_open"),
    ("numerics.element_length", -1, "numerics.element_length: -1 is below"),
    ("mud.density", "1.25 kg/m^3", "mud.density"),
    ("string.0.linear_mass", "35 kN", "string\\[0\\].linear_mass: '35 kN' is not a linear mass"),
    ("string.0.id", "6 in", "string\\[0\\].id: 152.4 mm is not less than the OD"),
    ("string.0.od", "10 in", "string\\[0\\].od: 254 mm does not fit the 215.9 mm hole"),
    ("drilling.wob_threshold", "60 kN", "drilling.wob_threshold: must be below drilling.wob"),
    ("numerics.sample_interval", "1 s", "numerics.duration: only 4 samples"),
    ("oscillator.frequency", "900 rpm", "oscillator.frequency: give the frequency in Hz"),
    ("hole.friction_open", "35 %", None),
])
def test_bad_values_are_refused_naming_the_key(doc, path, value, match):
    """Each bad value raises InputError whose message starts with the key (match None: accepted)."""
    if match is None:
        assert parse_case(set_in_document(doc, path, value)).hole.friction_open == pytest.approx(0.35)
        return
    with pytest.raises(InputError, match=match):
        parse_case(set_in_document(doc, path, value))


@pytest.mark.parametrize("path,value,key,row", [
    ("hole.friction_open", 1.5, "hole.friction_open", None),
    ("drilling.wob", "60 kg", "drilling.wob", None),
    ("string.0.linear_mass", "35 kN", "string[0].linear_mass", 0),
    ("string.0.od", "10 in", "string[0].od", 0),
    ("numerics.sample_interval", "1 s", "numerics.duration", None),
    ("survey.stations", [[0, 0, 0], [500, "x", 0]], "survey.stations", 1),
])
def test_a_refusal_carries_its_key_and_row(doc, path, value, key, row):
    """The InputError says as fields what its message says in words: `key` as the message spells it, `row`
    the 0-based list index (a component, a survey station; the message counts stations from 1). The
    dashboard points at the input from these, never from the text."""
    if path == "survey.stations":  # not a key --set reaches: the stations are replaced whole
        doc = dict(doc, survey={"stations": value})
    else:
        doc = set_in_document(doc, path, value)
    with pytest.raises(InputError) as refused:
        parse_case(doc)
    assert (refused.value.key, refused.value.row) == (key, row)
    assert str(refused.value).startswith(key)


def test_setting_joints_keeps_the_joint_length(study_case):
    """--set string.1.joints=250 changes the count and keeps the joint length (9.14 m): 2285 m of DP."""
    c = study_case.with_value("string.1.joints", 250)
    assert c.string[1].length == pytest.approx(250 * 9.14)


def test_unknown_and_missing_keys_are_refused(doc):
    """An unknown key (a typo) is refused rather than ignored; a missing required key is named."""
    bad = deep(doc)
    bad["drilling"]["wob_tresh"] = 5e3
    with pytest.raises(InputError, match="drilling.wob_tresh: unknown key"):
        parse_case(bad)
    bad = deep(doc)
    del bad["hole"]["friction_open"]
    with pytest.raises(InputError, match="hole.friction_open: missing required key"):
        parse_case(bad)
    bad = deep(doc)
    bad["colour"] = "red"
    with pytest.raises(InputError, match="colour: unknown key"):
        parse_case(bad)
    bad = deep(doc)
    del bad["drilling"]
    with pytest.raises(InputError, match="drilling: missing required key"):
        parse_case(bad)


def test_string_must_reach_the_bit(doc):
    """A string shorter than the hole (no 'to surface' component) is refused with both lengths named."""
    bad = deep(doc)
    bad["string"] = [{"name": "DP", "od": 0.127, "id": 0.1086, "length": 500.0, "linear_mass": 35.0}]
    with pytest.raises(InputError, match="components total 500 m but the bit is at 1000 m"):
        parse_case(bad)


def test_defaults_that_touch_the_physics_are_reported(doc):
    """Leaving out the tool's mass uses a default and says so; nothing physical is defaulted silently."""
    d = deep(doc)
    del d["oscillator"]["linear_mass"]
    case = parse_case(d)
    assert any("oscillator.linear_mass not given" in n for n in case.notes)


def test_round_trip_through_json(tmp_path, study_case):
    """save_case writes SI numbers with the survey inline; loading it gives the same case (same content key)."""
    path = tmp_path / "saved.json"
    save_case(study_case, path)
    again = load_case(path)
    assert again.key == study_case.key
    assert json.loads(path.read_text())["drilling"]["wob"] == 60000.0


def test_bad_json_names_the_line(tmp_path):
    p = tmp_path / "broken.json"
    p.write_text('{"name": "x",\n "bit_depth": }')
    with pytest.raises(InputError, match="not valid JSON \\(line 2"):
        load_case(p)


def test_library_components_are_physically_plausible():
    """Every library part: its linear mass lies between the plain tube and a solid bar of its OD + 25 %
    (tool joints), each has a source, and the 5" DP's adjusted weight is 15–35 % above its tube."""
    lib = load_library()
    assert len(lib) >= 9
    for name, rec in lib.items():
        assert rec.get("source"), name
        c = Component(name=name, od=to_si(rec["od"], "length", name), id=to_si(rec["id"], "length", name),
                      linear_mass=to_si(rec["linear_mass"], "linear_mass", name), length=1.0)
        assert c.mass_warning() is None, c.mass_warning()
    dp = lib["5in DP 19.5ppf S-135 NC50"]
    m = to_si(dp["linear_mass"], "linear_mass", "dp")
    tube = STEEL_RHO * math.pi / 4 * (0.127**2 - (4.276 * 0.0254) ** 2)
    assert 1.15 < m / tube < 1.35


def test_oscillator_replaces_the_pipe_it_sits_in(study_case):
    """Inserting the tool at 201 m keeps the string length and puts pulser body and shock tool at [201, 209] m."""
    segs = lay_out(study_case.string, study_case.bit_depth)
    with_tool = insert_oscillator(segs, study_case.oscillator)
    assert with_tool[-1].top == segs[-1].top
    assert sum(s.length for s in with_tool) == pytest.approx(study_case.bit_depth)
    tool = [s for s in with_tool if s.component.kind == "oscillator"]
    assert tool[0].bottom == 201.0 and tool[-1].top == 209.0
    with pytest.raises(InputError, match="above surface"):
        insert_oscillator(segs, study_case.with_value("oscillator.distance_from_bit", 5000.0).oscillator)


def test_study_case_file_is_valid_json_with_contract_keys():
    """The contract keys other tools read are present in the shipped case."""
    d = json.loads(STUDY_CASE.read_text())
    for key in ("name", "survey", "bit_depth", "hole", "mud", "string", "oscillator", "drilling", "numerics"):
        assert key in d
    assert {"distance_from_bit", "force_amplitude", "frequency", "shock_tool_stiffness", "force_model"} <= set(
        d["oscillator"])


# -------------------------------------------- what a case may hold or leave out: parts at gauge, no tool, a study block
def test_at_gauge_parts_are_accepted_and_only_a_larger_od_is_refused(doc):
    """A bit or stabiliser with OD equal to the hole (215.9 mm in a 215.9 mm hole) is a normal BHA entry;
    1 mm more than the hole is refused naming the row (engine rows are 0-based)."""
    ok = deep(doc)
    ok["string"].insert(0, {"name": "bit", "kind": "bit", "od": 0.2159, "id": 0.05, "length": 0.3,
                            "linear_mass": 200.0})
    ok["oscillator"]["od"] = 0.2159
    case = parse_case(ok)
    assert case.string[0].od == case.hole.bit_diameter
    bad = deep(ok)
    bad["string"][0]["od"] = 0.2169
    with pytest.raises(InputError, match=r"string\[0\]\.od: 216.9 mm does not fit the 215.9 mm hole"):
        parse_case(bad)


def test_a_case_without_an_oscillator_is_valid_for_td_and_refused_for_detf(doc):
    """No `oscillator` block: the case loads (Case.oscillator is None, saved without the block), T&D runs
    on the bare string, and DETF / sweeps / a tool run are refused with a message naming the block."""
    from engine import study

    d = deep(doc)
    del d["oscillator"]
    case = parse_case(d)
    assert case.oscillator is None and "oscillator" not in case.document
    assert parse_case(case.document).key == case.key
    td = study.torque_drag(case)
    assert td.hookload > 0
    for call in (lambda: study.detf(case), lambda: study.sweep(case, "drilling.wob", [40e3]),
                 lambda: study.simulate(case, with_tool=True)):
        with pytest.raises(InputError, match="oscillator: missing section"):
            call()


def test_study_block_is_validated_and_kept_in_the_document(doc):
    """The optional `study` block (sweep set-up) is normalised to SI (units allowed), kept in the saved
    document, and refused naming the key when wrong: unknown key, a values list without its parameter, a
    parameter that is not a numeric key, a stop before the start."""
    d = deep(doc)
    d["study"] = {"placement_start": "75 m", "placement_stop": 450, "placement_step": "25 m",
                  "sweep_param": "oscillator.frequency", "sweep_values": ["10 Hz", 15, 20],
                  "series_param": "oscillator.shock_tool_stiffness", "series_values": ["20 MN/m", 4e7]}
    case = parse_case(d)
    assert case.study == {"placement_start": 75.0, "placement_stop": 450.0, "placement_step": 25.0,
                          "sweep_param": "oscillator.frequency", "sweep_values": [10.0, 15.0, 20.0],
                          "series_param": "oscillator.shock_tool_stiffness", "series_values": [2e7, 4e7]}
    assert parse_case(case.document).study == case.study
    for block, match in [({"placement_begin": 75}, "study.placement_begin: unknown key"),
                         ({"sweep_values": [1, 2]}, "study.sweep_param: sweep_param and sweep_values go together"),
                         ({"sweep_param": "oscillator.force_model", "sweep_values": [1]}, "study.sweep_param"),
                         ({"placement_start": 300, "placement_stop": 100}, "study.placement_stop"),
                         ({"sweep_param": "oscillator.frequency", "sweep_values": ["3 m"]}, r"study.sweep_values\[0\]")]:
        bad = deep(doc)
        bad["study"] = block
        with pytest.raises(InputError, match=match):
            parse_case(bad)
