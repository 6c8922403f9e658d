"""Fuzzing the `detf` command line as a hostile or careless user would (a script or a server passes it what it got).

Every outcome must be exit 0, or exit 2 with ONE line on stderr naming the problem: never exit 1 (an
internal error), never a traceback, never a hang or a memory blow-up. Inputs: hostile values for --set
(power towers, huge integers, decimal commas, long and odd text), hostile case documents (a leaf replaced by
deep nesting, a 400-digit integer, null, a device as survey.file), raw bytes as the case file (UTF-16,
Latin-1, random), and --values/--series/--out/--workers for sweeps and td.

Hypothesis is seeded (derandomize) and bounded: ~300 examples in the default run, 10x under `-m slow`.
Most cases run in-process through `engine.cli.main` (fast); a few run as a subprocess under a 2 GB address
space limit and a 60 s timeout, for the real exit code.
"""
from __future__ import annotations

import contextlib
import io
import json
import resource
import subprocess
import sys
import time

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from conftest import REPO, straight_well_document
from engine import cli

TIME_LIMIT_S = 60.0
MEMORY_LIMIT = 2 * 2**30
FAST = settings(derandomize=True, deadline=None, suppress_health_check=list(HealthCheck), database=None,
                max_examples=80)
MORE = settings(FAST, max_examples=800)


def quick_document():
    """The straight-well case with runs of 0.2 s (a sweep point costs milliseconds)."""
    doc = straight_well_document(depth=600.0, duration=0.2, transient=0.1, sample_interval=0.002, blocks=2)
    doc["oscillator"]["distance_from_bit"] = 100.0
    return doc


def run_main(argv) -> tuple[int, str, str, float]:
    """`detf argv` in this process: (exit code, stdout, stderr, seconds)."""
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in argv])
        except SystemExit as exc:  # argparse: usage errors (2) and --help (0)
            code = exc.code if isinstance(exc.code, int) else 2
    return code, out.getvalue(), err.getvalue(), time.perf_counter() - t0


def check_outcome(code, stdout, stderr, seconds):
    assert seconds < TIME_LIMIT_S, f"took {seconds:.1f} s"
    assert "Traceback" not in stderr
    assert code in (0, 2), f"exit {code}: {stderr[-500:]}"
    if code == 2:
        lines = [l for l in stderr.splitlines() if l.strip() and not l.startswith(("note:", "run ", "\r"))]
        assert len(lines) == 1, stderr[-1000:]
        assert lines[0].startswith("detf: error: ") and len(lines[0]) < 1000, lines[0][:1000]  # no echo of kilobytes
        assert stdout == ""
    else:
        json.loads(stdout)


# ------------------------------------------------------------------------------------------ strategies
HOSTILE_TEXT = st.sampled_from([
    "10**10**10 m", "9**9**9", "2**64 kN", "60,5 kN", "1.5,2 m", "0.35 deg", "1e30", "-1e30", "1e400", "nan",
    "inf", "-inf", "__import__('os')", "<img src=x onerror=alert(1)>", "1" * 5000, "1" * 100_000 + " m", "",
    " ", "m", "kN kN kN", "1 m/s/s/s/s/s/s/s/s/s", "٣ m", "１２ m", "5 in", "-5 kN", "1_000", "0x10", "1e-400",
    "true", "false", "12 rpm", "18 Hz", "60 kg", "1e3 kg/m^3", "(1) m", "1 m ** 100", "1 m^9", "\x00", "\u202e1 m",
])
NUMBER_TEXT = st.one_of(st.integers(-10 ** 30, 10 ** 30).map(str), st.floats(allow_nan=True).map(repr),
                        st.text(alphabet="0123456789.,eE+- kNmsHz%°/^*", max_size=30))
VALUE_TEXT = st.one_of(HOSTILE_TEXT, NUMBER_TEXT, st.text(max_size=60))
KEYS = st.sampled_from([
    "bit_depth", "name", "hole.bit_diameter", "hole.friction_open", "hole.casing_shoe", "mud.density",
    "mud.flow_rate", "oscillator.frequency", "oscillator.distance_from_bit", "oscillator.shock_tool_stiffness",
    "oscillator.force_model", "drilling.wob", "drilling.wob_ref", "numerics.element_length", "numerics.duration",
    "numerics.sample_interval", "numerics.blocks", "numerics.bit_model", "numerics.contact_update",
    "string.0.od", "string.0.id", "string.0.length", "string.0.joints", "string.0.name", "string.9.od",
    "string.x.od", "nosuch", "hole", "hole.nosuch", "", ".", "a.b.c.d.e",
])


