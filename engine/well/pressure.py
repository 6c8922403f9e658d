"""The standpipe pressure budget: what the pump pays to circulate the mud at a flow rate, term by term, and the
flow-rate window that keeps every tool in its range and the pump below its limits.

    p_SPP = Δp_surface + Σ Δp_bore + Σ Δp_tool,mean + Δp_motor + Δp_bit + Σ Δp_annulus

Frictional terms only: with one mud in the string and the annulus the hydrostatic heads cancel (a U-tube).
The mud is a Bingham plastic from the case's PV (μ_p) and YP (τ_y); the power law would be another curve
through the same two dial readings (θ600 = 2PV + YP, θ300 = PV + YP), so it adds nothing without more readings.

Sources (B86: Bourgoyne, Millheim, Chenevert & Young 1986, *Applied Drilling Engineering*, SPE Textbook 2,
ch. 4; G11: Guo & Liu 2011, *Applied Drilling Circulation Systems*, ch. 2, which restates B86 in SI):

- Pipe, laminar: Buckingham–Reiner, exact for a Bingham plastic (B86 ch. 4), solved for the wall stress:
      v = d τ_w / (8 μ_p) · [1 − (4/3) ξ + (1/3) ξ⁴],  ξ = τ_y/τ_w,  dp/dL = 4 τ_w / d
  (the textbook's linear form dp/dL = 32 μ_p v/d² + 16 τ_y/(3d), G11 Eq. 2.58, drops the ξ⁴ term and
  over-predicts at low flow; it is kept as `laminar_gradient_linear`).
- Annulus, laminar: the exact Bingham slot (B86 ch. 4), gap H = (d₂ − d₁)/2:
      v = H τ_w / (6 μ_p) · [1 − (3/2) ξ + (1/2) ξ³],  dp/dL = 2 τ_w / H
  (linear form 48 μ_p v/(d₂−d₁)² + 6 τ_y/(d₂−d₁), G11 Eq. 2.59).
- Regime: turbulent when Re = ρ v d/μ_p exceeds the critical Reynolds number of the Hedstrom number
  He = ρ τ_y d²/μ_p² by Hanks (1963, AIChE J. 9, 306): x_c/(1 − x_c)³ = He/16 800,
  Re_c = He (1 − 4/3 x_c + x_c⁴/3)/(8 x_c) (the basis of B86's Re_c–He chart). In an annulus d is the slot
  equivalent d_e = 0.816 (d₂ − d₁) = √(2/3)(d₂ − d₁) (B86 ch. 4). Where turbulent, the larger of the two
  losses is kept (B86, G11 p. 37: near transition compute both).
- Turbulent: Fanning f = 0.0791/Re^0.25 (Blasius, smooth pipe, Re up to ~10⁵; Re on μ_p as B86 does),
  dp/dL = 2 f ρ v²/d (pipe) or 2 f ρ v²/d_e (annulus) — B86's 1800 and 1396 field forms, G11 Eqs. 2.60–2.61.
- Bit: Δp_b = ρ Q²/(2 C_d² A_t²), C_d = 0.95 (B86 ch. 4; G11 Eq. 2.86); A_t = Σ π/4 (N_i/32 in)².
- Surface lines: a typical combination 1–4 of standpipe, hose, swivel and kelly as an equivalent length of
  drill pipe (B86 ch. 4; G11 Table 2.2, after the IADC classes): typical figures, not the rig's.
- Tool: each oscillator's mean drop (engine.well.hydraulics, scaled as ρQ²).
- Motor: off-bottom drop scaled as ρQ² (the same orifice-type law: an assumption) plus the on-bottom
  differential the driller runs; the defaults are typical (DEFAULT_MOTOR).

Left out, and said in the notes: tool joints (API RP 13D has a term for them), eccentricity, pipe rotation,
the MWD's own drop, temperature and pressure effects on the mud. All values SI: m, m/s, m³/s, Pa, kg/m³, Pa·s.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

from engine.case.schema import SCHEMA, optional_section
from engine.errors import InputError
from engine.well.string import insert_oscillator, lay_out

IN = 0.0254  # m
FT = 0.3048  # m
PSI = 6894.757293168  # Pa
GPM = 3.785411784e-3 / 60.0  # m³/s
PPG = 0.45359237 / 3.785411784e-3  # kg/m³
HANKS_CONSTANT = 16800.0  # Hanks (1963): x_c/(1 − x_c)³ = He/16 800
BLASIUS = (0.0791, 0.25)  # Fanning f = 0.0791 Re^-0.25 (Blasius 1913)
SLOT_EQUIVALENT = math.sqrt(2.0 / 3.0)  # d_e = 0.816 (d₂ − d₁) (B86 ch. 4)
DISCHARGE_COEFFICIENT = 0.95  # G11 Eq. 2.86: "0.95 as a more practical limit"
# Surface equipment combinations 1-4 as (equivalent length, inner diameter) of drill pipe, typical figures
# (G11 Table 2.2 after B86 ch. 4): 1: 437 ft of 3½" 13.3 lb/ft; 2: 761 ft of 4½" 16.6 lb/ft; 3: 816 ft and
# 4: 576 ft of 5" 19.5 lb/ft.
SURFACE_CASES = {1: (437 * FT, 2.764 * IN), 2: (761 * FT, 3.826 * IN), 3: (816 * FT, 4.276 * IN),
                 4: (576 * FT, 4.276 * IN)}
DEFAULT_SURFACE_CASE = 3  # typical of a top-drive rig (no kelly): closer to combination 3 or 4
# A 6¾" positive-displacement motor when the case gives no figures: TYPICAL, not from a data sheet. The
# on-bottom differential is inside the 300-800 psi a vendor glossary gives as typical (gadrilling.com,
# "motor differential pressure"); the off-bottom drop near rated flow (~100-250 psi) is unsourced.
DEFAULT_MOTOR = {"no_load_pressure_drop": 175 * PSI, "flow_rate_ref": 500 * GPM, "density_ref": 10 * PPG,
                 "differential_pressure": 400 * PSI}
# When the case gives no bit: 3 × 14/32" nozzles (TFA 0.451 in²), TYPICAL, not the case's bit.
DEFAULT_NOZZLES = (14, 14, 14)
REYNOLDS_NEWTONIAN = 2100.0  # Hanks' Re_c as He -> 0


@dataclass(frozen=True)
class Flow:
    """One section's flow: velocity v (m/s), Reynolds number Re (on μ_p), Hedstrom He, critical Re_c, regime
    ('laminar' or 'turbulent') and the frictional gradient dp/dL (Pa/m)."""

    velocity: float
    reynolds: float
    hedstrom: float
    critical_reynolds: float
    regime: str
    gradient: float


@dataclass(frozen=True)
class Term:
    """One line of the budget: `kind` (surface, bore, tool, motor, bit, annulus), a label, its pressure drop (Pa),
    length (m, sections only), regime and velocity (sections), where its figure came from (`source`) and
    whether that figure is typical rather than the case's (`typical`)."""

    kind: str
    label: str
    pressure: float
    length: float | None = None
    regime: str | None = None
    velocity: float | None = None
    source: str = ""
    typical: bool = False


