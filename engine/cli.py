"""`detf` command line: simulate, sweep, td, broomstick and calibrate over a case file.

Exit codes: 0 ok, 2 bad input (one line on stderr, no traceback), 1 internal error.
Output is SI (N, m, s, m/s) unless --units field (klbf, ft, ft/h, lbf/ft).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import os
import sys
import warnings

import numpy as np

from engine.errors import InputError
from engine.limits import MAX_STUDY_RUNS
from engine.units import SI_UNIT, _cut, convert, to_si

# Output quantities: name -> dimension; unit per system.
OUTPUT_UNITS = {
    "si": {"force": "N", "length": "m", "speed": "m/s", "force_per_length": "N/m", "torque": "N*m",
           "frequency": "Hz", "stiffness": "N/m", "time": "s", "dimensionless": ""},
    "field": {"force": "klbf", "length": "ft", "speed": "ft/h", "force_per_length": "lbf/ft", "torque": "ft*lbf",
              "frequency": "Hz", "stiffness": "lbf/in", "time": "s", "dimensionless": ""},
}


class Output:
    """Converts SI values for printing and names each key with its unit."""

    def __init__(self, system: str):
        self.system = system
        self.units = OUTPUT_UNITS[system]

    def unit(self, dimension: str) -> str:
        return self.units.get(dimension, "")

    def name(self, base: str, dimension: str) -> str:
        unit = self.unit(dimension)
        return base if not unit else f"{base}_{unit.replace('/', '_per_').replace('*', '_')}"

    def value(self, x, dimension: str):
        unit = self.unit(dimension)
        if dimension == "torque":
            return float(x) if self.system == "si" else float(x) / 1.3558179483314004
        if not unit or dimension in ("dimensionless", "frequency", "time"):
            return float(x)
        return convert(float(x), dimension, unit)

    def param_name(self, key: str, dimension: str) -> str:
        """Column name for a swept case key: in output units where we have them, else labelled in SI."""
        if dimension in self.units:
            return self.name(key, dimension)
        unit = SI_UNIT.get(dimension, "")
        return key if not unit else f"{key}_{unit.replace('/', '_per_').replace('*', '_').replace('^', '')}"

    def param_array(self, x, dimension: str):
        return self.array(x, dimension) if dimension in self.units else np.asarray(x)

    def array(self, x: np.ndarray, dimension: str) -> np.ndarray:
        unit = self.unit(dimension)
        if not unit or dimension in ("dimensionless", "frequency", "time"):
            return np.asarray(x)
        return np.asarray(x) * convert(1.0, dimension, unit)


def parse_set(pairs):
    changes = {}
    for item in pairs or ():
        if "=" not in item:
            raise InputError(f"--set {item[:60]!r}: expected KEY=VALUE, e.g. oscillator.frequency=18Hz")
        key, value = item.split("=", 1)
        changes[key.strip()] = _number_or_text(value.strip())
    return changes


def _number_or_text(text):
    try:
        return float(text)
    except ValueError:
        if text.lower() in ("true", "false"):
            return text.lower() == "true"
        return text


MAX_VALUES = MAX_STUDY_RUNS  # values of one --values or --series list (a sweep's runs are limited too)
MAX_WORKERS = 64
MAX_WOB = 2e6  # N: the case schema's bound on drilling.wob


def parse_values(text: str, dimension: str, key: str) -> list[float]:
    """'START:STOP:STEP' (inclusive of STOP) or 'v1,v2,...'; each with units or bare SI."""
    if ":" in text:
        dimension = "dimensionless" if dimension == "count" else dimension
        parts = text.split(":")
        if len(parts) != 3:
            raise InputError(f"--values {text[:60]!r}: expected START:STOP:STEP or v1,v2,...")
        start, stop, step = (to_si(_number_or_text(p), dimension, f"--values {key}") for p in parts)
        if step <= 0 or stop < start:
            raise InputError(f"--values {text[:60]!r}: need STEP > 0 and STOP >= START")
        n = (stop - start) / step + 1e-9
        if n >= MAX_VALUES:  # checked as a float: a range of 1e300 steps must not build its list
            raise InputError(f"--values {text[:60]!r}: {n:.3g} values is too many (at most {MAX_VALUES})")
        n = int(math.floor(n)) + 1
        return [start + i * step for i in range(n)]
    dimension = "dimensionless" if dimension in ("count", "text", "bool") else dimension
    items = [p.strip() for p in text.split(",") if p.strip()]
    if len(items) > MAX_VALUES:
        raise InputError(f"--values: {len(items)} values is too many (at most {MAX_VALUES})")
    if not items:
        raise InputError(f"--values {text[:60]!r}: no values")
    return [to_si(_number_or_text(p), dimension, f"--values {key}") for p in items]


def load(args):
    from engine.case import load_case, save_case

    case = load_case(args.case)
    changes = parse_set(args.set)
    case = case.with_values(changes) if changes else case
    if args.save_case:
        save_case(case, args.save_case)  # the effective case (after --set), SI, survey inline
    return case


def write_csv(frame, path) -> None:
    """Write a DataFrame as CSV to `path` (no index), text that starts like a spreadsheet formula quoted
    (`engine.csvsafe`; numbers stay numbers). Every CSV the CLI writes goes through here."""
    from engine.csvsafe import to_csv

    to_csv(frame, path)


def write_rows(args, rows, summary: dict, inline: str | None = None) -> dict:
    """Write the table `rows` (a DataFrame) as CSV to --out and name the file in the summary; without --out,
    put the rows into the summary under `inline` (if given). Returns the summary."""
    if args.out:
        write_csv(rows, args.out)
        summary["out"] = args.out
    elif inline:
        summary[inline] = rows.to_dict(orient="records")
    return summary


def progress_printer(label):
    """Progress on stderr: one line redrawn with a carriage return on a terminal; to a file or a pipe, a
    plain line every 10 % (a log must not fill with carriage returns)."""
    if not sys.stderr.isatty():
        shown = [-1]

        def line(fraction):
            tenth = int(fraction * 10 + 1e-9)
            if tenth > shown[0]:
                shown[0] = tenth
                print(f"{label}: {tenth * 10:3d} %", file=sys.stderr, flush=True)
        line.tty = False
        return line

    def show(fraction):
        print(f"\r{label}: {fraction * 100:5.1f} %", end="", file=sys.stderr, flush=True)
    show.tty = True
    return show


def end_progress(show) -> None:
    """The run is done: show 100 % (an accuracy-controlled run's length is only known at its end, so its
    progress stops short of it) and close a terminal progress line."""
    show(1.0)
    if getattr(show, "tty", True):
        print(file=sys.stderr)


def cmd_simulate(args, out: Output):
    from engine import study

    case = load(args)
    for n in case.notes:
        say(f"note: {n}")
    if case.oscillator is None and not args.no_tool:
        print("note: the case has no oscillator block: baseline run only (as --no-tool)", file=sys.stderr)
        args.no_tool = True
    gain = bool(getattr(args, "gain_out", None)) and not args.no_tool
    if not args.no_tool:
        study.check_detf(case)  # the tool run's cost too, before the baseline spends its seconds
    show = progress_printer("baseline (no tool)")
    baseline = study.simulate(case, with_tool=False, progress=show, companion=not args.no_tool and not gain,
                              diagnostics=gain)
    end_progress(show)
    summary = {"case": case.name, "units": out.system,
               out.name("mean_wob_without_tool", "force"): out.value(baseline.mean_wob, "force"),
               out.name("mean_wob_without_tool_err", "force"): out.value(baseline.mean_wob_err, "force"),
               out.name("hookload", "force"): out.value(baseline.hookload, "force"),
               out.name("rop_without_tool", "speed"): out.value(baseline.rop, "speed"),
               "simulated_time_without_tool_s": baseline.duration, "transient_without_tool_s": baseline.transient}
    frame = {"time_s": baseline.time, out.name("wob_without_tool", "force"): out.array(baseline.wob, "force"),
             out.name("hookload_without_tool", "force"): out.array(np.full_like(baseline.wob, baseline.hookload), "force")}
    if not args.no_tool:
        show = progress_printer("with the oscillator")
        tool = study.simulate(case, with_tool=True, progress=show, companion=not gain,
                              hookload=study.tool_hookload(case, baseline), diagnostics=gain)
        end_progress(show)
        d = study.Detf(tool=tool, baseline=baseline)
        summary.update({
            out.name("mean_wob_with_tool", "force"): out.value(tool.mean_wob, "force"),
            out.name("mean_wob_with_tool_err", "force"): out.value(tool.mean_wob_err, "force"),
            out.name("detf", "force"): out.value(d.value, "force"),
            out.name("detf_err", "force"): out.value(d.error, "force"),  # sampling error (block averaging)
            # mesh error from the 2h companion runs; null when there were none (the --gain-out diagnostics runs)
            out.name("detf_numerical_err", "force"): (out.value(d.numerical_error, "force")
                                                      if math.isfinite(d.numerical_error) else None),
            "simulated_time_with_tool_s": tool.duration, "transient_with_tool_s": tool.transient,
            out.name("hookload_with_tool", "force"): out.value(tool.hookload, "force"),
            out.name("rop_with_tool", "speed"): out.value(tool.rop, "speed"),
            out.name("distance_from_bit", "length"): out.value(case.oscillator.distance_from_bit, "length"),
        })
        summary.update(_tool_summary(case, d, out))
        if args.gain_out:
            summary["gain"] = _write_gain(study.friction_release(d), args.gain_out, out)
        frame[out.name("wob_with_tool", "force")] = out.array(tool.wob, "force")
        frame[out.name("hookload_with_tool", "force")] = out.array(np.full_like(tool.wob, tool.hookload), "force")
        summary["notes"] = list(dict.fromkeys(case.notes + baseline.notes + tool.notes))
    else:
        summary["notes"] = list(dict.fromkeys(case.notes + baseline.notes))
    if args.out:
        import pandas as pd

        write_csv(pd.DataFrame(frame), args.out)
        summary["out"] = args.out
    return summary


def _tool_summary(case, d, out: Output) -> dict:
    """The tool as run (frequency, force, pressure drop, pump-open force and where each came from), the DETF
    basis, and the placement in the driller's words."""
    from engine import study

    t = case.tool
    p = study.placement_words(case, out.system)
    tool = {"catalogue": t.catalogue, "catalogue_name": t.catalogue_name,
            "frequency_Hz": t.frequency, out.name("force_amplitude", "force"): out.value(t.force_amplitude, "force"),
            "pressure_drop_Pa": t.pressure_drop, "mean_pressure_drop_Pa": t.mean_pressure_drop,
            out.name("pump_open_force", "force"): out.value(t.pump_open_force, "force"),
            "sources": t.sources, "assumptions": list(t.assumptions), "warnings": list(t.warnings)}
    return {"tool": tool, "detf_basis": case.detf_basis,
            out.name("static_wob_with_tool", "force"): out.value(d.tool.static_wob, "force"),
            "placement": {out.name("distance_from_bit", "length"): out.value(p["distance_from_bit_m"], "length"),
                          out.name("md", "length"): out.value(p["md_m"], "length"),
                          "inclination_deg": p["inclination_deg"], "joints_below": p["joints_below"],
                          "text": p["text"]}}


