"""The `detf` command line, run as a user would (a subprocess), with its exit codes."""
import json


import pandas as pd
import pytest

from conftest import STUDY_CASE
from support.cli import detf

QUICK = ["--set", "numerics.duration=3s", "--set", "numerics.transient=1s"]


def test_td_prints_hookload_and_writes_profile(tmp_path):
    """`detf td` prints a JSON summary with the hookload and writes tension/contact along MD to CSV, from the
    surface (MD 0, tension = hookload) to the bit (tension = −WOB in slack-off)."""
    out = tmp_path / "td.csv"
    r = detf("td", STUDY_CASE, "--mode", "slackoff", "--out", out)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    profile = pd.read_csv(out)
    assert profile["md_m"].iloc[0] == 0 and profile["md_m"].iloc[-1] == pytest.approx(4134)
    assert profile["tension_N"].iloc[0] == pytest.approx(summary["hookload_N"])
    assert profile["tension_N"].iloc[-1] == pytest.approx(-60e3)


def test_td_field_units(tmp_path):
    """--units field reports klbf: the same hookload as SI divided by 4448.22 N/klbf."""
    si = json.loads(detf("td", STUDY_CASE, "--mode", "pickup").stdout)
    field = json.loads(detf("td", STUDY_CASE, "--mode", "pickup", "--units", "field").stdout)
    assert field["hookload_klbf"] == pytest.approx(si["hookload_N"] / 4448.2216152605, rel=1e-9)


def test_simulate_summary_and_series(tmp_path):
    """`detf simulate` reports both mean WOBs, DETF = their difference, and writes both WOB series."""
    out = tmp_path / "wob.csv"
    r = detf("simulate", STUDY_CASE, *QUICK, "--out", out)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["detf_N"] == pytest.approx(s["mean_wob_with_tool_N"] - s["mean_wob_without_tool_N"])
    assert s["detf_err_N"] > 0
    series = pd.read_csv(out)
    assert {"time_s", "wob_with_tool_N", "wob_without_tool_N"} <= set(series.columns)
    assert series["time_s"].iloc[-1] == pytest.approx(3.0)


def test_sweep_values_with_units_and_series(tmp_path):
    """`detf sweep` over force with unit values and a series of two stiffnesses: one row per pair, progress
    on stderr, the requested values in SI in the table."""
    out = tmp_path / "sweep.csv"
    r = detf("sweep", STUDY_CASE, *QUICK, "--param", "oscillator.force_amplitude", "--values", "5kN,20kN",
             "--series", "oscillator.shock_tool_stiffness=1e7,4e7", "--out", out)
    assert r.returncode == 0, r.stderr
    t = pd.read_csv(out)
    assert len(t) == 4
    assert sorted(t["oscillator.force_amplitude_N"].unique()) == [5000.0, 20000.0]
    assert "run 1/" in r.stderr


def test_placement_sweep_gives_quarter_wave_lines_and_recommendation():
    """A placement sweep's summary carries the quarter-wave lines and a recommendation ≥ 75 m from the bit."""
    r = detf("sweep", STUDY_CASE, *QUICK, "--param", "oscillator.distance_from_bit", "--values", "50:250:100")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    q = s["quarter_wave"]
    assert q["peaks_m"][0] < q["dips_m"][0] < q["peaks_m"][1]
    assert q["peaks_m"][0] == pytest.approx(q["wavelength_m"] / 4, rel=0.05)
    assert s["recommendation"]["distance_from_bit_m"] in (50.0, 150.0, 250.0)
    assert "from the bit" in s["recommendation"]["reason"]


@pytest.mark.parametrize("args,message", [
    (["td", "missing.json"], "case file 'missing.json': No such file"),
    (["td", STUDY_CASE, "--set", "drilling.wob=60kg"], "drilling.wob: '60kg' is not a force"),
    (["td", STUDY_CASE, "--set", "drilling.wobb=60kN"], "unknown key"),
    (["sweep", STUDY_CASE, "--param", "oscillator.colour", "--values", "1,2"], "not a numeric key"),
    (["sweep", STUDY_CASE, "--param", "oscillator.frequency", "--values", "20:10:1"], "STOP >= START"),
    (["sweep", STUDY_CASE, "--param", "string.1.joints", "--values", "10 m,20 m"], "'10 m' is not a plain number"),
    (["simulate", STUDY_CASE, "--set", "numerics.duration=10.05s"], "numerics.duration: only 10 samples"),
    # A unit typo: what is wrong in words, not pint's exception name ("(UndefinedUnitError)").
    (["td", STUDY_CASE, "--set", "drilling.wob=60 kilonewtonz"], "'kilonewtonz' is not a unit known here"),
    (["rigdata", STUDY_CASE, "--log", "x.csv", "--rpm-rotating", "abc"], "'abc' is not a unit known here"),
])
def test_bad_input_exits_2_with_one_line(args, message):
    """Bad input: exit code 2, a one-line message naming the problem on stderr, no traceback, nothing on stdout."""
    r = detf(*args)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert message in r.stderr
    assert "Traceback" not in r.stderr
    assert r.stdout == ""


def test_usage_error_exits_2():
    r = detf("simulate")
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("detf: error: "), r.stderr