@dataclass(frozen=True)
class Budget:
    """The standpipe pressure at `flow_rate` (m³/s): its terms, the total (Pa), the pump's limits (Pa, m³/s;
    None when the case gives none), warnings (a limit passed) and notes (what was assumed)."""

    flow_rate: float
    terms: tuple[Term, ...]
    max_pump_pressure: float | None = None
    max_flow_rate: float | None = None
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = field(default=())

    @property
    def total(self) -> float:
        """Standpipe pressure (Pa): the sum of the terms."""
        return float(sum(t.pressure for t in self.terms))

    def by_kind(self) -> dict[str, float]:
        """Pa per kind of term (surface, bore, tool, motor, bit, annulus), in the budget's order."""
        out: dict[str, float] = {}
        for t in self.terms:
            out[t.kind] = out.get(t.kind, 0.0) + t.pressure
        return out


def hanks_critical_reynolds(hedstrom: float) -> float:
    """Critical Reynolds number of a Bingham plastic from its Hedstrom number (Hanks 1963): solve
    x/(1 − x)³ = He/16 800 for x = τ_y/τ_w at transition (bisection: the left side rises from 0 to ∞ on
    [0, 1)), then Re_c = He (1 − 4x/3 + x⁴/3)/(8x). He -> 0 gives 2100 (Newtonian)."""
    if hedstrom < 1e-6:
        return REYNOLDS_NEWTONIAN
    target, lo, hi = hedstrom / HANKS_CONSTANT, 0.0, 1.0
    for _ in range(200):
        x = 0.5 * (lo + hi)
        if x / (1.0 - x) ** 3 < target:
            lo = x
        else:
            hi = x
    x = 0.5 * (lo + hi)
    return hedstrom * (1.0 - 4.0 * x / 3.0 + x ** 4 / 3.0) / (8.0 * x)