def _write_gain(g, path, out: Output) -> dict:
    """Write the friction-release profile as CSV; return its budget (in output units) for the summary."""
    import pandas as pd

    write_csv(pd.DataFrame({
        out.name("md", "length"): out.array(g.md, "length"),
        out.name("friction_released", "force_per_length"): out.array(g.released, "force_per_length"),
        "sliding_fraction_with_tool": g.sliding_tool, "sliding_fraction_without_tool": g.sliding_baseline,
        "tool": [bool(g.tool_md and g.tool_md[0] <= m <= g.tool_md[1] + 5.0) for m in g.md]}), path)
    budget = {out.name(k[:-2], "force"): out.value(v, "force") for k, v in g.budget.items()}
    return {"out": path, "budget": budget,
            out.name("tool_md", "length"): [out.value(x, "length") for x in (g.tool_md or ())],
            out.name("bit_md", "length"): out.value(g.bit_md, "length")}


def cmd_sweep(args, out: Output):
    import pandas as pd

    from engine import study
    from engine.case import dimension_of, numeric_keys

    case = load(args)
    keys = numeric_keys(case)
    if args.param not in keys:
        raise InputError(f"--param {args.param[:60]!r}: not a numeric key of the case (try one of: "
                         f"{', '.join(k for k in keys if not k.startswith('string.'))})")
    dim = dimension_of(args.param)
    values = parse_values(args.values, dim, args.param)
    series = None
    if args.series:
        if "=" not in args.series:
            raise InputError(f"--series {args.series[:60]!r}: expected KEY=v1,v2")
        skey, svals = args.series.split("=", 1)
        if skey not in keys:
            raise InputError(f"--series {skey[:60]!r}: not a numeric key of the case")
        series = (skey, parse_values(svals, dimension_of(skey), skey))
    for n in case.notes:
        say(f"note: {n}")

    last = [None]

    def show(done, total, what):
        # done/total: simulated seconds; print when a run finishes (the message changes), not every chunk.
        if what != last[0]:
            last[0] = what
            print(f"{what}: {done:.1f}/{total:.1f} s simulated", file=sys.stderr, flush=True)

    with executor_for(args) as executor:
        result = study.sweep(case, args.param, values, series=series, workers=args.workers, progress=show,
                             executor=executor)
    t = result.table
    rows = pd.DataFrame({out.param_name(args.param, dim): out.param_array(t["value"], dim)})
    if series is not None:
        sdim = dimension_of(series[0])
        rows.insert(0, out.param_name(series[0], sdim), out.param_array(t["series"], sdim))
    for col, base, d in (("detf_N", "detf", "force"), ("detf_err_N", "detf_err", "force"),
                         ("wob_tool_N", "mean_wob_with_tool", "force"),
                         ("wob_baseline_N", "mean_wob_without_tool", "force"),
                         ("rop_tool_m_s", "rop_with_tool", "speed"), ("rop_baseline_m_s", "rop_without_tool", "speed")):
        rows[out.name(base, d)] = out.array(t[col], d)
    summary = {"case": case.name, "units": out.system, "param": args.param,
               "series": None if series is None else series[0], "rows": rows.to_dict(orient="records")}
    if result.overlay is not None:
        o = result.overlay
        summary["quarter_wave"] = {
            ("wave_speed_m_per_s" if out.system == "si" else "wave_speed_ft_per_s"):
                o["wave_speed_m_s"] if out.system == "si" else o["wave_speed_m_s"] / 0.3048,
            out.name("wavelength", "length"): out.value(o["wavelength_m"], "length"),
            "frequency_Hz": o["frequency_hz"],
            out.name("peaks", "length"): [out.value(x, "length") for x in o["peaks_m"]],
            out.name("dips", "length"): [out.value(x, "length") for x in o["dips_m"]],
        }
        r = result.recommendation
        summary["recommendation"] = {out.name("distance_from_bit", "length"): out.value(r["distance_m"], "length"),
                                     out.name("detf", "force"): out.value(r["detf_N"], "force"),
                                     out.name("detf_err", "force"): out.value(r["detf_err_N"], "force"),
                                     "reason": _recommendation_text(r, out.system, series)}
    summary["notes"] = list(dict.fromkeys(case.notes + result.notes))
    return write_rows(args, rows, summary)