def _nest(depth):
    v = 1
    for _ in range(depth):
        v = [v]
    return v


HOSTILE_JSON = st.one_of(
    st.sampled_from([None, True, False, 0, -1, 10 ** 400, -(10 ** 400), 1e308, "", "x" * 5000, [], {},
                     {"file": "/dev/zero"}, {"file": "/dev/urandom"}, {"file": None}, {"file": "/etc/passwd"},
                     {"stations": [[0, 0, 0], [10 ** 400, 0, 0]]}, {"stations": "x"}, {"stations": [[0, 0]]}]),
    st.integers(min_value=1, max_value=5000).map(_nest),
    st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=40), VALUE_TEXT,
)


def _leaves(doc, prefix=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _leaves(v, prefix + (k,))
    elif isinstance(doc, list) and doc and isinstance(doc[0], dict):
        for i, v in enumerate(doc):
            yield from _leaves(v, prefix + (i,))
    yield prefix


LEAVES = [p for p in _leaves(quick_document()) if p]


def _replace(doc, path, value):
    """Set the leaf at `path`; if an earlier edit replaced a container on the way, the edit has nothing to
    land on and is dropped (the document is already hostile there)."""
    node = doc
    for p in path[:-1]:
        try:
            node = node[p]
        except (KeyError, IndexError, TypeError):
            return doc
    if isinstance(node, (dict, list)) and (isinstance(node, dict) or isinstance(path[-1], int) and path[-1] < len(node)):
        node[path[-1]] = value
    return doc


def _write(tmp_path_factory, data: bytes, name="case.json"):
    path = tmp_path_factory.mktemp("fuzz") / name
    path.write_bytes(data)
    return path


# ------------------------------------------------------------------------------------------ the suite
def _set_values(tmp_path_factory, pairs, wob):
    case = _write(tmp_path_factory, json.dumps(quick_document()).encode())
    argv = ["td", case]
    for k, v in pairs:
        argv += ["--set", f"{k}={v}"]
    if wob is not None:
        argv += ["--wob", wob]
    check_outcome(*run_main(argv))


@FAST
@given(pairs=st.lists(st.tuples(KEYS, VALUE_TEXT), max_size=3), wob=st.none() | VALUE_TEXT)
def test_td_with_hostile_set_values(tmp_path_factory, pairs, wob):
    """`detf td CASE --set KEY=VALUE ... [--wob W]`: every value outcome is exit 0 or 2 on one line."""
    _set_values(tmp_path_factory, pairs, wob)


@pytest.mark.slow
@MORE
@given(pairs=st.lists(st.tuples(KEYS, VALUE_TEXT), max_size=3), wob=st.none() | VALUE_TEXT)
def test_td_with_hostile_set_values_more(tmp_path_factory, pairs, wob):
    _set_values(tmp_path_factory, pairs, wob)


def _documents(tmp_path_factory, edits, encoding, extra):
    doc = quick_document()
    for path, value in edits:
        _replace(doc, LEAVES[path % len(LEAVES)], value)
    if extra is not None:
        doc[extra] = 1
    try:
        text = json.dumps(doc, ensure_ascii=False)
    except RecursionError:
        # Python's own encoder cannot write a value nested this deep; deep nesting in a case file is tested
        # from text in tests/engine/test_limits.py.
        assume(False)
    try:
        data = text.encode(encoding)
    except UnicodeEncodeError:
        data = text.encode("utf-8", errors="surrogatepass")
    check_outcome(*run_main(["td", _write(tmp_path_factory, data)]))


@FAST
@given(edits=st.lists(st.tuples(st.integers(0, 10_000), HOSTILE_JSON), min_size=1, max_size=3),
       encoding=st.sampled_from(["utf-8", "utf-8-sig", "utf-16", "latin-1", "cp1252"]),
       extra=st.none() | st.sampled_from(["colour", "survey_file", "__proto__"]))
def test_td_with_hostile_case_documents(tmp_path_factory, edits, encoding, extra):
    """A case file with a leaf replaced by something hostile, in several encodings."""
    _documents(tmp_path_factory, edits, encoding, extra)


@pytest.mark.slow
@MORE
@given(edits=st.lists(st.tuples(st.integers(0, 10_000), HOSTILE_JSON), min_size=1, max_size=3),
       encoding=st.sampled_from(["utf-8", "utf-8-sig", "utf-16", "latin-1", "cp1252"]),
       extra=st.none() | st.sampled_from(["colour", "survey_file", "__proto__"]))
def test_td_with_hostile_case_documents_more(tmp_path_factory, edits, encoding, extra):
    _documents(tmp_path_factory, edits, encoding, extra)


@FAST
@given(data=st.one_of(st.binary(max_size=2000), st.text(max_size=500).map(lambda t: t.encode("utf-8")),
                      st.sampled_from([b"[" * 200_000, b"{" * 50_000, b'{"name": ' + b"9" * 100_000 + b"}",
                                       b"\xff\xfe\x00", b"\xef\xbb\xbf{}", b"null", b"[]", b'"x"', b"1e999"])))
def test_raw_bytes_as_the_case_file(tmp_path_factory, data):
    check_outcome(*run_main(["simulate", _write(tmp_path_factory, data)]))


def _sweeps(tmp_path_factory, param, values, series, workers):
    case = _write(tmp_path_factory, json.dumps(quick_document()).encode())
    argv = ["sweep", case, "--param", param, "--values", values]
    if series is not None:
        argv += ["--series", series]
    if workers is not None:
        argv += ["--workers", workers]
    check_outcome(*run_main(argv))


SWEEP_VALUES = st.one_of(
    st.sampled_from(["1:1e300:1", "1:2:1e-300", "0:0:0", "5:1:1", "1:2", "1:2:3:4", ",,,", "", "1e400,2",
                     ",".join(["1"] * 5000), "1:2000:1", "10**10**10,1", "60,5", "90,100,110", "100:120:10",
                     "1:2:nan", "a:b:c"]),
    st.lists(NUMBER_TEXT, max_size=4).map(",".join))
SWEEP_SERIES = st.none() | st.sampled_from([
    "oscillator.force_amplitude=" + ",".join(str(1000 + i) for i in range(2000)), "drilling.wob=", "=1,2",
    "nosuch=1,2", "oscillator.force_amplitude", "oscillator.force_amplitude=5kN,10kN"])


@FAST
@given(param=st.sampled_from(["oscillator.distance_from_bit", "oscillator.frequency", "numerics.blocks",
                              "string.0.joints", "nosuch", "name"]),
       values=SWEEP_VALUES, series=SWEEP_SERIES,
       workers=st.none() | st.sampled_from(["0", "-1", "1000000", "x", "2"]))
def test_sweep_with_hostile_values(tmp_path_factory, param, values, series, workers):
    """Sweeps of absurd size are refused above the stated limit; small ones run (0.2 s runs)."""
    _sweeps(tmp_path_factory, param, values, series, workers)


@pytest.mark.parametrize("flag", ["--out", "--save-case"])
@pytest.mark.parametrize("where", ["missing/dir/x.csv", "DIR", "/proc/version"])
def test_outputs_that_cannot_be_written(tmp_path, flag, where):
    """--out/--save-case into a missing directory, onto a directory, or onto a file that cannot be written:
    exit 2 with one line, before any run."""
    case = tmp_path / "case.json"
    case.write_text(json.dumps(quick_document()))
    target = tmp_path if where == "DIR" else (tmp_path / where if not where.startswith("/") else where)
    code, out, err, seconds = run_main(["td", case, flag, target])
    check_outcome(code, out, err, seconds)
    assert code == 2


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


@pytest.mark.parametrize("name,setup", [
    ("dev_zero_survey", lambda d, t: d.update(survey={"file": "/dev/zero"})),
    ("urandom_survey", lambda d, t: d.update(survey={"file": "/dev/urandom"})),
    ("deep_nesting", lambda d, t: d.update(description=_nest(900))),
    ("huge_integer", lambda d, t: d.update(bit_depth=10 ** 400)),
    ("power_tower", lambda d, t: d.update(bit_depth="10**10**10 m")),
    ("digits_survey", lambda d, t: (t.joinpath("s.csv").write_bytes(b"MD,Inc,Azi\n0,0,0\n" + b"1" * 100_000
                                                                    + b",1,1\n"), d.update(survey={"file": "s.csv"}))),
])
def test_subprocess_exit_codes_under_time_and_memory_limits(tmp_path, name, setup):
    """The real `detf` process, limited to 2 GB of address space and 60 s: exit 2, one line, no traceback."""
    doc = quick_document()
    setup(doc, tmp_path)
    case = tmp_path / "case.json"
    case.write_text(json.dumps(doc))
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "engine", "td", str(case)], capture_output=True, text=True,
                       cwd=REPO, timeout=TIME_LIMIT_S, preexec_fn=_limit_memory)
    check_outcome(r.returncode, r.stdout, r.stderr, time.perf_counter() - t0)
    assert r.returncode == (0 if name == "deep_nesting" else 2)  # a nested description is kept as text