def _wall_stress(speed_of, tau_y: float, upper: float) -> float:
    """The wall stress τ_w (Pa) > τ_y at which the laminar mean velocity `speed_of(τ_w)` equals the target
    (speed_of returns velocity minus target; it rises with τ_w): bisection on (τ_y, upper]."""
    lo, hi = tau_y, upper
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if speed_of(mid) < 0.0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * hi:
            break
    return 0.5 * (lo + hi)


def laminar_pipe_gradient(v: float, d: float, mu_p: float, tau_y: float) -> float:
    """dp/dL (Pa/m) of laminar Bingham flow at mean velocity v (m/s) in a pipe of diameter d (m): the exact
    Buckingham–Reiner relation solved for τ_w (module docstring)."""
    if v <= 0.0:
        return 0.0

    def excess(tw):
        xi = tau_y / tw
        return d * tw / (8.0 * mu_p) * (1.0 - 4.0 / 3.0 * xi + xi ** 4 / 3.0) - v
    # The linear form's τ_w (8 μ v/d + 4/3 τ_y) is above the exact one: a safe upper bracket.
    tw = _wall_stress(excess, tau_y, 8.0 * mu_p * v / d + 4.0 / 3.0 * tau_y + 1e-9)
    return 4.0 * tw / d


def laminar_slot_gradient(v: float, d_outer: float, d_inner: float, mu_p: float, tau_y: float) -> float:
    """dp/dL (Pa/m) of laminar Bingham flow at mean velocity v (m/s) in a concentric annulus (m), as a slot of
    gap H = (d₂ − d₁)/2: the exact slot relation solved for τ_w (module docstring)."""
    if v <= 0.0:
        return 0.0
    gap = 0.5 * (d_outer - d_inner)

    def excess(tw):
        xi = tau_y / tw
        return gap * tw / (6.0 * mu_p) * (1.0 - 1.5 * xi + 0.5 * xi ** 3) - v
    tw = _wall_stress(excess, tau_y, 6.0 * mu_p * v / gap + 1.5 * tau_y + 1e-9)
    return 2.0 * tw / gap


def laminar_gradient_linear(v: float, d: float, mu_p: float, tau_y: float, annulus_gap: float | None = None) -> float:
    """The textbooks' linear laminar forms (Pa/m): pipe 32 μ_p v/d² + 16 τ_y/(3d) (G11 Eq. 2.58); annulus
    (annulus_gap = d₂ − d₁) 48 μ_p v/(d₂−d₁)² + 6 τ_y/(d₂−d₁) (G11 Eq. 2.59). Over-predict at low flow."""
    if annulus_gap is not None:
        return 48.0 * mu_p * v / annulus_gap ** 2 + 6.0 * tau_y / annulus_gap
    return 32.0 * mu_p * v / d ** 2 + 16.0 * tau_y / (3.0 * d)


def _flow(q: float, area: float, d_regime: float, laminar, density: float, mu_p: float, tau_y: float) -> Flow:
    """Regime by Hedstrom/Hanks on the diameter `d_regime` (d, or d_e in an annulus), then the gradient:
    laminar, or the larger of the laminar and the Blasius turbulent ones."""
    v = q / area
    re = density * v * d_regime / mu_p
    he = density * tau_y * d_regime ** 2 / mu_p ** 2
    re_c = hanks_critical_reynolds(he)
    lam = laminar(v)
    if re <= re_c:
        return Flow(v, re, he, re_c, "laminar", lam)
    a, b = BLASIUS
    turb = 2.0 * (a / re ** b) * density * v ** 2 / d_regime
    return Flow(v, re, he, re_c, "turbulent", max(lam, turb))


