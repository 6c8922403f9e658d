"""From a case to the model a run steps: the case's trajectory and string (with or without the tool), its
buoyancy, its static soft-string profile (`torque_drag`), the mesh, and `build_model`, which starts a run in
the static slack-off state at the target WOB after checking it against `engine.limits`.

    build_model(case, with_tool=True, coarsen=1.0, hookload=None, mesh_points=()) -> Model
    torque_drag(case, mode="slackoff", wob=None) -> TorqueDrag
    tool_free_document(case) -> dict      (the document but the tool: what runs that differ in it share)

It sits below the runner (which builds every run's model here) and the study (which re-exports it).
"""
from __future__ import annotations

from engine import limits
from engine.case import Case
from engine.errors import InputError
from engine.td.softstring import TorqueDrag, soft_string
from engine.transient.model import POINTS_PER_WAVELENGTH, Model, assemble, element_length_for
from engine.well.mud import buoyancy_factor
from engine.well.string import insert_oscillator, lay_out
from engine.well.trajectory import Trajectory, minimum_curvature


def trajectory_of(case: Case) -> Trajectory:
    """The case's well path by minimum curvature, down to its bit depth."""
    return minimum_curvature(case.survey, bit_depth=case.bit_depth)


def segments_of(case: Case, with_tool: bool):
    """The case's string laid out from the bit up, with its tools in place if `with_tool` (and the case has any)."""
    segs = lay_out(case.string, case.bit_depth)
    # No oscillator block (a T&D-only case): the string as it is.
    for osc in (case.oscillators if with_tool else ()):
        segs = insert_oscillator(segs, osc)
    return segs


def buoyancy(case: Case) -> float:
    """The buoyancy factor of the string in the case's mud (dimensionless)."""
    # The string's steel density: the first component's (all library parts are steel).
    return buoyancy_factor(case.mud.density, case.string[0].density)


def tool_free_document(case: Case) -> dict:
    """The case's document without its tool sections (`oscillator`, `oscillators`), as `Case.without(
    "oscillator")` gives it but a shallow copy: the sections left are the case's own, to read (keys of runs
    that differ only in the tool), not to change. (A deep copy per run, stations included, was ≈ 8 % of an
    uncertainty study's CPU time.)"""
    return {k: v for k, v in case.document.items() if k not in ("oscillator", "oscillators")}


def tool_md(case: Case) -> tuple[float, float]:
    """MD of the tool's top and bottom (m)."""
    o = case.oscillator
    return (case.bit_depth - o.distance_from_bit - o.length, case.bit_depth - o.distance_from_bit)


def tool_points(case: Case) -> tuple[float, ...]:
    """The distances from the bit (m) of the tools' nodes: each tool's bottom, its pulser's top and its top
    (one tool: those three), in the order of `case.oscillators`."""
    return tuple(x for o in case.oscillators
                 for x in (o.distance_from_bit, o.pulser_distance, o.distance_from_bit + o.length))


def torque_drag(case: Case, mode: str = "slackoff", wob: float | None = None, with_tool: bool = True,
                max_step: float = 1.0) -> TorqueDrag:
    """Static soft-string profile of the case (tool in place by default). wob in N; default the case's WOB
    when sliding, 0 (off bottom) for pickup and rotating."""
    if wob is None:
        wob = case.drilling.wob if mode == "slackoff" else 0.0
    return soft_string(trajectory_of(case), case.bit_depth, segments_of(case, with_tool), buoyancy(case),
                       case.hole.friction_cased, case.hole.friction_open, case.hole.casing_shoe, mode, wob,
                       max_step=max_step, hole_diameter=case.hole.bit_diameter,
                       helical_contact=case.numerics.helical_contact, casing_id=case.hole.casing_id,
                       **_pump_open_pair(case, with_tool))


def build_model(case: Case, with_tool: bool = True, coarsen: float = 1.0, hookload: float | None = None,
                mesh_points: tuple[float, ...] = ()) -> Model:
    """The lumped model of a run on `case`, initialised in the static slack-off state at the target WOB.

    The mesh is the case's (`element_length`), the same with and without the tool; `coarsen` = 2 gives the
    coarser companion run used for the numerical-error estimate.

    With `hookload` (N) the run holds that hookload instead (the 'hookload' DETF basis: the tool run keeps the
    baseline's): the static state is then the one at the WOB that hookload gives for this string, found by
    secant steps. (The hookload does not fall 1:1 with the WOB: in the build section the tension lifts the pipe
    off the low side, so a lower WOB lowers the contact too; on the study case ≈ 1.8 N of hookload per N.)
    mesh_points: further nodes, distances from the bit (m): a sweep's union of its runs' tool nodes, so that
    its tool runs share one mesh (`engine.transient.model.node_distances`).
    """
    wob = case.drilling.wob
    model = _model_at(case, with_tool, wob, coarsen, mesh_points)
    if hookload is None:
        return model
    prev = None
    for _ in range(8):
        miss = model.hookload - hookload
        if abs(miss) < 1e-3 * max(1.0, abs(hookload)) * 1e-3:
            break
        slope = -1.0 if prev is None else (model.hookload - prev[1]) / (wob - prev[0])
        if not slope < 0:  # the hookload must fall as the WOB rises; else fall back to 1:1
            slope = -1.0
        prev = (wob, model.hookload)
        wob = wob - miss / slope
        if not wob > case.drilling.wob_threshold:
            raise InputError(f"study.detf_basis hookload: the baseline's hookload gives the tool string a static "
                             f"WOB of {wob / 1e3:.1f} kN, at or below drilling.wob_threshold")
        model = _model_at(case, with_tool, wob, coarsen, mesh_points)
    return model


