"""`detf pressure`: the standpipe pressure budget at the case's flow rate (or --flow-rate), term by term, the
pump's limits and the flow-rate window that keeps the tool in its range and the pump below its limits, and the
MWD's checks (engine.well.pressure, engine.well.mwd). Beyond a limit is a `warning:` line on stderr.
"""
from __future__ import annotations

from engine.cli.console import say
from engine.cli.inputs import load
from engine.cli.output import Output, write_rows
from engine.units import to_si
from engine.values import number_or_text


def cmd_pressure(args, out: Output):
    """`detf pressure`: the budget as JSON (its terms inline, or as CSV with --out)."""
    import pandas as pd

    from engine.well import mwd, pressure

    case = load(args)
    q = None if args.flow_rate is None else to_si(number_or_text(args.flow_rate), "flow_rate", "--flow-rate")
    b = pressure.budget(case, q)
    window = pressure.flow_window(case)
    # At --flow-rate every tool whose frequency follows the flow (its hydraulics) pulses at that rate's
    # frequency for the MWD check (mwd.tool_frequencies), not only the lowest tool.
    warnings = list(b.warnings) + pressure.window_warnings(window) + mwd.mwd_warnings(case, flow_rate=q)
    for w in warnings:
        say(f"warning: {w}")
    p, f, L = "pump_pressure", "flow_rate", "length"
    rows = [{"kind": t.kind, "label": t.label, out.name("pressure", p): out.value(t.pressure, p),
                          out.name("length", L): None if t.length is None else out.value(t.length, L),
                          "regime": t.regime,
                          # the mud's velocity stays in m/s (ft/h, the field speed unit, is a drilling rate)
                          "velocity_m_per_s": t.velocity,
                          "typical": t.typical, "source": t.source} for t in b.terms]
    limit, limit_source = mwd.placement_limit(case)
    band = mwd.telemetry_band(case)

    def flow(x):
        return None if x is None else out.value(x, f)
    summary = {"case": case.name, "units": out.system, out.name("flow_rate", f): out.value(b.flow_rate, f),
               out.name("standpipe_pressure", p): out.value(b.total, p),
               out.name("max_pump_pressure", p): None if b.max_pump_pressure is None else out.value(b.max_pump_pressure, p),
               out.name("max_flow_rate", f): flow(b.max_flow_rate),
               "by_kind": {k: out.value(v, p) for k, v in b.by_kind().items()},
               "flow_window": {out.name(k, f): flow(window[k]) for k in ("low", "high", "tool_min", "tool_max",
                                                                        "pump_max", "rig_max")}
               | {"limits": window["limits"],
                  "empty": window["high"] is not None and window["high"] < window["low"]},
               "mwd": {out.name("placement_limit", L): out.value(limit, L), "placement_limit_source": limit_source,
                       "telemetry_band_Hz": None if band is None else [band[0], band[1]],
                       "telemetry_band_source": None if band is None else band[2]},
               "warnings": warnings, "notes": list(dict.fromkeys(list(case.notes) + list(b.notes)))}
    if not args.out:  # inline as records (a DataFrame would turn the sections-only None into NaN)
        summary["terms"] = rows
    return write_rows(args, pd.DataFrame(rows), summary)