def pipe_flow(q: float, d: float, density: float, mu_p: float, tau_y: float) -> Flow:
    """Bingham flow of q (m³/s) in a pipe of inner diameter d (m)."""
    return _flow(q, math.pi * d ** 2 / 4.0, d, lambda v: laminar_pipe_gradient(v, d, mu_p, tau_y),
                 density, mu_p, tau_y)


def annulus_flow(q: float, d_outer: float, d_inner: float, density: float, mu_p: float, tau_y: float) -> Flow:
    """Bingham flow of q (m³/s) in a concentric annulus between d_inner and d_outer (m)."""
    area = math.pi * (d_outer ** 2 - d_inner ** 2) / 4.0
    return _flow(q, area, SLOT_EQUIVALENT * (d_outer - d_inner),
                 lambda v: laminar_slot_gradient(v, d_outer, d_inner, mu_p, tau_y), density, mu_p, tau_y)


def nozzle_area(sizes) -> float:
    """Total flow area (m²) of nozzles of `sizes` 32nds of an inch: Σ π/4 (N/32 in)²."""
    return sum(math.pi / 4.0 * (n / 32.0 * IN) ** 2 for n in sizes)


def bit_pressure_drop(q: float, density: float, tfa: float, cd: float = DISCHARGE_COEFFICIENT) -> float:
    """Pressure drop (Pa) across the bit's nozzles: ρ Q²/(2 C_d² A_t²) (B86 ch. 4; G11 Eq. 2.86)."""
    return density * q ** 2 / (2.0 * cd ** 2 * tfa ** 2)


def section_values(case, section: str) -> tuple[dict, set]:
    """The case's optional `section` (rig, bit, motor, mwd) in SI with the schema's defaults filled, and the
    set of keys the case gave (the others are defaults, reported as typical)."""
    given = dict(case.document.get(section) or {})
    values = {k: given.get(k, default) for k, (_, default, _) in SCHEMA[section].items()}
    optional_section(given, section, values)
    return values, set(given)


def _hole_sections(case) -> tuple[list[tuple[float, float, float]], list[str]]:
    """The hole as (from, to distance from the bit, m; hole diameter, m), bit first, and notes: open hole
    (the bit diameter) below the shoe; above it the casing ID when the schema has `hole.casing_id` and the
    case gives it, else the bit diameter (as engine.well.mud does)."""
    hole = case.document["hole"]
    shoe = case.bit_depth - case.hole.casing_shoe  # distance from the bit
    casing = hole.get("casing_id") if "casing_id" in SCHEMA["hole"] else None
    notes = []
    if casing is None and case.hole.casing_shoe > 0:
        notes.append("annulus above the casing shoe: the hole taken as the bit diameter (no hole.casing_id)")
    return [(0.0, shoe, case.hole.bit_diameter), (shoe, case.bit_depth, casing or case.hole.bit_diameter)], notes


def _tool_mean_drop(case, q: float, i: int = 0) -> tuple[float, str, bool] | None:
    """Tool `i` of `case.oscillators`' mean pressure drop at flow q (Pa), its source and whether it is typical;
    None when the case has no such tool. Scaled as ρQ² from the case's flow (engine.well.hydraulics)."""
    if i >= len(case.oscillators) or i >= len(case.tools):
        return None
    osc, tool = case.oscillators[i], case.tools[i]
    q0 = case.mud.flow_rate
    if tool.mean_pressure_drop is not None:
        if q0 <= 0.0:
            mean = case.with_value("mud.flow_rate", q).tools[i].mean_pressure_drop if q > 0 else 0.0
        else:
            mean = tool.mean_pressure_drop * (q / q0) ** 2
        return mean, tool.sources.get("mean_pressure_drop", "engine.well.hydraulics"), "assumed" in \
            tool.sources.get("mean_pressure_drop", "")
    # No hydraulics: F = ½ Δp A_po and Δp_mean = ½ Δp give Δp_mean = F/A_po, with the pump-open area of the
    # catalogue tool nearest in OD (typical), scaled as ρQ² from the case's flow.
    near = min(_catalogue_si(), key=lambda r: abs(r["od"] - osc.od))
    area = near["hydraulics"]["pump_open_area"]
    mean = osc.force_amplitude / area * ((q / q0) ** 2 if q0 > 0 else 1.0)
    return mean, (f"typical: F/A_po with the force at mud.flow_rate and the pump-open area of the catalogue's "
                  f"{near['name']} ({area:g} m², typical)"), True


