"""`detf pressure` as a user runs it: the budget as JSON (its terms adding up to the standpipe pressure), the
field units, the CSV, a `warning:` line beyond the pump's limit (exit 0), and exit 2 with one line on stderr
for bad input; `detf td` prints the same hydraulic warnings."""
import json

import pytest

from conftest import STUDY_CASE
from support.cli import detf

PSI = 6894.757293168


def run_json(*args):
    r = detf("pressure", STUDY_CASE, *args)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), r.stderr


def test_budget_json_adds_up_and_field_units_are_psi():
    """The terms add up to the standpipe pressure (SI, Pa), and --units field writes the same figures in psi."""
    si, _ = run_json()
    assert si["standpipe_pressure_Pa"] == pytest.approx(sum(t["pressure_Pa"] for t in si["terms"]), rel=1e-12)
    assert {t["kind"] for t in si["terms"]} >= {"surface", "bore", "tool", "bit", "annulus"}
    field, _ = run_json("--units", "field")
    assert field["standpipe_pressure_psi"] == pytest.approx(si["standpipe_pressure_Pa"] / PSI, rel=1e-9)


def test_flow_rate_option_and_csv(tmp_path):
    """--flow-rate 25L/s budgets 0.025 m³/s, less than at the case's 30 L/s; --out writes the terms as CSV."""
    base, _ = run_json()
    low, _ = run_json("--flow-rate", "25L/s", "--out", tmp_path / "budget.csv")
    assert low["flow_rate_m3_per_s"] == pytest.approx(0.025)
    assert low["standpipe_pressure_Pa"] < base["standpipe_pressure_Pa"]
    lines = (tmp_path / "budget.csv").read_text().splitlines()
    assert lines[0].startswith("kind,label,pressure_Pa") and len(lines) == len(base["terms"]) + 1


def test_beyond_the_pump_limit_is_a_warning_naming_it():
    """A 3000 psi pump under a ~3300 psi budget: exit 0, a `warning:` line naming rig.max_pump_pressure, the
    warning in the JSON, and the window's high end set by the pump."""
    out, err = run_json("--set", "rig.max_pump_pressure=3000psi", "--set", "oscillator.catalogue=osc-675")
    assert any(line.startswith("warning:") and "rig.max_pump_pressure" in line for line in err.splitlines())
    assert any("rig.max_pump_pressure" in w for w in out["warnings"])
    assert out["flow_window"]["limits"]["high"] == "rig.max_pump_pressure"
    ok, err = run_json("--set", "rig.max_pump_pressure=6000psi")
    assert ok["warnings"] == [] and "warning:" not in err


