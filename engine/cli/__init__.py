"""`detf` command line: simulate, sweep, map, uncertainty, td, broomstick, calibrate and pressure over a case file.

Exit codes: 0 ok, 2 bad input (one line on stderr, no traceback), 1 internal error.
Output is SI (N, m, s, m/s) unless --units field (klbf, ft, ft/h, lbf/ft).

This module holds the parser and `main` (the exit codes). The rooms beside it: `inputs` (the case with --set,
the output paths, the scheduler), `output` (values in the output units, key names, CSV), `console` (stderr:
bounded lines, progress, what libraries said), and one module per group of commands: `simulate` (simulate,
sweep), `studies` (map, uncertainty), `td` (td, broomstick, calibrate), `pressure` (the standpipe pressure budget),
`rigdata` (a drilling log against the case).
"""
from __future__ import annotations

import argparse
import json
import sys

from engine.cli.console import library_messages, say
from engine.cli.inputs import check_output_paths, check_scheduler
from engine.cli.output import Output
from engine.cli.pressure import cmd_pressure
from engine.cli.rigdata import cmd_rigdata
from engine.cli.simulate import cmd_simulate, cmd_sweep
from engine.cli.studies import cmd_map, cmd_uncertainty
from engine.cli.td import cmd_broomstick, cmd_calibrate, cmd_td
from engine.errors import InputError

COMMANDS = {"simulate": cmd_simulate, "sweep": cmd_sweep, "td": cmd_td, "broomstick": cmd_broomstick,
            "calibrate": cmd_calibrate, "map": cmd_map, "uncertainty": cmd_uncertainty, "pressure": cmd_pressure,
            "rigdata": cmd_rigdata}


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
    m.add_argument("--y", required=True, help="KEY=START:STOP:STEP, e.g. oscillator.frequency=10Hz:25Hz:5Hz; "
                                              "two tools: spacing=50:400:25 (bottom to bottom) with --x the lower "
                                              "tool's oscillators.<i>.distance_from_bit")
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
    t.add_argument("--transfer-threshold", type=float, default=None,
                   help="dWOB/dS below which slack-off counts as locked up (default 0.1, a project choice)")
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
    pr = sub.add_parser("pressure", help="standpipe pressure budget, the pump's limits and the flow-rate window")
    common(pr)
    pr.add_argument("--flow-rate", help="the flow rate to budget (default mud.flow_rate; units allowed, e.g. 30L/s)")
    r = sub.add_parser("rigdata", help="a rig's drilling log: rig states, block weight, friction over bit depth")
    common(r)
    r.add_argument("--log", required=True, help="drilling log: CSV/TSV/XLSX, LAS 2/3 or WITSML 1.4.1.1 log (units "
                                                "in the header)")
    r.add_argument("--interval", default="28.5 m", help="bit-depth interval of each friction fit (default one "
                                                       "stand, 28.5 m; units allowed)")
    r.add_argument("--block-weight", help="the travelling equipment's weight (default: estimated from the log)")
    r.add_argument("--states-out", metavar="PATH", help="write each sample with its rig state as CSV")
    r.add_argument("--friction-out", metavar="PATH", help="write the friction log as CSV")
    r.add_argument("--with-tool", action="store_true",
                   help="also run the transient with the case's tool at each sliding interval (a DETF each: slow)")
    r.add_argument("--states-only", action="store_true",
                   help="rig states and block weight only, no friction fit (a log from another well than the case)")
    for flag, what in (("--on-bottom", "bit within this of the hole depth is on bottom (default 0.3 m)"),
                       ("--block-speed", "block moving faster than this (default 0.02 m/s)"),
                       ("--rpm-rotating", "turning at this rev/min or more (default 5)"),
                       ("--wob-on-bottom", "WOB at least this on bottom (default 10 kN)"),
                       ("--slips-margin", "hookload within this of the block weight is in slips (default 50 kN)")):
        r.add_argument(flag, dest=flag[2:].replace("-", "_"), help=what)
    return p


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (exit 2), like every other bad input."""

    def error(self, message):
        say(f"detf: error: {message} (see {self.prog} --help)")
        raise SystemExit(2)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    out = Output(args.units)
    try:
        check_output_paths(args)
        check_scheduler(args)
        with library_messages() as library_notes:
            summary = COMMANDS[args.command](args, out)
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