def tool_term_label(case, i: int) -> str:
    """The budget's label of tool `i`: 'oscillator (mean drop)' for one tool, else 'oscillators[i] at D m
    (mean drop)' (the case file's name and its distance from the bit, m)."""
    if len(case.oscillators) == 1:
        return "oscillator (mean drop)"
    return f"{case.tool_label(i)} at {case.oscillators[i].distance_from_bit:g} m (mean drop)"


def tools_flow_range(case) -> tuple[float | None, float | None]:
    """The flow rates (m³/s) inside every tool's range: the highest minimum and the lowest maximum over the
    tools whose data give them (None: no tool bounds that end)."""
    lows = [t.flow_range[0] for t in case.tools if t.flow_range and t.flow_range[0] is not None]
    highs = [t.flow_range[1] for t in case.tools if t.flow_range and t.flow_range[1] is not None]
    return (max(lows) if lows else None), (min(highs) if highs else None)


@functools.lru_cache(maxsize=1)
def _catalogue_si() -> tuple[dict, ...]:
    """The catalogue's records in SI, read once per process: converting them through pint took ≈ 35 ms per
    budget, and `flow_window` makes up to 42 budgets (the dashboard recomputes the advice on every edit)."""
    from engine.well.hydraulics import load_catalogue, record_si

    return tuple(record_si(k, r) for k, r in load_catalogue().items())


def _motor(case, q: float, density: float) -> Term | None:
    """The motor's drop when the case has a `motor` section or a string component of kind 'motor'."""
    has_part = any("motor" in c.kind.lower() for c in case.string)
    if "motor" not in case.document and not has_part:
        return None
    values, given = section_values(case, "motor")
    vals = {k: (values[k] if values.get(k) is not None else DEFAULT_MOTOR[k]) for k in DEFAULT_MOTOR}
    typical = sorted(set(DEFAULT_MOTOR) - given)
    off = vals["no_load_pressure_drop"] * (density / vals["density_ref"]) * (q / vals["flow_rate_ref"]) ** 2
    source = "off-bottom drop scaled as ρQ² + the on-bottom differential"
    if typical:
        source += f"; typical 6¾\" motor for motor.{', motor.'.join(typical)} (no data sheet)"
    return Term("motor", "mud motor", off + vals["differential_pressure"], source=source, typical=bool(typical))