@pytest.mark.parametrize("args, words", [
    (("--flow-rate", "5 kg"), "--flow-rate"),
    (("--flow-rate", "500 L/s"), "--flow-rate"),
    (("--set", "bit.nozzles=3x40"), "bit.nozzles"),
    (("--set", "rig.surface_case=7"), "rig.surface_case"),
    (("--set", "mwd.pulse_frequency_band=5:1"), "mwd.pulse_frequency_band"),
    (("--set", "mud.plastic_viscosity=0"), "mud.plastic_viscosity"),
])
def test_bad_input_exits_2_with_one_line(args, words):
    """Bad input: exit 2, one line on stderr naming what is wrong, nothing on stdout."""
    r = detf("pressure", STUDY_CASE, *args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("detf: error:") and words in lines[0]


def test_td_prints_the_hydraulic_warnings():
    """`detf td` with a telemetry band holding the tool's 3rd harmonic: a `warning:` line and the JSON's
    warnings list."""
    r = detf("td", STUDY_CASE, "--set", "mwd.pulse_frequency_band=40:50Hz")
    assert r.returncode == 0, r.stderr
    assert any(line.startswith("warning:") and "harmonic 3" in line for line in r.stderr.splitlines())
    assert any("harmonic 3" in w for w in json.loads(r.stdout)["warnings"])


PRESSURE_KEYS = ["rig.max_pump_pressure", "rig.max_flow_rate", "rig.surface_case", "bit.tfa", "bit.nozzles",
                 "bit.discharge_coefficient", "motor.no_load_pressure_drop", "motor.flow_rate_ref",
                 "motor.density_ref", "motor.differential_pressure", "mwd.pulse_frequency_band", "mwd.pulse_width",
                 "mwd.distance_from_bit", "mwd.harmonics", "mwd.placement_limit", "mud.plastic_viscosity",
                 "mud.yield_point", "mud.flow_rate"]


def test_hostile_values_of_the_new_keys_exit_0_or_2():
    """`detf pressure` and `detf td` with hostile --set values of the budget's and the MWD's keys and hostile
    --flow-rate values: exit 0, or exit 2 with one `detf: error:` line and nothing on stdout; never an internal
    error. Hypothesis, seeded (derandomize), 60 examples, in-process (engine.cli.main) for speed."""
    import contextlib
    import io

    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from engine import cli

    text = st.one_of(st.sampled_from(["3x14", "14,14,12", "0:0 Hz", "5:1", "[1, 2]", "1e400", "nan", "-1", "0",
                                      "3x", "x14", "99x14", "0.5:3 Hz", "3000 psi", "1e-9 m^2", "30 L/s",
                                      "1e30 psi", "2 kg", "", "true", "14,14,14,14,14,14,14,14,14,14,14,14,14,14,"
                                      "14,14,14,14,14,14,14"]),
                     st.text(alphabet="0123456789.,:xX eE+-HzLspi/m", max_size=20))

    @settings(derandomize=True, deadline=None, suppress_health_check=list(HealthCheck), database=None,
              max_examples=60)
    @given(pairs=st.lists(st.tuples(st.sampled_from(PRESSURE_KEYS), text), min_size=1, max_size=3),
           flow=st.none() | text, command=st.sampled_from(["pressure", "td"]))
    def check(pairs, flow, command):
        argv = [command, str(STUDY_CASE)]
        for k, v in pairs:
            argv += ["--set", f"{k}={v}"]
        if flow is not None and command == "pressure":
            argv += ["--flow-rate", flow]
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = cli.main(argv)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 2
        assert "Traceback" not in err.getvalue()
        assert code in (0, 2), err.getvalue()[-500:]
        if code == 2:
            lines = [x for x in err.getvalue().splitlines() if x.startswith("detf:")]
            assert len(lines) == 1 and lines[0].startswith("detf: error:") and out.getvalue() == ""
        else:
            json.loads(out.getvalue())
    check()


def test_flow_rate_rescales_every_tools_frequency_for_the_mwd_check():
    """Two catalogue tools following the flow (15.2 Hz at the case's 30 L/s): at --flow-rate 20L/s both pulse
    at 10.1 Hz, inside a 9-11 Hz MWD band, so each tool gets its own band warning (before, only the lowest
    tool's frequency was rescaled and the upper tool was checked at 15.2 Hz, outside the band)."""
    from conftest import REPO

    tools = []
    for i in (0, 1):
        tools += ["--set", f"oscillators.{i}.catalogue=osc-675", "--set", f"oscillators.{i}.frequency=none",
                  "--set", f"oscillators.{i}.force_amplitude=none"]
    args = ("pressure", REPO / "data" / "cases" / "study_two_tools.json", *tools,
            "--set", "mwd.pulse_frequency_band=9:11Hz")
    r = detf(*args, "--flow-rate", "20L/s")
    assert r.returncode == 0, r.stderr
    band = [w for w in json.loads(r.stdout)["warnings"] if "telemetry band" in w]
    assert len(band) == 2 and any(w.startswith("oscillators[0]") for w in band) \
        and any(w.startswith("oscillators[1]") for w in band), band
    assert all("10.1 Hz" in w for w in band), band
    r = detf(*args)  # at the case's 30 L/s neither tool (15.2 Hz, harmonics 30.4 and 45.6 Hz) is in the band
    assert r.returncode == 0, r.stderr
    assert not [w for w in json.loads(r.stdout)["warnings"] if "telemetry band" in w]
