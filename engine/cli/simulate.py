"""`detf simulate` (the WOB with and without the tool, and the DETF) and `detf sweep` (the DETF against one
parameter, with the placement recommendation when the parameter is the tool's distance from the bit).
"""
from __future__ import annotations

import math
import sys

import numpy as np

from engine.cli.console import end_progress, progress_printer, say
from engine.cli.inputs import executor_for, load
from engine.cli.output import Output, write_csv, write_rows
from engine.errors import InputError
from engine.units import convert, display
from engine.values import parse_values


def cmd_simulate(args, out: Output):
    """`detf simulate`: the baseline and tool runs, the DETF and where the tool sits; with --out the WOB series."""
    from engine import study

    case = load(args)
    for n in case.notes:
        say(f"note: {n}")
    hydraulic = hydraulic_warnings(case)  # the pump's limits and the MWD (engine.well.pressure), before the runs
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
        show = progress_printer("with the oscillator" if len(case.oscillators) == 1 else "with the tools")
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
        if "oscillators" in case.document:  # a set of tools: the DETF above is the set's; what each adds
            show = progress_printer("the set without each tool")
            shares = study.tool_shares(case, tool, baseline, progress=show)
            end_progress(show)
            summary["tools"] = _shares_summary(case, d, shares, out)
        if args.gain_out:
            summary["gain"] = _write_gain(study.friction_release(d), args.gain_out, out)
        frame[out.name("wob_with_tool", "force")] = out.array(tool.wob, "force")
        frame[out.name("hookload_with_tool", "force")] = out.array(np.full_like(tool.wob, tool.hookload), "force")
        summary["notes"] = list(dict.fromkeys(case.notes + baseline.notes + tool.notes))
    else:
        summary["notes"] = list(dict.fromkeys(case.notes + baseline.notes))
    summary["warnings"] = hydraulic
    if args.out:
        import pandas as pd

        write_csv(pd.DataFrame(frame), args.out)
        summary["out"] = args.out
    return summary


def hydraulic_warnings(case) -> list[str]:
    """The pump's limits (rig.*) and the MWD's checks (mwd.*) for the case, each printed as a `warning:` line."""
    from engine.well.pressure import case_warnings

    warnings = case_warnings(case)
    for w in warnings:
        say(f"warning: {w}")
    return warnings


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


def _shares_summary(case, d, shares, out: Output) -> list[dict]:
    """Each tool of a set as run, and what it adds over the set without it (±: the two runs' sampling
    errors), in the output units; also said on stderr, one line for the set and one per tool."""
    force, length = display("force", out.system), display("length", out.system)

    def words(x):
        return f"{convert(x, 'force', force.unit):.2f}"

    say(f"DETF of the set of {len(case.oscillators)} tools against no tool: {words(d.value)} ± "
        f"{words(d.error)} {force.label}")
    rows = []
    for i, (osc, tool) in enumerate(zip(case.oscillators, case.tools)):
        adds, err = shares.adds(i), shares.adds_error(i)
        where = f"{convert(osc.distance_from_bit, 'length', length.unit):.0f} {length.label}"
        say(f"{shares.labels[i]} at {where} from the bit adds {words(adds)} ± {words(err)} {force.label} over "
            "the set without it")
        rows.append({"label": shares.labels[i],
                     out.name("distance_from_bit", "length"): out.value(osc.distance_from_bit, "length"),
                     "frequency_Hz": osc.frequency,
                     out.name("force_amplitude", "force"): out.value(osc.force_amplitude, "force"),
                     "phase_deg": math.degrees(osc.phase), "force_model": osc.force_model,
                     out.name("shock_tool_stiffness", "stiffness"): out.value(osc.shock_tool_stiffness, "stiffness"),
                     out.name("pump_open_force", "force"): out.value(tool.pump_open_force, "force"),
                     "catalogue": tool.catalogue,
                     out.name("adds", "force"): out.value(adds, "force"),
                     out.name("adds_err", "force"): out.value(err, "force"),
                     out.name("mean_wob_without_it", "force"): out.value(shares.without[i].mean_wob, "force")})
    return rows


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
    """`detf sweep`: the DETF at each value of --param (a curve per --series value), with the placement
    recommendation when the swept key is the distance from the bit."""
    import pandas as pd

    from engine import study
    from engine.case import dimension_of, numeric_keys

    case = load(args)
    keys = numeric_keys(case)
    if args.param not in keys:
        raise InputError(f"--param {args.param[:60]!r}: not a numeric key of the case (try one of: "
                         f"{', '.join(k for k in keys if not k.startswith('string.'))})", key="--param")
    dim = dimension_of(args.param)
    values = parse_values(args.values, dim, args.param)
    series = None
    if args.series:
        if "=" not in args.series:
            raise InputError(f"--series {args.series[:60]!r}: expected KEY=v1,v2", key="--series")
        skey, svals = args.series.split("=", 1)
        if skey not in keys:
            raise InputError(f"--series {skey[:60]!r}: not a numeric key of the case", key="--series")
        series = (skey, parse_values(svals, dimension_of(skey), skey))
    for n in case.notes:
        say(f"note: {n}")
    hydraulic = hydraulic_warnings(case)  # at the case's own values: the pump's limits and the MWD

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
    rows = pd.DataFrame({out.name(args.param, dim): out.array(t["value"], dim)})
    if series is not None:
        sdim = dimension_of(series[0])
        rows.insert(0, out.name(series[0], sdim), out.array(t["series"], sdim))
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
            out.name("wave_speed", "length") + "_per_s": out.value(o["wave_speed_m_s"], "length"),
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
    summary["warnings"] = hydraulic
    return write_rows(args, rows, summary)


def _recommendation_text(rec: dict, system: str, series) -> str:
    """The recommendation in words, in the units a driller reads (the engine's own `reason` is in m and kN);
    a series names the curve it was made on by its first value."""
    from engine import wording
    from engine.case import dimension_of

    label = ""
    if series is not None:
        key, values = series
        dim = dimension_of(key)
        unit = display(dim, system)
        label = (f"{key} = {wording.number(convert(values[0], dim, unit.unit), 4).rstrip('0').rstrip('.')} "
                 f"{unit.label}").rstrip()
    head, text = wording.recommendation(rec, system, label)
    return f"{head}. {text}"