def _recommendation_text(rec: dict, system: str, series) -> str:
    """The recommendation in words, in the output units (the engine's own `reason` is in m and kN)."""
    from engine import wording
    from engine.case import dimension_of

    label = ""
    if series is not None:
        dim = dimension_of(series[0])
        shown = wording.TEXT_UNITS.get(dim, {}).get(system)
        v = series[1][0]
        label = (f"{series[0]} = {wording.number(convert(v, dim, shown[1]), 4).rstrip('0').rstrip('.')} {shown[0]}"
                 if shown else f"{series[0]} = {v:g} (SI)")
    head, text = wording.recommendation(rec, system, label)
    return f"{head}. {text}"


def check_scheduler(args) -> None:
    """--scheduler (or $DETF_SCHEDULER) checked before the case is read: a bad address is one line, exit 2."""
    from engine.parallel.clusters import ENV_VAR, canonical

    if hasattr(args, "scheduler"):
        canonical(os.environ.get(ENV_VAR, "") if args.scheduler is None else args.scheduler,
                  "--scheduler" if args.scheduler is not None else f"${ENV_VAR}")


@contextlib.contextmanager
def executor_for(args):
    """The executor --scheduler (or DETF_SCHEDULER) names, closed afterwards; None = this machine's threads."""
    from engine.parallel.executors import describe, executor_from

    executor = executor_from(args.scheduler)
    print(f"note: runs go to {describe(executor)}", file=sys.stderr, flush=True)
    try:
        yield executor
    finally:
        if executor is not None:
            executor.close()