def budget(case, flow_rate: float | None = None) -> Budget:
    """The standpipe pressure budget of `case` at `flow_rate` (m³/s; default the case's mud.flow_rate).

    Raises InputError when the mud cannot be computed (a zero plastic viscosity)."""
    q = case.mud.flow_rate if flow_rate is None else float(flow_rate)
    rho, mu_p, tau_y = case.mud.density, case.mud.plastic_viscosity, case.mud.yield_point
    if mu_p <= 0.0:
        raise InputError("mud.plastic_viscosity: 0; the pressure budget needs the mud's plastic viscosity",
                         key="mud.plastic_viscosity")
    if not 0.0 <= q <= 0.2:
        raise InputError(f"--flow-rate: {q * 1000:g} L/s is outside 0 to 200 L/s", key="--flow-rate")
    rig, rig_given = section_values(case, "rig")
    terms, notes = [], ["frictional pressure only: with one mud in the string and the annulus the hydrostatic "
                        "heads cancel", "tool joints, eccentricity, pipe rotation and the MWD's own drop are "
                        "left out (smooth concentric sections)"]
    length, d_surf = SURFACE_CASES[rig["surface_case"]]
    flow = pipe_flow(q, d_surf, rho, mu_p, tau_y)
    typical_surface = "surface_case" not in rig_given
    terms.append(Term("surface", f"surface lines (combination {rig['surface_case']})", flow.gradient * length,
                      length, flow.regime, flow.velocity,
                      f"typical: {length / FT:.0f} ft of {d_surf / IN:.3f} in pipe (B86 ch. 4; G11 Table 2.2)"
                      + ("; rig.surface_case not given: combination 3" if typical_surface else ""), True))
    segments = lay_out(case.string, case.bit_depth)
    for osc in case.oscillators:  # every tool takes its place in the string (bore and annulus)
        segments = insert_oscillator(segments, osc)
    holes, hole_notes = _hole_sections(case)
    notes += hole_notes
    for seg in reversed(segments):  # the mud's path: down the bore from the surface
        kind = seg.component.kind.lower()
        if "motor" in kind or seg.component.name.startswith("oscillator"):
            continue  # lumped drops (the motor's bore is an EA equivalent, not a flow path)
        flow = pipe_flow(q, seg.component.id, rho, mu_p, tau_y)
        terms.append(Term("bore", f"{seg.component.name} bore ({seg.component.id * 1000:.1f} mm)",
                          flow.gradient * seg.length, seg.length, flow.regime, flow.velocity,
                          "Bingham pipe flow (B86 ch. 4)"))
    for i in range(len(case.oscillators)):  # each tool's mean drop a term of its own, in the case's order
        tool = _tool_mean_drop(case, q, i)
        if tool is not None:
            terms.append(Term("tool", tool_term_label(case, i), tool[0], source=tool[1], typical=tool[2]))
    motor = _motor(case, q, rho)
    if motor is not None:
        terms.append(motor)
    bit, bit_given = section_values(case, "bit")
    if bit.get("tfa") is not None:
        tfa, what = bit["tfa"], f"TFA {bit['tfa'] * 1e6:.0f} mm²"
    else:
        sizes = bit.get("nozzles") or DEFAULT_NOZZLES
        tfa, what = nozzle_area(sizes), f"nozzles {'-'.join(map(str, sizes))}/32 in"
    typical_bit = not ({"tfa", "nozzles"} & bit_given)
    cd = bit["discharge_coefficient"]
    terms.append(Term("bit", f"bit ({what})", bit_pressure_drop(q, rho, tfa, cd),
                      source=f"ρQ²/(2 C_d² A_t²), C_d {cd:g} (B86 ch. 4; G11 Eq. 2.86)"
                             + ("; no bit.tfa or bit.nozzles: typical 3 × 14/32 in" if typical_bit else ""),
                      typical=typical_bit))
    for seg in segments:  # up the annulus from the bit
        for lo, hi, d_hole in holes:
            a, b = max(seg.bottom, lo), min(seg.top, hi)
            if b - a <= 1e-9:
                continue
            od = seg.component.od
            if od >= d_hole:
                continue  # at gauge (a stabiliser, the bit): no annulus worth a term
            flow = annulus_flow(q, d_hole, od, rho, mu_p, tau_y)
            terms.append(Term("annulus", f"annulus {d_hole * 1000:.1f} × {od * 1000:.1f} mm ({seg.component.name})",
                              flow.gradient * (b - a), b - a, flow.regime, flow.velocity,
                              "Bingham slot flow, regime on 0.816 (d₂ − d₁) (B86 ch. 4)"))
    out = Budget(q, tuple(terms), rig["max_pump_pressure"], rig["max_flow_rate"], (), tuple(notes))
    return Budget(q, out.terms, out.max_pump_pressure, out.max_flow_rate, tuple(limit_warnings(out)), out.notes)


def limit_warnings(b: Budget) -> list[str]:
    """Sentences for a flow rate or a standpipe pressure beyond the rig's limits (rig.max_flow_rate,
    rig.max_pump_pressure)."""
    out = []
    if b.max_pump_pressure is not None and b.total > b.max_pump_pressure:
        out.append(f"standpipe pressure {b.total / 1e5:.1f} bar ({b.total / PSI:.0f} psi) at {b.flow_rate * 1000:.1f} "
                   f"L/s is above the pump's limit rig.max_pump_pressure {b.max_pump_pressure / 1e5:.1f} bar "
                   f"({b.max_pump_pressure / PSI:.0f} psi)")
    if b.max_flow_rate is not None and b.flow_rate > b.max_flow_rate * (1 + 1e-12):
        out.append(f"flow rate {b.flow_rate * 1000:.1f} L/s is above the pump's limit rig.max_flow_rate "
                   f"{b.max_flow_rate * 1000:.1f} L/s")
    return out