def test_save_case_writes_the_effective_case(tmp_path):
    """--save-case writes the case as run, with the --set changes applied, loadable again by the CLI."""
    saved = tmp_path / "as_run.json"
    r = detf("td", STUDY_CASE, "--set", "oscillator.frequency=18Hz", "--save-case", saved)
    assert r.returncode == 0, r.stderr
    doc = json.loads(saved.read_text())
    assert doc["oscillator"]["frequency"] == 18.0
    again = detf("td", saved)
    assert again.returncode == 0
    assert json.loads(again.stdout)["hookload_N"] == pytest.approx(json.loads(r.stdout)["hookload_N"])


# ---------------------------------------- a case without a tool, progress in a log, field-unit wording, catalogue tools
def _case_without_tool(tmp_path):
    doc = json.loads(STUDY_CASE.read_text())
    doc.pop("oscillator")
    doc["survey"]["file"] = str((STUDY_CASE.parent / doc["survey"]["file"]).resolve())
    path = tmp_path / "no_tool.json"
    path.write_text(json.dumps(doc))
    return path


def test_td_and_baseline_simulate_run_without_an_oscillator_block(tmp_path):
    """T&D needs no tool: `detf td` on a case without an `oscillator` block exits 0 with the hookload;
    `simulate` runs the baseline only (a note says so); `sweep` exits 2 naming the missing block."""
    path = _case_without_tool(tmp_path)
    r = detf("td", path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["hookload_N"] > 0
    r = detf("simulate", path, *QUICK)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert "mean_wob_without_tool_N" in summary and "detf_N" not in summary
    assert "baseline run only" in r.stderr
    r = detf("sweep", path, "--param", "drilling.wob", "--values", "50kN,60kN", *QUICK)
    assert r.returncode == 2 and "oscillator: missing section" in r.stderr
    assert "Traceback" not in r.stderr


def test_progress_to_a_pipe_prints_lines_not_carriage_returns(tmp_path):
    """stderr is a pipe here (not a terminal): progress comes as whole lines (every 10 %), no '\\r'."""
    r = detf("simulate", STUDY_CASE, *QUICK, "--no-tool")
    assert r.returncode == 0, r.stderr
    assert "\r" not in r.stderr
    lines = [x for x in r.stderr.splitlines() if x.startswith("baseline (no tool):")]
    assert lines[-1].endswith("100 %") and len(lines) >= 3


def test_recommendation_text_in_field_units(tmp_path):
    """`sweep --units field` words the recommendation in ft and klbf (the engine's numbers are SI): the
    distance in the text equals the JSON's distance_from_bit_ft, and no 'kN' or ' m ' appears."""
    r = detf("sweep", STUDY_CASE, "--param", "oscillator.distance_from_bit", "--values", "75:300:75",
             "--units", "field", *QUICK)
    assert r.returncode == 0, r.stderr
    rec = json.loads(r.stdout)["recommendation"]
    text = rec["reason"]
    assert f"{rec['distance_from_bit_ft']:,.0f} ft from the bit" in text
    assert "klbf" in text and "kN" not in text and " m " not in text and " m," not in text


CATALOGUE_TOOL = ["--set", "oscillator.catalogue=osc-675", "--set", "oscillator.frequency=none",
                  "--set", "oscillator.force_amplitude=none", "--set", "oscillator.shock_tool_stiffness=none"]


def test_simulate_with_a_catalogue_tool_follows_the_flow_rate(tmp_path):
    """With a catalogue tool and no explicit frequency/force, `detf simulate` reports the frequency, force and
    pulse it derived from mud.flow_rate (and says so), and the DETF rises with the flow (more flow: a faster,
    stronger tool); the placement is given in the driller's words, and --gain-out writes the friction released
    along the string, whose budget closes on the DETF."""
    quick = ["--set", "numerics.duration=8s", "--set", "numerics.transient=2s"]
    runs = {}
    for q in ("25L/s", "35L/s"):
        gain = tmp_path / f"gain_{q[:2]}.csv"
        r = detf("simulate", STUDY_CASE, *quick, *CATALOGUE_TOOL, "--set", f"mud.flow_rate={q}", "--gain-out", gain)
        assert r.returncode == 0, r.stderr
        runs[q] = s = json.loads(r.stdout)
        assert s["tool"]["sources"]["frequency"].startswith("hydraulics (catalogue")
        assert s["placement"]["joints_below"] == 22
        profile = pd.read_csv(gain)
        assert {"md_m", "friction_released_N_per_m", "sliding_fraction_with_tool"} <= set(profile.columns)
        assert s["gain"]["budget"]["balance_N"] == pytest.approx(s["detf_N"], rel=1e-6)
    lo, hi = runs["25L/s"], runs["35L/s"]
    assert hi["tool"]["frequency_Hz"] == pytest.approx(1.4 * lo["tool"]["frequency_Hz"])
    assert hi["tool"]["force_amplitude_N"] == pytest.approx(1.96 * lo["tool"]["force_amplitude_N"])
    assert hi["detf_N"] > lo["detf_N"] + 10 * (hi["detf_err_N"] + lo["detf_err_N"])
    assert any("outside the tool's flow range" in w for w in lo["tool"]["warnings"])