def numeric_key(case, key: str, flag: str) -> str:
    from engine.case import dimension_of, numeric_keys

    if key not in numeric_keys(case):
        raise InputError(f"{flag} {_cut(key)!r}: not a numeric key of the case")
    return dimension_of(key)


def parse_axis(case, text: str, flag: str):
    """'KEY=START:STOP:STEP' or 'KEY=v1,v2' -> (key, dimension, SI values)."""
    if "=" not in text:
        raise InputError(f"{flag} {_cut(text)!r}: expected KEY=START:STOP:STEP, e.g. "
                         f"oscillator.frequency=10Hz:20Hz:5Hz")
    key, spec = (p.strip() for p in text.split("=", 1))
    dim = numeric_key(case, key, flag)
    return key, dim, parse_values(spec, dim, key)


def run_progress(done, total, what):
    """Progress of a batch of runs: done/total in simulated seconds (study.detf_runs), one line per run."""
    print(f"{what}: {done:.1f}/{total:.1f} s simulated", file=sys.stderr, flush=True)


def cmd_map(args, out: Output):
    import pandas as pd

    from engine.study.designmap import design_map

    case = load(args)
    xk, xd, xv = parse_axis(case, args.x, "--x")
    yk, yd, yv = parse_axis(case, args.y, "--y")
    if xk == yk:
        raise InputError(f"--y {_cut(yk)!r}: the same key as --x")
    for n in case.notes:
        say(f"note: {n}")
    with executor_for(args) as executor:
        m = design_map(case, xk, xv, yk, yv, executor=executor, progress=run_progress)
    f = m.frame()
    xn, yn = out.param_name(xk, xd), out.param_name(yk, yd)
    rows = pd.DataFrame({xn: out.param_array(f["x"], xd), yn: out.param_array(f["y"], yd),
                         out.name("detf", "force"): out.array(f["detf_N"], "force"),
                         out.name("detf_err", "force"): out.array(f["detf_err_N"], "force")})

    def cell(c):
        d = {xn: float(out.param_array([c["x"]], xd)[0]), yn: float(out.param_array([c["y"]], yd)[0]),
             out.name("detf", "force"): out.value(c["detf_N"], "force"),
             out.name("detf_err", "force"): out.value(c["detf_err_N"], "force"),
             out.name("neighbourhood_min_detf", "force"): out.value(c["region_min_N"], "force")}
        if "x_range" in c:
            d[xn + "_range"] = [float(v) for v in out.param_array(c["x_range"], xd)]
            d[yn + "_range"] = [float(v) for v in out.param_array(c["y_range"], yd)]
        return d

    summary = {"case": case.name, "units": out.system, "x": xk, "y": yk, "cells": len(rows),
               "best_cell": cell(m.best), "best_robust_region": cell(m.robust),
               "robust_rule": "the cell whose neighbourhood (one grid step each way on both axes) has the highest "
                              "minimum DETF; tool at least 75 m from the bit"}
    if m.lines is not None:
        summary["quarter_wave"] = [{"value": v["value"], out.name("wavelength", "length"):
                                    out.value(v["wavelength_m"], "length"),
                                    out.name("peaks", "length"): [out.value(d, "length") for d in v["peaks_m"]],
                                    out.name("dips", "length"): [out.value(d, "length") for d in v["dips_m"]]}
                                   for v in m.lines]
    summary["notes"] = list(dict.fromkeys(case.notes + m.notes))
    return write_rows(args, rows, summary, inline="rows")