def flow_window(case) -> dict:
    """The flow rates (m³/s) that keep every tool in its flow range and the pump within its limits.

    Returns tool_min / tool_max (the range every tool accepts, `tools_flow_range`; None when not known), pump_max (the flow at which the
    standpipe pressure reaches rig.max_pump_pressure, None without a limit), rig_max (rig.max_flow_rate),
    low / high (the window; high < low means there is none) and `limits` (what sets each end)."""
    lo_tool, hi_tool = tools_flow_range(case)
    first = budget(case)
    pump_max = None
    if first.max_pump_pressure is not None:
        p_max = first.max_pump_pressure
        lo, hi = 0.0, 0.2  # the schema's bound on mud.flow_rate
        if budget(case, hi).total <= p_max:
            pump_max = hi
        else:
            for _ in range(40):  # the standpipe pressure rises with the flow: bisection to ~0.2 mL/s
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if budget(case, mid).total <= p_max else (lo, mid)
            pump_max = lo
    several = len(case.oscillators) > 1
    tool_max_name = "the lowest of the tools' maximum flows" if several else "the tool's maximum flow"
    tool_min_name = "the highest of the tools' minimum flows" if several else "the tool's minimum flow"
    highs = [(v, name) for v, name in ((hi_tool, tool_max_name), (pump_max, "rig.max_pump_pressure"),
                                       (first.max_flow_rate, "rig.max_flow_rate")) if v is not None]
    low = lo_tool if lo_tool is not None else 0.0
    high, high_by = min(highs) if highs else (None, None)
    return {"tool_min": lo_tool, "tool_max": hi_tool, "pump_max": pump_max, "rig_max": first.max_flow_rate,
            "low": low, "high": high,
            "limits": {"low": tool_min_name if lo_tool is not None else None, "high": high_by}}


def window_warnings(window: dict) -> list[str]:
    """A sentence when no flow rate keeps the tool in its range and the pump within its limits."""
    if window["high"] is None or window["high"] >= window["low"]:
        return []
    return [f"no flow rate keeps the tool in its range and the pump within its limits: {window['limits']['low']} "
            f"is {window['low'] * 1000:.1f} L/s, above the {window['high'] * 1000:.1f} L/s that "
            f"{window['limits']['high']} allows"]


def case_warnings(case) -> list[str]:
    """What `detf simulate` / `detf td` print as warnings about the hydraulics: the pump's limits passed at the
    case's flow rate (only when the case gives rig limits) and the MWD's (engine.well.mwd)."""
    from engine.well import mwd

    out = []
    rig, given = section_values(case, "rig")
    if {"max_pump_pressure", "max_flow_rate"} & given:
        try:
            out += list(budget(case).warnings) + window_warnings(flow_window(case))
        except InputError as exc:  # a T&D run does not need the budget: say why it is missing, do not refuse
            out.append(f"the pump's limits were not checked: {exc}")
    return out + mwd.mwd_warnings(case)


def flow_rate_advice(case, system: str = "si") -> tuple[str, bool]:
    """What the dashboard shows where the flow rate is set: the standpipe pressure at the case's flow, the
    flow-rate window (tool range and pump limits) and the warnings, in `system`'s units; and True when there
    is a warning (shown in red). A case the budget cannot compute gives its message and True."""
    from engine import wording

    try:
        b = budget(case)
        window = flow_window(case)
        warnings = case_warnings(case)
    except InputError as exc:
        return f"Pressure budget: {exc}", True
    text = (f"Standpipe pressure ≈ {wording.q(b.total, 'pump_pressure', system, 0)} at "
            f"{wording.q(b.flow_rate, 'flow_rate', system, 1)} (typical surface lines"
            + ("" if "tfa" in (case.document.get("bit") or {}) or "nozzles" in (case.document.get("bit") or {})
               else " and bit") + " where the case gives none; `detf pressure` has every term)")
    if b.max_pump_pressure is not None:
        text += f"; pump limit {wording.q(b.max_pump_pressure, 'pump_pressure', system, 0)}"
    if window["high"] is not None or window["tool_min"] is not None:
        high = "—" if window["high"] is None else wording.q(window["high"], "flow_rate", system, 1)
        text += (f". Flow rate that keeps the tool in its range and the pump within its limits: "
                 f"{wording.q(window['low'], 'flow_rate', system, 1)} to {high}")
        if window["limits"]["high"]:
            text += f" (upper end: {window['limits']['high']})"
    text += "."
    if warnings:
        text += " " + " ".join(f"Warning: {w}." for w in warnings)
    return text, bool(warnings)