def _model_at(case: Case, with_tool: bool, wob: float, coarsen: float = 1.0, mesh_points=()) -> Model:
    traj = trajectory_of(case)
    segs = segments_of(case, with_tool)
    h, mesh_notes = element_length(case, coarsen)
    _check_mesh(case, segs, with_tool, h)
    static = soft_string(traj, case.bit_depth, segs, buoyancy(case), case.hole.friction_cased,
                         case.hole.friction_open, case.hole.casing_shoe, "slackoff", wob,
                         max_step=min(1.0, h / 2), hole_diameter=case.hole.bit_diameter,
                         helical_contact=case.numerics.helical_contact, casing_id=case.hole.casing_id,
                         buckling_loads=False, **_pump_open_pair(case, with_tool))  # the model needs no loads
    check_reachable(static)
    n = case.numerics
    pump_open = tuple(t.pump_open_force for t in case.tools) if with_tool else ()
    model = assemble(segs, case.bit_depth, traj, static, case.hole.friction_cased, case.hole.friction_open,
                     case.hole.casing_shoe, buoyancy(case), n.damping, case.oscillators if with_tool else None,
                     wob, case.drilling.wob_threshold, case.drilling.c_rop, h,
                     time_step_safety=n.time_step_safety, fixed_bit=n.bit_model == "fixed",
                     update_contact=n.contact_update, plastic_viscosity=case.mud.plastic_viscosity,
                     hole_diameter=case.hole.bit_diameter, notes=mesh_notes,
                     static_friction_ratio=case.hole.static_friction_ratio, pump_open_force=pump_open,
                     mesh_points=mesh_points)
    limits.check_run(model.n_nodes, model.dt, n.longest, n.sample_interval,  # before any run allocates
                     "numerics.duration" if n.fixed else "numerics.max_duration")
    return model


def element_length(case: Case, coarsen: float = 1.0) -> tuple[float, tuple[str, ...]]:
    """The case's element length (m) and notes, the same for the tool run and its baseline (see
    `engine.transient.model.element_length_for`); `coarsen` multiplies it (a coarser companion run)."""
    h, notes = element_length_for(case.numerics.element_length, lay_out(case.string, case.bit_depth),
                                  case.oscillators)
    return h * coarsen, notes


def _check_mesh(case: Case, segs, with_tool: bool, element: float) -> None:
    """Refuse a mesh above `limits.MAX_NODES` before it is built (element refinement can explode it)."""
    # The tool run is checked from the requested length, so a refinement to resolve the wavelength is named as
    # the cause; the baseline shares the tool run's (already refined) mesh.
    requested = case.numerics.element_length
    limits.check_mesh(case.bit_depth, requested if (with_tool and requested) else element,
                      min(s.component.wave_speed for s in segs),
                      max(o.frequency for o in case.oscillators) if with_tool else None, POINTS_PER_WAVELENGTH)


def check_reachable(static: TorqueDrag) -> None:
    """Refuse a slack-off state the rig cannot hold: lock-up below surface, or a hookload below zero (the
    whole string's weight slacked off and still short of the WOB)."""
    if static.locked:
        raise InputError(f"drilling.wob: {static.wob / 1e3:g} kN cannot be reached — the string locks up "
                         f"(helically buckled, its wall contact runs away) at MD {static.lockup_md:.0f} m; "
                         f"see `detf td --mode slackoff` for the WOB that can be reached")
    if static.hookload < 0:
        raise InputError(f"drilling.wob: {static.wob / 1e3:g} kN cannot be reached — it needs a hookload of "
                         f"{static.hookload / 1e3:.1f} kN (the surface would have to push); see "
                         f"`detf td --mode slackoff` for the WOB that can be reached")


def _pump_open_pair(case: Case, with_tool: bool) -> dict:
    """soft_string's point forces for the mean pump-open force of each tool: + down at its shock tool's lower
    end, − at its top (distances from the bit, N); none without a tool or the force."""
    pairs = ()
    for osc, tool in zip(case.oscillators if with_tool else (), case.tools):
        if tool.pump_open_force:
            force = tool.pump_open_force
            pairs += ((osc.pulser_distance, force), (osc.distance_from_bit + osc.length, -force))
    return {"point_forces": pairs} if pairs else {}