def cmd_uncertainty(args, out: Output):
    from engine.study.uq import parse_vary, uncertainty

    case = load(args)
    vary = parse_vary(case, args.vary)
    pdim = numeric_key(case, args.param, "--param")
    values = parse_values(args.values, pdim, args.param)
    for n in case.notes:
        say(f"note: {n}")
    with executor_for(args) as executor:
        u = uncertainty(case, vary, args.samples, args.param, values, seed=args.seed, executor=executor,
                        progress=run_progress)
    b = u.bands()
    pn = out.param_name(args.param, pdim)
    import pandas as pd

    rows = pd.DataFrame({pn: out.param_array(b["value"], pdim)})
    for col, name in (("p10_N", "detf_p10"), ("p50_N", "detf_p50"), ("p90_N", "detf_p90"), ("mean_N", "detf_mean"),
                      ("nominal_N", "detf_nominal")):
        rows[out.name(name, "force")] = out.array(b[col], "force")
    summary = {"case": case.name, "units": out.system, "param": args.param, "samples": args.samples,
               "seed": u.seed, "sampling": "Latin hypercube, each input uniform on its range",
               "vary": {k: list(v) for k, v in vary.items()}, "vary_units": "SI",
               "rows": rows.to_dict(orient="records")}
    r = u.recommendation
    if r is not None:
        summary["recommendation"] = {out.name("distance_from_bit", "length"): out.value(r["distance_m"], "length"),
                                     out.name("detf_p10", "force"): out.value(r["p10_N"], "force"),
                                     out.name("detf_p50", "force"): out.value(r["p50_N"], "force"),
                                     out.name("detf_p90", "force"): out.value(r["p90_N"], "force"),
                                     "reason": r["reason"]}
    summary["notes"] = list(dict.fromkeys(case.notes + u.notes))
    return write_rows(args, rows, summary)


def cmd_td(args, out: Output):
    import pandas as pd

    from engine import study

    case = load(args)
    wob = None if args.wob is None else to_si(_number_or_text(args.wob), "force", "--wob")
    if wob is not None and not 0.0 <= wob <= MAX_WOB:
        raise InputError(f"--wob {args.wob[:40]!r}: outside 0 to {MAX_WOB:g} N (the bit force is a push, at most "
                         f"{MAX_WOB / 1e3:g} kN)")
    if wob is None:
        wob = case.drilling.wob if args.mode == "slackoff" else 0.0
    td = study.torque_drag(case, args.mode, wob=wob)
    summary = {"case": case.name, "units": out.system, "mode": args.mode,
               out.name("wob", "force"): out.value(wob, "force"),
               out.name("hookload", "force"): out.value(td.hookload, "force"),
               out.name("surface_torque", "torque"): out.value(td.torque, "torque"),
               out.name("max_contact", "force_per_length"): out.value(float(np.nanmax(td.contact)), "force_per_length"),
               out.name("min_tension", "force"): out.value(float(np.nanmin(td.tension)), "force"),
               "notes": list(case.notes)}
    extra = _buckling_summary(case, td, args.mode, out)
    summary["notes"] += extra.pop("notes")
    summary.update(extra)
    if args.out:
        frame = pd.DataFrame({out.name("md", "length"): out.array(td.md, "length"),
                              out.name("tension", "force"): out.array(td.tension, "force"),
                              out.name("contact", "force_per_length"): out.array(td.contact, "force_per_length"),
                              "inclination_deg": np.degrees(td.inc)})
        _add_buckling_columns(frame, td, out)
        write_csv(frame, args.out)
        summary["out"] = args.out
    return summary


def _add_buckling_columns(frame, td, out):
    """Issue 9: the buckling loads and state along MD (output units)."""
    from engine.td.buckling import STATE_NAMES

    frame[out.name("sinusoidal_buckling_load", "force")] = out.array(td.sinusoidal_load, "force")
    frame[out.name("helical_buckling_load", "force")] = out.array(td.helical_load, "force")
    frame["buckling_state"] = [STATE_NAMES[k] for k in td.buckling_state]
    frame[out.name("helical_contact", "force_per_length")] = out.array(td.helical_extra, "force_per_length")


