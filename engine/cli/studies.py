"""`detf map` (the DETF over a grid of two parameters) and `detf uncertainty` (P10/P50/P90 of the DETF over a
Latin-hypercube sample of uncertain inputs): studies of many runs, sent to the executor --scheduler names.
"""
from __future__ import annotations

from engine.cli.console import run_progress, say
from engine.cli.inputs import executor_for, load, numeric_key, parse_axis
from engine.cli.output import Output, write_rows
from engine.errors import InputError
from engine.units import shorten
from engine.values import parse_values


def cmd_map(args, out: Output):
    """`detf map`: the DETF over the --x by --y grid, its best cell and its most robust neighbourhood."""
    import pandas as pd

    from engine.study.designmap import ROBUST_RULE, SPACING, design_map, pair_map

    case = load(args)
    pair = args.y.split("=", 1)[0].strip() == SPACING
    if pair:  # two tools: the lower one's distance from the bit × the spacing to the upper one
        xk, xd, xv, yk, yd, yv = _pair_axes(case, args)
    else:
        xk, xd, xv = parse_axis(case, args.x, "--x")
        yk, yd, yv = parse_axis(case, args.y, "--y")
    if xk == yk:
        raise InputError(f"--y {shorten(yk)!r}: the same key as --x", key="--y")
    for n in case.notes:
        say(f"note: {n}")
    with executor_for(args) as executor:
        if pair:
            m = pair_map(case, xv, yv, executor=executor, progress=run_progress)
        else:
            m = design_map(case, xk, xv, yk, yv, executor=executor, progress=run_progress)
    f = m.frame()
    xn, yn = out.name(xk, xd), out.name(yk, yd)
    rows = pd.DataFrame({xn: out.array(f["x"], xd), yn: out.array(f["y"], yd),
                         out.name("detf", "force"): out.array(f["detf_N"], "force"),
                         out.name("detf_err", "force"): out.array(f["detf_err_N"], "force")})

    def cell(c):
        d = {xn: float(out.array([c["x"]], xd)[0]), yn: float(out.array([c["y"]], yd)[0]),
             out.name("detf", "force"): out.value(c["detf_N"], "force"),
             out.name("detf_err", "force"): out.value(c["detf_err_N"], "force"),
             out.name("neighbourhood_min_detf", "force"): out.value(c["region_min_N"], "force")}
        if "x_range" in c:
            d[xn + "_range"] = [float(v) for v in out.array(c["x_range"], xd)]
            d[yn + "_range"] = [float(v) for v in out.array(c["y_range"], yd)]
        return d

    summary = {"case": case.name, "units": out.system, "x": xk, "y": yk, "cells": len(rows),
               "best_cell": cell(m.best), "best_robust_region": cell(m.robust),
               "robust_rule": ROBUST_RULE}
    if m.spacing is not None:
        sp = m.spacing
        summary["spacing_lines"] = {out.name("lower_tool_distance_from_bit", "length"): out.value(sp["lower_m"], "length"),
                                    out.name("wavelength", "length"): out.value(sp["wavelength_m"], "length"),
                                    "frequency_Hz": sp["frequency_hz"],
                                    out.name("quarter_wave", "length"): [out.value(d, "length") for d in sp["quarter_m"]],
                                    out.name("half_wave", "length"): [out.value(d, "length") for d in sp["half_m"]]}
    if m.lines is not None:
        summary["quarter_wave"] = [{"value": v["value"], out.name("wavelength", "length"):
                                    out.value(v["wavelength_m"], "length"),
                                    out.name("peaks", "length"): [out.value(d, "length") for d in v["peaks_m"]],
                                    out.name("dips", "length"): [out.value(d, "length") for d in v["dips_m"]]}
                                   for v in m.lines]
    summary["notes"] = list(dict.fromkeys(case.notes + m.notes))
    return write_rows(args, rows, summary, inline="rows")


def _pair_axes(case, args) -> tuple:
    """A pair map's axes: --x the lower tool's distance from the bit (oscillators.<i>.distance_from_bit of the
    lower tool), --y spacing=START:STOP:STEP (bottom to bottom, a length). Refused by flag otherwise."""
    from engine.study.designmap import SPACING, pair_tools

    lo, _ = pair_tools(case)
    want = f"oscillators.{lo}.distance_from_bit"
    if "=" not in args.x or args.x.split("=", 1)[0].strip() != want:
        raise InputError(f"--x {shorten(args.x)!r}: a spacing map's x axis is the lower tool's distance, "
                         f"{want}=START:STOP:STEP", key="--x")
    xk, xd, xv = parse_axis(case, args.x, "--x")
    if "=" not in args.y:
        raise InputError(f"--y {shorten(args.y)!r}: expected {SPACING}=START:STOP:STEP", key="--y")
    spec = args.y.split("=", 1)[1].strip()
    return xk, xd, xv, SPACING, "length", parse_values(spec, "length", SPACING)


def cmd_uncertainty(args, out: Output):
    """`detf uncertainty`: P10/P50/P90 of the DETF at each value of --param over the --vary sample."""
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
    pn = out.name(args.param, pdim)
    import pandas as pd

    rows = pd.DataFrame({pn: out.array(b["value"], pdim)})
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