def _buckling_summary(case, td, mode, out):
    """Issue 9: buckled lengths and intervals, margin to helical buckling, lock-up and (slack-off) the WOB
    transfer, for the `td` JSON summary."""
    from engine import study
    from engine.td import wob_transfer

    lengths = td.buckled_lengths
    summary = {
        out.name("buckled_length_sinusoidal", "length"): out.value(lengths["sinusoidal"], "length"),
        out.name("buckled_length_helical", "length"): out.value(lengths["helical"], "length"),
        "buckled_intervals": [{out.name("top", "length"): out.value(a, "length"),
                               out.name("bottom", "length"): out.value(b, "length"), "state": name}
                              for a, b, name in td.intervals],
        out.name("min_margin_to_helical_buckling", "force"):
            None if td.locked else out.value(td.helical_margin, "force"),
        "helical_contact": td.helical_contact,
        "lockup": bool(td.locked),
    }
    if td.locked:  # no static solution above the lock-up point: nothing meaningful to report for it
        for key in (out.name("hookload", "force"), out.name("max_contact", "force_per_length"),
                    out.name("min_tension", "force")):
            summary[key] = None
        summary[out.name("lockup_md", "length")] = out.value(td.lockup_md, "length")
    notes = []
    if lengths["helical"] > 0 and not td.helical_contact and not td.locked:
        on = study.torque_drag(case.with_value("numerics.helical_contact", True), mode, wob=td.wob)
        what = (f"it locks up at MD {on.lockup_md:.0f} m" if on.locked else
                f"the hookload is {on.hookload / 1e3:.1f} kN ({(on.hookload - td.hookload) / 1e3:+.1f} kN)")
        notes.append(f"the string is helically buckled over {lengths['helical']:.0f} m; with Mitchell's helical "
                     f"contact (--set numerics.helical_contact=true) {what}")
    if mode == "slackoff":
        target = case.with_value("drilling.wob", td.wob) if td.wob > case.drilling.wob_threshold else case
        tr = wob_transfer.wob_transfer(target)
        summary["lockup"] = bool(td.locked or tr.lockup or td.hookload < 0)
        summary[out.name("wob_max", "force")] = out.value(tr.wob_max, "force")
        summary["wob_max_reason"] = tr.max_reason
        summary["wob_transfer_efficiency"] = None if not np.isfinite(tr.efficiency) else tr.efficiency
        summary["wob_transfer"] = [{out.name("wob", "force"): out.value(w, "force"),
                                    out.name("slackoff_weight", "force"): out.value(sw, "force"),
                                    out.name("hookload", "force"): out.value(h, "force")}
                                   for w, sw, h in zip(tr.wob, tr.slackoff, tr.hookload)]
    summary["notes"] = notes
    return summary


def cmd_broomstick(args, out: Output):
    from engine.td import broomstick

    case = load(args)
    frictions = parse_values(args.friction, "dimensionless", "--friction")
    step = to_si(_number_or_text(args.step), "length", "--step")
    start = None if args.start is None else to_si(_number_or_text(args.start), "length", "--from")
    chart = broomstick.broomstick(case, frictions, broomstick.depth_grid(case, start, step))
    t = chart.table
    rows = pd_frame({"friction_open": t["friction_open"], out.name("bit_depth", "length"): out.array(t["bit_depth"], "length"),
                     **{out.name(m, "force"): out.array(t[m], "force") for m in broomstick.MODES}})
    summary = {"case": case.name, "units": out.system, "friction_open": list(chart.frictions),
               out.name("friction_cased", "dimensionless"): case.hole.friction_cased,
               "rows": len(rows), "notes": list(case.notes)}
    return write_rows(args, rows, summary, inline="table")


def pd_frame(columns):
    import pandas as pd

    return pd.DataFrame(columns)


def cmd_calibrate(args, out: Output):
    from engine.td.calibrate import calibrate
    from engine.readers.hookloads import read_measured

    case = load(args)
    measured = read_measured(args.measured)
    fit = tuple(f.strip() for f in args.fit.split(",") if f.strip())
    result = calibrate(case, measured, fit)
    summary = {"case": case.name, "units": out.system}
    for k in result.params:
        summary[k] = result.values[k]
        summary[f"{k}_uncertainty"] = result.errors[k]
    summary[out.name("rms_residual", "force")] = out.value(result.rms, "force")
    summary["points"] = [{"row": int(r), out.name("bit_depth", "length"): out.value(d, "length"), "mode": m,
                          out.name("measured", "force"): out.value(h, "force"),
                          out.name("model", "force"): out.value(mo, "force"),
                          out.name("residual", "force"): out.value(res, "force")}
                         for r, d, m, h, mo, res in zip(measured.rows, measured.bit_depth, measured.mode,
                                                        measured.hookload, result.model, result.residual)]
    summary["iterations"] = result.iterations
    summary["notes"] = list(case.notes) + list(measured.notes)
    if args.out:
        write_csv(pd_frame(summary["points"]), args.out)
        summary["out"] = args.out
    return summary


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="detf", description="Hydraulic-oscillator placement by transient "
                                "slide-drilling simulation (DETF = mean WOB with tool - without).")
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("case", help="case file (JSON)")
        sp.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="change a case value, e.g. oscillator.frequency=18Hz (repeatable)")
        sp.add_argument("--units", choices=("si", "field"), default="si", help="output units (default SI)")
        sp.add_argument("--out", help="write the data as CSV to this file")
        sp.add_argument("--save-case", metavar="PATH",
                        help="also save the case as run (after --set) as a case file (JSON, SI, survey inline)")

    s = sub.add_parser("simulate", help="WOB time series with and without the tool, and the DETF")
    common(s)
    s.add_argument("--no-tool", action="store_true", help="only the baseline run, without the oscillator")
    s.add_argument("--gain-out", metavar="PATH",
                   help="write where the gain comes from as CSV: friction released along the string (without minus "
                        "with the tool, per length) and each part's sliding fraction")
    w = sub.add_parser("sweep", help="DETF against one parameter (placement, frequency, ...)")
    common(w)
    w.add_argument("--param", required=True, help="dotted numeric key, e.g. oscillator.distance_from_bit")
    w.add_argument("--values", required=True, help="START:STOP:STEP (inclusive) or v1,v2,... (units allowed)")
    w.add_argument("--series", help="KEY=v1,v2: one curve per value of a second parameter")
    w.add_argument("--workers", type=int, default=None,
                   help="parallel batches of runs (default: the machine's cores)")
    scheduler_help = ("where runs go: a dask scheduler address (tcp://HOST:PORT, or tls://HOST:PORT with the "
                      "certificates in the dask config), 'local' (a dask cluster of this machine's cores) or "
                      "'threads'; default $DETF_SCHEDULER, else this machine's threads. Connect only to a "
                      "cluster you trust: a dask client runs what its cluster sends")
    w.add_argument("--scheduler", help=scheduler_help)
    m = sub.add_parser("map", help="DETF over a grid of two parameters (e.g. placement x frequency)")
    common(m)
    m.add_argument("--x", required=True, help="KEY=START:STOP:STEP (or KEY=v1,v2,...), e.g. "
                                              "oscillator.distance_from_bit=75:450:25")
    m.add_argument("--y", required=True, help="KEY=START:STOP:STEP, e.g. oscillator.frequency=10Hz:25Hz:5Hz")
    m.add_argument("--scheduler", help=scheduler_help)
    u = sub.add_parser("uncertainty", help="P10/P50/P90 of DETF over a Latin-hypercube sample of uncertain inputs")
    common(u)
    u.add_argument("--vary", action="append", required=True, metavar="KEY=LOW:HIGH",
                   help="an uncertain input and its range (uniform), e.g. hole.friction_open=0.25:0.40 (repeatable)")
    u.add_argument("--samples", type=int, default=32, help="Latin-hypercube samples (default 32)")
    u.add_argument("--param", required=True, help="swept key, e.g. oscillator.distance_from_bit")
    u.add_argument("--values", required=True, help="START:STOP:STEP (inclusive) or v1,v2,...")
    u.add_argument("--seed", type=int, help="random seed (default: drawn, and reported in the output)")
    u.add_argument("--scheduler", help=scheduler_help)
    t = sub.add_parser("td", help="static soft-string torque & drag profile")
    common(t)
    t.add_argument("--mode", choices=("slackoff", "pickup", "rotating"), default="slackoff")
    t.add_argument("--wob", help="bit force (default: the case's WOB for slack-off, 0 otherwise)")
    b = sub.add_parser("broomstick", help="pickup/slack-off/rotating hookloads against bit depth per friction")
    common(b)
    b.add_argument("--friction", required=True, help="open-hole friction factors, e.g. 0.2,0.3,0.4 or 0.2:0.4:0.05")
    b.add_argument("--step", default="100 m", help="bit-depth step (default 100 m; units allowed)")
    b.add_argument("--from", dest="start", help="first bit depth (default: one step)")
    c = sub.add_parser("calibrate", help="fit friction factors to measured hookloads (least squares)")
    common(c)
    c.add_argument("--measured", required=True, help="CSV/XLSX with bit depth, hookload and mode columns (units "
                                                     "in the header)")
    c.add_argument("--fit", default="friction_open", help="friction_open (default) or friction_cased,friction_open")
    return p


MAX_LINE = 300  # characters of one line on stderr: a message quotes the user's text, never kilobytes of it
MAX_LIBRARY_NOTES = 20  # library messages kept as notes (a damaged LAS file can log one per line)


def one_line(text, limit: int = MAX_LINE) -> str:
    """`text` as one printable line of at most `limit` characters: control characters (a newline, a carriage
    return or a terminal escape in the user's text) written escaped, a longer text cut, ending in '…'."""
    raw = str(text)
    # Only the head is looked at: a 20 000-character message costs no more than a short one.
    shown = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in raw[:limit])
    if len(raw) > limit or len(shown) > limit:
        return shown[:limit - 1] + "…"
    return shown


def say(text) -> None:
    """Print one bounded line (`one_line`) on stderr."""
    print(one_line(text), file=sys.stderr, flush=True)


class _NoteHandler(logging.Handler):
    """Keeps a library's log records (WARNING and up) as note texts instead of printing them."""

    def __init__(self, notes: list):
        super().__init__(logging.WARNING)
        self.notes = notes

    def emit(self, record):
        self.notes.append(f"{record.name.split('.')[0]}: {record.getMessage()}")


@contextlib.contextmanager
def library_messages():
    """Collect what libraries would print on stderr while a command runs -- Python warnings (numpy's
    RuntimeWarning, pandas, openpyxl) and lasio's log records ('Could not convert curve #1 ...') -- as a list
    of notes: a refused input then gives one line on stderr, and a good one keeps them among its JSON notes.
    The list is filled when the block ends without an error (deduplicated, each cut to 200 characters, at most
    MAX_LIBRARY_NOTES)."""
    notes: list[str] = []
    raw: list[str] = []
    handler = _NoteHandler(raw)
    lasio_log = logging.getLogger("lasio")
    propagate = lasio_log.propagate
    lasio_log.addHandler(handler)
    lasio_log.propagate = False  # lasio has no handler of its own: Python's last resort would print it
    try:
        # record=True replaces the module-wide warning printer, so warnings of the sweep's worker threads are
        # caught too; the filters stay as they are (an ignored warning stays ignored).
        with warnings.catch_warnings(record=True) as caught:
            yield notes
        raw.extend(f"{w.category.__name__}: {w.message}" for w in caught)
        kept = list(dict.fromkeys(one_line(n, 200) for n in raw))
        notes.extend(kept[:MAX_LIBRARY_NOTES])
        if len(kept) > MAX_LIBRARY_NOTES:
            notes.append(f"{len(kept) - MAX_LIBRARY_NOTES} more library messages not shown")
    finally:
        lasio_log.removeHandler(handler)
        lasio_log.propagate = propagate


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (exit 2), like every other bad input."""

    def error(self, message):
        say(f"detf: error: {message} (see {self.prog} --help)")
        raise SystemExit(2)


def check_output_paths(args) -> None:
    """Refuse --out / --save-case paths that cannot be written, before a run spends minutes."""
    import os
    from pathlib import Path

    for flag, name in (("--out", getattr(args, "out", None)), ("--save-case", getattr(args, "save_case", None))):
        if not name:
            continue
        path = Path(name)
        shown = repr(name[:200])
        parent = path.parent if str(path.parent) else Path(".")
        if path.is_dir():
            raise InputError(f"{flag} {shown}: is a directory")
        if not parent.is_dir():
            raise InputError(f"{flag} {shown}: the directory {str(parent)[:200]!r} does not exist")
        if path.exists() and not os.access(path, os.W_OK) or not path.exists() and not os.access(parent, os.W_OK):
            raise InputError(f"{flag} {shown}: not writable")
    workers = getattr(args, "workers", None)
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise InputError(f"--workers {workers}: expected 1 to {MAX_WORKERS}")


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    out = Output(args.units)
    try:
        check_output_paths(args)
        check_scheduler(args)
        with library_messages() as library_notes:
            summary = {"simulate": cmd_simulate, "sweep": cmd_sweep, "td": cmd_td, "broomstick": cmd_broomstick,
                       "calibrate": cmd_calibrate, "map": cmd_map,
                       "uncertainty": cmd_uncertainty}[args.command](args, out)
    except InputError as exc:  # one bounded line (`say`); what libraries said on the way is dropped with it
        say(f"detf: error: {exc}")
        return 2
    except OSError as exc:  # writing --out: a disk full, a path that changed since the check
        say(f"detf: error: {exc.strerror or exc.__class__.__name__}: {str(exc.filename)[:200]!r}")
        return 2
    except RecursionError:
        say("detf: error: the input nests too deeply")
        return 2
    except MemoryError:
        say("detf: error: out of memory (the input asks for more than this machine has)")
        return 2
    except KeyboardInterrupt:
        say("detf: interrupted")
        return 130
    except Exception as exc:  # an internal error: say so plainly, exit 1
        say(f"detf: internal error: {exc.__class__.__name__}: {exc}")
        return 1
    if library_notes:
        summary["notes"] = list(dict.fromkeys(list(summary.get("notes", [])) + library_notes))
    try:
        text = json.dumps(summary, indent=2, default=float, allow_nan=False)
    except ValueError:
        say("detf: internal error: the results contain NaN or infinity")
        return 1
    sys.stdout.write(text)
    print()
    return 0
