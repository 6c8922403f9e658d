"""Analyses over a case: one simulation, DETF, one-parameter sweeps, quarter-wave lines, placement advice.

    simulate(case, with_tool=True) -> Run
    detf(case) -> Detf                     (tool run minus its baseline)
    sweep(case, key, values, series=...) -> Sweep
    torque_drag(case, mode, wob=None) -> TorqueDrag

DETF = mean WOB with the oscillator running − mean WOB without it, both after the start-up transient. The
baseline is the same well and string without the tool (no pulser, no shock tool: the pipe it would replace).
A sweep shares one baseline among all values that leave the baseline unchanged (the oscillator's own
settings); any other parameter (friction, ROP, WOB, ...) gets a baseline per value.
"""
from __future__ import annotations

import math
import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from engine import limits, wording
from engine.transient import dynamics, runner
from engine.case import FIXED_TRANSIENT, Case, canonical_json
from engine.errors import InputError
from engine.transient.model import Model, assemble, element_length_for
from engine.well.mud import buoyancy_factor
from engine.td.softstring import TorqueDrag, soft_string
from engine.well.string import insert_oscillator, lay_out, travel_time_wave_speed
from engine.well.trajectory import Trajectory, minimum_curvature

block_mean = runner.block_mean

CHUNK_SECONDS = 0.5  # simulated time between progress reports / cancel checks
MIN_DISTANCE_FROM_BIT = 75.0  # m; closer, the tool interferes with the MWD (study's advice)
TYPICAL_DURATION = 20.0  # s, an accuracy-controlled run's expected length (progress estimates only)


class Cancelled(Exception):
    """Raised inside a run when its cancel event is set; partial results are discarded."""


@dataclass(frozen=True, eq=False)
class Run:
    """One transient simulation. Series per sample: time (s, sample end), wob (N), bit_velocity and
    top_velocity (m/s, + down). mean_wob and its block-averaging standard error (N) after the transient;
    rop (m/s) the mean bit speed after the transient; hookload (N) held constant at the surface."""

    time: np.ndarray
    wob: np.ndarray
    bit_velocity: np.ndarray
    top_velocity: np.ndarray
    mean_wob: float
    mean_wob_err: float
    rop: float
    hookload: float
    with_tool: bool
    n_nodes: int
    dt: float
    wall_time: float
    notes: tuple[str, ...] = ()
    snapshots: dict = field(default_factory=dict)
    duration: float = math.nan  # simulated time used, s
    transient: float = math.nan  # start-up discarded before averaging (given or detected), s
    converged: bool = True  # False: an accuracy-controlled run hit max_duration before its tolerance
    mean_wob_coarse: float = math.nan  # mean WOB of the twice coarser companion run, same window (N)
    element_length: float = math.nan  # m
    static_wob: float | None = None  # WOB of the static state the run started from, N
    friction: "FrictionRecord | None" = None  # per-node means after the transient (run with diagnostics)

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame({"time_s": self.time, "wob_N": self.wob, "hookload_N": self.hookload,
                             "bit_velocity_m_s": self.bit_velocity, "surface_velocity_m_s": self.top_velocity})


@dataclass(frozen=True, eq=False)
class Detf:
    """DETF (N) with its standard error, from a tool run and its baseline."""

    tool: Run
    baseline: Run

    @property
    def value(self) -> float:
        return self.tool.mean_wob - self.baseline.mean_wob

    @property
    def error(self) -> float:
        """Sampling error (N): the block-averaging standard errors of the two means, combined. It says how
        well the run length pins the mean down, not how close the mesh is to the converged answer."""
        return math.hypot(self.tool.mean_wob_err, self.baseline.mean_wob_err)

    sampling_error = error

    @property
    def numerical_error(self) -> float:
        """Mesh-error estimate (N): |DETF − DETF on the twice coarser companion mesh|, both over the same
        window; NaN without companion runs. A bound for a scheme of observed order ≥ 1 (engine.transient.runner)."""
        t, b = self.tool, self.baseline
        return abs((t.mean_wob - t.mean_wob_coarse) - (b.mean_wob - b.mean_wob_coarse))

    @property
    def simulated_time(self) -> float:
        """Simulated seconds of the two runs (s)."""
        return self.tool.duration + self.baseline.duration


def trajectory_of(case: Case) -> Trajectory:
    return minimum_curvature(case.survey, bit_depth=case.bit_depth)


def segments_of(case: Case, with_tool: bool):
    segs = lay_out(case.string, case.bit_depth)
    # No oscillator block (a T&D-only case): the string as it is.
    return insert_oscillator(segs, case.oscillator) if with_tool and case.oscillator is not None else segs


def _buoyancy(case: Case) -> float:
    # The string's steel density: the first component's (all library parts are steel).
    return buoyancy_factor(case.mud.density, case.string[0].density)


def torque_drag(case: Case, mode: str = "slackoff", wob: float | None = None, with_tool: bool = True,
                max_step: float = 1.0) -> TorqueDrag:
    """Static soft-string profile of the case (tool in place by default). wob in N; default the case's WOB
    when sliding, 0 (off bottom) for pickup and rotating."""
    if wob is None:
        wob = case.drilling.wob if mode == "slackoff" else 0.0
    return soft_string(trajectory_of(case), case.bit_depth, segments_of(case, with_tool), _buoyancy(case),
                       case.hole.friction_cased, case.hole.friction_open, case.hole.casing_shoe, mode, wob,
                       max_step=max_step, hole_diameter=case.hole.bit_diameter,
                       helical_contact=case.numerics.helical_contact, **_pump_open_pair(case, with_tool))


def build_model(case: Case, with_tool: bool = True, coarsen: float = 1.0, hookload: float | None = None) -> Model:
    """The lumped model of a run on `case`, initialised in the static slack-off state at the target WOB.

    The mesh is the case's (`element_length`), the same with and without the tool; `coarsen` = 2 gives the
    coarser companion run used for the numerical-error estimate.

    With `hookload` (N) the run holds that hookload instead (the 'hookload' DETF basis: the tool run keeps the
    baseline's): the static state is then the one at the WOB that hookload gives for this string, found by
    secant steps. (The hookload does not fall 1:1 with the WOB: in the build section the tension lifts the pipe
    off the low side, so a lower WOB lowers the contact too; on the study case ≈ 1.8 N of hookload per N.)
    """
    wob = case.drilling.wob
    model = _model_at(case, with_tool, wob, coarsen)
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
        model = _model_at(case, with_tool, wob, coarsen)
    return model


def _model_at(case: Case, with_tool: bool, wob: float, coarsen: float = 1.0) -> Model:
    traj = trajectory_of(case)
    segs = segments_of(case, with_tool)
    h, mesh_notes = element_length(case, coarsen)
    _check_mesh(case, segs, with_tool, h)
    static = soft_string(traj, case.bit_depth, segs, _buoyancy(case), case.hole.friction_cased,
                         case.hole.friction_open, case.hole.casing_shoe, "slackoff", wob,
                         max_step=min(1.0, h / 2), hole_diameter=case.hole.bit_diameter,
                         helical_contact=case.numerics.helical_contact, **_pump_open_pair(case, with_tool))
    check_reachable(static)
    n = case.numerics
    pump_open = case.tool.pump_open_force if (with_tool and case.tool is not None) else 0.0
    model = assemble(segs, case.bit_depth, traj, static, case.hole.friction_cased, case.hole.friction_open,
                     case.hole.casing_shoe, _buoyancy(case), n.damping, case.oscillator if with_tool else None,
                     wob, case.drilling.wob_threshold, case.drilling.c_rop, h,
                     time_step_safety=n.time_step_safety, fixed_bit=n.bit_model == "fixed",
                     update_contact=n.contact_update, plastic_viscosity=case.mud.plastic_viscosity,
                     hole_diameter=case.hole.bit_diameter, notes=mesh_notes,
                     static_friction_ratio=case.hole.static_friction_ratio, pump_open_force=pump_open)
    limits.check_run(model.n_nodes, model.dt, n.longest, n.sample_interval,  # before any run allocates
                     "numerics.duration" if n.fixed else "numerics.max_duration")
    return model


def element_length(case: Case, coarsen: float = 1.0) -> tuple[float, tuple[str, ...]]:
    """The case's element length (m) and notes, the same for the tool run and its baseline (see
    `engine.transient.model.element_length_for`); `coarsen` multiplies it (a coarser companion run)."""
    h, notes = element_length_for(case.numerics.element_length, lay_out(case.string, case.bit_depth),
                                  case.oscillator)
    return h * coarsen, notes


def _check_mesh(case: Case, segs, with_tool: bool, element: float) -> None:
    """Refuse a mesh above `limits.MAX_NODES` before it is built (element refinement can explode it)."""
    from engine.transient.model import POINTS_PER_WAVELENGTH

    # The tool run is checked from the requested length, so a refinement to resolve the wavelength is named as
    # the cause; the baseline shares the tool run's (already refined) mesh.
    requested = case.numerics.element_length
    limits.check_mesh(case.bit_depth, requested if (with_tool and requested) else element,
                      min(s.component.wave_speed for s in segs),
                      case.oscillator.frequency if with_tool else None, POINTS_PER_WAVELENGTH)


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
    """soft_string's point forces for the mean pump-open force: + down at the shock tool's lower end, − at
    its top (distances from the bit, N); none without the tool or the force."""
    force = case.tool.pump_open_force if (with_tool and case.tool is not None) else 0.0
    if not force:
        return {}
    osc = case.oscillator
    return {"point_forces": ((osc.pulser_distance, force), (osc.distance_from_bit + osc.length, -force))}


@dataclass(frozen=True, eq=False)
class FrictionRecord:
    """Per-node means of a run after its transient (SI): node md (m), tributary bounds (m, N+2), mean
    wall-friction force (N, + up the hole: resisting the slide), fraction of steps the node moved, and the
    other terms of the run's mean force balance, so that exactly

        mean WOB = gravity − hookload + oscillator − Σ friction − Σ drag − momentum rate

    (gravity: Σ of the along-hole loads, N; drag: Σ c ℓ × mean velocity, N; momentum rate: Σ m Δv / T, N;
    oscillator: the pulser force's mean over the averaged steps, N; a pump-open pair sums to zero)."""

    md: np.ndarray
    bounds: np.ndarray
    friction: np.ndarray
    sliding: np.ndarray
    gravity: float
    hookload: float
    oscillator: float
    drag: float
    momentum_rate: float
    tool_md: tuple[float, float] | None = None  # MD of the tool's top and bottom, m

    def balance(self) -> float:
        """The mean WOB the force balance gives, N (equals the run's mean WOB up to round-off)."""
        return (self.gravity - self.hookload + self.oscillator - float(np.sum(self.friction)) - self.drag
                - self.momentum_rate)


def run_model(model: Model, duration: float, transient: float, sample_interval: float, blocks: int,
              progress=None, cancel: threading.Event | None = None, snapshot_times=(),
              with_tool: bool = True, notes=(), diagnostics: bool = False, static_wob: float | None = None,
              tool_md=None) -> Run:
    """Integrate `model` for `duration` s and average after `transient` s. See `simulate`.

    diagnostics: also record each node's mean wall friction and sliding fraction after the transient
    (`Run.friction`); the kernel's extra work is skipped otherwise.
    """
    steps_per_sample = max(1, math.ceil(sample_interval / model.dt))
    dt = sample_interval / steps_per_sample  # a whole number of steps per sample: exact sample times
    if dt != model.dt:
        model = replace(model, dt=dt)
    n_samples = int(round(duration / sample_interval))
    u, v = model.u0.copy(), np.zeros_like(model.u0)
    state = np.array([0.0, 1.0, model.u0[-1], 0.0])
    wob, vbit, vtop = np.empty(n_samples), np.empty(n_samples), np.empty(n_samples)
    args = (model.k, model.dt_over_m, model.stick, model.stick_static, model.damp, model.load, model.mass,
            model.osc_node, model.osc_pair_node, model.osc_amp, model.osc_omega, model.bit_fric,
            model.bit_fric_static, model.bit_damp_c, model.wob_th, model.inv_c_rop, model.fixed_bit,
            model.contact_a, model.contact_b, model.contact_c, model.fric_coef, model.update_contact, dt)
    chunk = max(1, int(CHUNK_SECONDS / sample_interval))
    stops = sorted({min(n_samples, int(round(t / sample_interval))) for t in snapshot_times})
    times = (np.arange(n_samples) + 1) * sample_interval
    keep = times > transient
    first = int(np.argmax(keep)) if keep.any() else n_samples  # first averaged sample
    acc_fric = np.zeros(model.n_nodes if diagnostics else 0)
    acc_slide = np.zeros_like(acc_fric)
    stops_all = sorted(set(stops) | ({first} if diagnostics else set()))
    u_first = v_first = t_first = None
    snapshots = {}
    start, t0 = 0, time.perf_counter()
    while start < n_samples:
        if cancel is not None and cancel.is_set():
            raise Cancelled()
        if diagnostics and start == first:
            u_first, v_first, t_first = u.copy(), v.copy(), float(state[dynamics.STATE_TIME])
        count = min(chunk, n_samples - start)
        nxt = [s for s in stops_all if s > start]
        if nxt:
            count = min(count, nxt[0] - start)
        dynamics.advance(u, v, *args, count, steps_per_sample, state, wob, vbit, vtop, start,
                         diagnostics and start >= first, acc_fric, acc_slide)
        start += count
        if start in stops:
            snapshots[start * sample_interval] = {"md": model.md.copy(), "velocity": v.copy(),
                                                  "tension": model.k * np.diff(u)}
        if progress is not None:
            progress(start / n_samples)
    if not (np.all(np.isfinite(wob)) and np.all(np.isfinite(u))):
        raise FloatingPointError("the simulation produced non-finite values (unstable time step?)")
    mean, err = block_mean(wob[keep], blocks)
    friction = None
    if diagnostics and u_first is not None:
        friction = _friction_record(model, acc_fric, acc_slide, u - u_first, v - v_first, t_first,
                                    (n_samples - first) * steps_per_sample, tool_md)
    return Run(time=times, wob=wob, bit_velocity=vbit, top_velocity=vtop, mean_wob=mean, mean_wob_err=err,
               rop=float(np.mean(vbit[keep])), hookload=model.hookload, with_tool=with_tool,
               n_nodes=model.n_nodes, dt=dt, wall_time=time.perf_counter() - t0,
               notes=tuple(notes) + model.notes, snapshots=snapshots, duration=n_samples * sample_interval,
               transient=transient, element_length=model.element_length,
               static_wob=model.wob if static_wob is None else static_wob, friction=friction)


def _friction_record(model: Model, acc_fric, acc_slide, du, dv, t_first, steps, tool_md) -> FrictionRecord:
    """Turn the kernel's per-node sums over `steps` averaged steps into means (see FrictionRecord)."""
    span = steps * model.dt
    # The pulser's mean force over exactly the averaged steps (its force at each step's start time).
    t = t_first + model.dt * np.arange(steps)
    osc = model.osc_amp * float(np.mean(np.sin(model.osc_omega * t))) if model.osc_node >= 0 else 0.0
    if model.osc_pair_node >= 0:
        osc = 0.0  # the pump-open model's pair sums to zero
    bounds = np.concatenate([[model.md[0]], 0.5 * (model.md[1:] + model.md[:-1]), [model.md[-1]]])
    return FrictionRecord(
        md=model.md.copy(), bounds=bounds, friction=acc_fric * model.mass / model.dt / steps,
        sliding=acc_slide / steps, gravity=float(np.sum(model.load) + model.hookload), hookload=model.hookload,
        oscillator=osc, drag=float(np.sum(model.damp_c * du)) / span,
        momentum_rate=float(np.sum(model.mass * dv)) / span, tool_md=tool_md)


def _fraction(progress, expected: float):
    """A runner progress(seconds) callback that reports progress(fraction of `expected` simulated s)."""
    if progress is None:
        return None
    done = [0.0]

    def report(seconds):
        done[0] += seconds
        progress(min(0.99, done[0] / expected))
    return report


def expected_duration(case: Case) -> float:
    """Simulated seconds a run of `case` is expected to take (s): the fixed duration, or for an
    accuracy-controlled run TYPICAL_DURATION within [min_duration, max_duration] (progress estimates only)."""
    n = case.numerics
    return n.duration if n.fixed else min(n.max_duration, max(n.min_duration, TYPICAL_DURATION))


def simulate(case: Case, with_tool: bool = True, progress=None, cancel=None, snapshot_times=(),
             companion: bool = False, hookload: float | None = None, diagnostics: bool = False) -> Run:
    """Transient slide-drilling run on `case`, with the oscillator (or its baseline without it).

    The run's length is fixed (numerics.duration) or accuracy-controlled (engine.transient.runner). progress(fraction)
    is called every CHUNK_SECONDS of simulated time; setting `cancel` stops the run (raises Cancelled). The
    hookload is held at the static slack-off value for the target WOB, or at `hookload` (N) if given.
    `companion`: also run a twice coarser mesh beside it (Run.mean_wob_coarse, for the numerical-error
    estimate). Node-field snapshots take the single-run kernel (`run_model`) with a fixed length:
    numerics.duration, or long enough for the last snapshot and min_duration. `diagnostics` (the per-node
    friction means, `Run.friction`) also take the single-run kernel (it has the accumulators): with a fixed
    duration in `run_model`, else accuracy-controlled in the runner like any run.
    """
    if with_tool:
        case.require_oscillator("a run with the tool")
    n = case.numerics
    if snapshot_times or (diagnostics and n.fixed):
        model = build_model(case, with_tool, hookload=hookload)
        if n.fixed:
            duration = n.duration
        else:
            duration = max(n.min_duration, max(snapshot_times) + n.sample_interval)
        transient = n.transient if n.transient is not None else (FIXED_TRANSIENT if n.fixed else duration / 2)
        return run_model(model, duration, transient, n.sample_interval, n.blocks, progress, cancel, snapshot_times,
                         with_tool=with_tool, notes=case.notes, diagnostics=diagnostics,
                         tool_md=tool_md(case) if with_tool else None)
    request = runner.RunRequest(case.document, with_tool, companion=companion, hookload=hookload,
                                diagnostics=diagnostics)
    (run,) = runner.run_batch([request], progress=_fraction(progress, expected_duration(case)), cancel=cancel)
    return replace(run, notes=tuple(dict.fromkeys(case.notes + run.notes)))


def tool_md(case: Case) -> tuple[float, float]:
    """MD of the tool's top and bottom (m)."""
    o = case.oscillator
    return (case.bit_depth - o.distance_from_bit - o.length, case.bit_depth - o.distance_from_bit)


def tool_hookload(case: Case, baseline: Run | None = None) -> float | None:
    """The hookload a tool run holds under the case's DETF basis: None ('static_wob': its own, for the
    target WOB) or the baseline's ('hookload') — from its run if given, else from its static state (the
    hookload a run holds is the static one, so it is known before the baseline runs)."""
    if case.detf_basis != "hookload":
        return None
    return baseline.hookload if baseline is not None else build_model(case, False).hookload


def check_runs(runs, cancel=None) -> None:
    """Refuse a set of runs before any of them starts if one is above `engine.limits` (mesh nodes, node-steps,
    samples, memory), with the message naming the limit and the input. `runs`: (case, with_tool, hookload in N
    or None) for each run, as the runner will make it.

    Each distinct run's model is built now, as the runner builds it, which checks it the same way
    (`_model_at`: `limits.check_mesh`, `limits.check_run`): about 10 ms a run on the study case, against seconds
    to minutes for the run itself. Without it a run was checked only when it was planned, so a tool run above
    the limits was refused after its baseline had run (22 s of CPU on a probe's case), and one batch of a sweep
    was refused while the others went on computing. A coarse companion (half the nodes, at least the time
    step) costs less than its run in every limit and is not checked apart. Setting `cancel` (a
    threading.Event) raises Cancelled between runs."""
    seen = set()
    for case, with_tool, hookload in runs:
        if cancel is not None and cancel.is_set():
            raise Cancelled()
        key = (id(case), bool(with_tool), hookload)  # the same case object twice: one check (`runs` holds them)
        if key not in seen:
            seen.add(key)
            build_model(case, with_tool, hookload=hookload)


def check_detf(case: Case, baseline: Run | None = None) -> None:
    """`check_runs` for a DETF of `case`: its tool run (holding the hookload the case's DETF basis gives it)
    and, unless `baseline` is given, its baseline; call before the first of them starts."""
    runs = [] if baseline is not None else [(case, False, None)]
    check_runs(runs + [(case, True, tool_hookload(case, baseline))])


def baseline_key(case: Case) -> str:
    """Cases with equal keys have the same baseline: everything but the oscillator section, and the mesh (its
    element length follows the tool's frequency; a baseline must share its tool run's mesh)."""
    doc = case.without("oscillator")
    doc.pop("study", None)  # how results are formed (e.g. detf_basis), not what the baseline runs
    doc["numerics"] = dict(doc["numerics"], element_length=element_length(case)[0])
    return canonical_json(doc)


def detf(case: Case, baseline: Run | None = None, progress=None, cancel=None, diagnostics: bool = False) -> Detf:
    """DETF of the case: a tool run and (unless given) its baseline run, on the case's `study.detf_basis`.

    diagnostics: record friction means in both runs (for `friction_release`; single-run kernel, see
    `simulate`); a given baseline must have them.
    """
    case.require_oscillator("DETF")
    runs = 1 if baseline is not None else 2  # progress spans the runs actually made
    if diagnostics and case.numerics.fixed:
        check_detf(case, baseline)  # the runs go one after the other: check both before the first

        def part(i):
            return None if progress is None else (lambda f: progress((i + f) / runs))

        if baseline is None:
            baseline = simulate(case, with_tool=False, progress=part(0), cancel=cancel, diagnostics=True)
        tool = simulate(case, with_tool=True, progress=part(runs - 1), cancel=cancel,
                        hookload=tool_hookload(case, baseline), diagnostics=True)
        return Detf(tool=tool, baseline=baseline)
    # Tool run and baseline step together in one batch, each with its coarser companion (numerical error).
    requests = [runner.RunRequest(case.document, True, companion=True, hookload=tool_hookload(case, baseline),
                                  diagnostics=diagnostics)]
    if baseline is None:
        requests.append(runner.RunRequest(case.document, False, companion=True, diagnostics=diagnostics))
    out = runner.run_batch(requests, progress=_fraction(progress, runs * expected_duration(case)), cancel=cancel)
    notes = tuple(case.notes)
    tool = replace(out[0], notes=tuple(dict.fromkeys(notes + out[0].notes)))
    if baseline is None:
        baseline = replace(out[1], notes=tuple(dict.fromkeys(notes + out[1].notes)))
    return Detf(tool=tool, baseline=baseline)


@dataclass(frozen=True, eq=False)
class Sweep:
    """A one-parameter sweep (and optional series). `table` has one row per (series value, value)."""

    key: str
    values: tuple
    series_key: str | None
    table: pd.DataFrame
    overlay: dict | None = None  # quarter-wave lines, for placement sweeps
    recommendation: dict | None = None
    notes: tuple[str, ...] = ()
    runs: int = 0  # runs made (tool runs + baselines not taken from the cache)
    simulated_time: float = 0.0  # simulated seconds of those runs, s
    element_length: float = math.nan  # m, the sweep's mesh (one for all its runs)


class LocalThreads:
    """The local executor fallback (Seam A): batches in threads of this process (the kernels release the GIL).

    map_batches(fn, batches, on_done=None, cancel=None) -> list applies `fn` to each batch, returns the results
    in batch order, calls on_done(index, result) as each batch finishes, and raises Cancelled when the
    threading.Event `cancel` is set (a batch already running stops at its next check only if `fn` watches the
    event too). `in_process = True`: `fn` may carry callbacks and events (nothing is pickled).
    """

    in_process = True

    def __init__(self, workers: int | None = None):
        self.workers = max(1, int(workers or os.cpu_count() or 1))

    def map_batches(self, fn, batches, on_done=None, cancel=None) -> list:
        batches = list(batches)
        results = [None] * len(batches)
        pool = ThreadPoolExecutor(max_workers=min(self.workers, max(1, len(batches))))
        try:
            index = {pool.submit(fn, b): i for i, b in enumerate(batches)}
            pending = set(index)
            while pending:
                if cancel is not None and cancel.is_set():
                    raise Cancelled()
                done, pending = wait(pending, timeout=0.1, return_when=FIRST_COMPLETED)
                for f in done:
                    i = index[f]
                    results[i] = f.result()
                    if on_done is not None:
                        on_done(i, results[i])
                    if cancel is not None and cancel.is_set():
                        raise Cancelled()  # even if the rest came in together: a cancel is a cancel
        finally:
            # A batch already running finishes in its thread (a thread cannot be stopped); the rest is dropped.
            pool.shutdown(wait=False, cancel_futures=True)
        return results


BATCHES_PER_WORKER = 4  # see detf_runs


def split_batches(groups: list[list], parts: int, cost=None) -> list[list]:
    """`groups` (lists of requests that belong together: a baseline followed by its tool runs) in `parts`
    contiguous batches of about equal cost (`cost(request)`, default 1 each). Contiguous, so a baseline steps
    with (some of) its tool runs; split, so one baseline's sweep still uses every worker (whole groups kept one
    sweep on one core); by cost, because runs on a finer mesh cost more (a frequency sweep's mesh is the one
    its highest frequency needs: ≈ 3x a placement run's per simulated second on the study case)."""
    items = [r for g in groups for r in g]
    if not items:
        return []
    parts = max(1, min(parts, len(items)))
    weights = np.array([1.0 if cost is None else float(cost(r)) for r in items])
    # Cut where the running cost crosses each k/parts of the total (at the item whose middle crosses it).
    mid = np.cumsum(weights) - 0.5 * weights
    edges = [0] + [int(np.searchsorted(mid, k * weights.sum() / parts)) for k in range(1, parts)] + [len(items)]
    return [items[a:b] for a, b in zip(edges[:-1], edges[1:]) if b > a]


def run_cost(case: Case, with_companion: bool = False) -> float:
    """A run's expected cost, relative (for balancing batches): simulated seconds × nodes × steps per second,
    both ∝ 1 / element length (the time step follows the element length); a coarse companion (half the nodes,
    twice the time step) adds a quarter."""
    h = element_length(case)[0]
    return expected_duration(case) / h ** 2 * (1.25 if with_companion else 1.0)


class Batch(list):
    """What `detf_runs` returns: the list of DETFs per case (in order), with `runs` (tool runs + baselines not
    taken from the cache) and `simulated_time` (s, their simulated seconds)."""

    def __init__(self, detfs, runs: int, simulated_time: float):
        super().__init__(detfs)
        self.runs, self.simulated_time = runs, simulated_time


def detf_runs(cases: list[Case], executor=None, progress=None, cancel=None, baselines: dict | None = None,
              on_detf=None, workers: int | None = None, error_estimate: bool = False) -> list:
    """DETF of each case, every run through ONE `executor.map_batches(runner.run_batch, batches, ...)` call: the
    one runner behind sweeps, design maps and uncertainty studies.

    Each batch steps its runs together in the batched kernel, a baseline with (some of) its tool runs.
    executor None: local threads (`LocalThreads`), `workers` of them (default: every core); or an
    `engine.parallel.executors` executor (threads, or a dask cluster). `baselines` is a cache dict, baseline_key -> Run,
    read and filled (baselines run with their coarse companion, for the numerical error). progress(done, total,
    message) reports simulated seconds (done so far, and the expected total); on_detf(index, Detf) is called as
    soon as a case's tool run and its baseline are both done. error_estimate: tool runs get coarse companions
    too. Setting the threading.Event `cancel` raises Cancelled.
    """
    baselines = {} if baselines is None else baselines
    keys = [baseline_key(c) for c in cases]
    have = {bk: baselines.get(bk) for bk in dict.fromkeys(keys)}  # held here: a bounded store may drop them
    needed = {}
    for bk, c in zip(keys, cases):
        if have[bk] is None and bk not in needed:
            needed[bk] = c
    # Requests in groups: each needed baseline with the tool runs that use it (they step together).
    groups = {bk: [runner.RunRequest(c.document, False, ("baseline", bk), companion=True)]
              for bk, c in needed.items()}
    loose = []
    for i, (bk, c) in enumerate(zip(keys, cases)):
        r = runner.RunRequest(c.document, True, ("tool", i), companion=error_estimate,
                              hookload=tool_hookload(c, have[bk]))
        groups[bk].append(r) if bk in groups else loose.append([r])
    # Every run is checked against the limits here, before any batch starts: the batches run apart (threads,
    # a cluster), and one refused inside a batch would leave the others computing.
    check_runs([(needed[r.tag[1]] if r.tag[0] == "baseline" else cases[r.tag[1]], r.with_tool, r.hookload)
                for g in list(groups.values()) + loose for r in g], cancel)
    if executor is None:
        executor = LocalThreads(workers)
    # In this process the runner can take callbacks (per-run results, seconds as simulated, cancel inside a
    # batch); an executor elsewhere (dask) gets the plain function and reports per batch.
    in_process = bool(getattr(executor, "in_process", False))
    n_workers = getattr(executor, "workers", None) or os.cpu_count() or 1
    costs = {("baseline", bk): run_cost(c, True) for bk, c in needed.items()}
    costs.update({("tool", i): run_cost(c, error_estimate) for i, c in enumerate(cases)})
    # More batches than workers, costliest first (longest-processing-time order), pulled by the workers as
    # they free up: runs' lengths are known only as they run (16-46 s on the study sweep), and fixed halves
    # left one core idle for the last ~0.5 s of a dashboard Run (1.7-2.4 s; with 4 per worker 1.62-1.67 s).
    def cost(r):
        return costs[r.tag]

    batches = sorted(split_batches(list(groups.values()) + loose, n_workers * BATCHES_PER_WORKER, cost),
                     key=lambda b: -sum(cost(r) for r in b))
    expected = {r.tag: expected_duration(cases[r.tag[1]] if r.tag[0] == "tool" else needed[r.tag[1]])
                for b in batches for r in b}
    total_runs = len(expected)
    lock = threading.Lock()
    tool_runs = [None] * len(cases)
    found = [None] * len(cases)
    track = {"seconds": 0.0, "finished": {}}

    def report(message):
        if progress is None:
            return
        fin = track["finished"]
        total = sum(fin.get(t, e) for t, e in expected.items())
        done = track["seconds"] if len(fin) < total_runs else total
        progress(min(done, total), total, message)

    def advanced(seconds):
        with lock:
            track["seconds"] += seconds
            report(f"run {len(track['finished'])}/{total_runs} done")

    def emit_ready():
        for i, bk in enumerate(keys):
            if found[i] is None and tool_runs[i] is not None and have[bk] is not None:
                found[i] = Detf(tool=tool_runs[i], baseline=have[bk])
                if on_detf is not None:
                    on_detf(i, found[i])

    def finished(request, run):
        with lock:
            kind, ref = request.tag
            # The runner re-parsed the normalised document, which knows nothing of the survey file it came
            # from: the case's own notes go back on the run.
            c = needed[ref] if kind == "baseline" else cases[ref]
            run = replace(run, notes=tuple(dict.fromkeys(tuple(c.notes) + run.notes)))
            if kind == "baseline":
                baselines[ref] = have[ref] = run
            else:
                tool_runs[ref] = run
            track["finished"][request.tag] = run.duration
            if not in_process:  # in process, the seconds came in as they were simulated
                track["seconds"] += run.duration
            emit_ready()
            report(f"run {len(track['finished'])}/{total_runs} ({'baseline' if kind == 'baseline' else ref + 1})")

    if in_process:
        def fn(batch):
            return runner.run_batch(batch, progress=advanced, cancel=cancel,
                                    on_run=lambda i, run: finished(batch[i], run))
        on_done = None
    else:
        fn = runner.run_batch

        def on_done(index, result):
            for request, run in zip(batches[index], result):
                finished(request, run)
    if batches:
        executor.map_batches(fn, batches, on_done=on_done, cancel=cancel)
    with lock:
        emit_ready()
    return Batch(detfs=found, runs=total_runs, simulated_time=sum(track["finished"].values()))


def sweep(case: Case, key: str, values, series: tuple[str, list] | None = None, executor=None, progress=None,
          cancel=None, baselines: dict | None = None, on_result=None, workers: int | None = None,
          error_estimate: bool = False) -> Sweep:
    """DETF for each value of `key` (values SI or with units), for each value of an optional series key.

    The runs go through `detf_runs` (one `executor.map_batches` call; executor None: local threads, `workers`
    of them, default every core). `baselines` is a cache dict, baseline_key -> Run, shared across calls if
    given. progress(done, total, message) reports simulated seconds (done so far, and the expected total);
    on_result(row) receives each finished table row (a dict, as in `Sweep.table`) as soon as its tool run
    and its baseline are done. error_estimate: tool runs get coarse companions too (detf_num_err_N).
    """
    (result,) = sweeps(case, [(key, values, series)], executor, progress, cancel, baselines,
                       None if on_result is None else (lambda _, row: on_result(row)), workers, error_estimate)
    return result


def sweeps(case: Case, specs, executor=None, progress=None, cancel=None, baselines: dict | None = None,
           on_result=None, workers: int | None = None, error_estimate: bool = False) -> list:
    """Several sweeps of `case` in ONE `detf_runs` call (one pool of workers for all their runs, so a short
    sweep does not leave cores idle while a long one finishes): `specs` is a list of (key, values, series),
    as the arguments of `sweep`; returns one `Sweep` per spec. on_result(spec index, row) as rows finish."""
    specs = [(key, list(values), series) for key, values, series in specs]
    parts = [_sweep_cases(case, key, values, series) for key, values, series in specs]
    cached = set() if baselines is None else set(baselines)
    offsets = np.cumsum([0] + [len(cases) for cases, _ in parts])
    flat = [c for cases, _ in parts for _, _, c in cases]

    def row_ready(i, d):
        if on_result is not None:
            s = int(np.searchsorted(offsets, i, side="right") - 1)
            key, _, series = specs[s]
            on_result(s, _row(key, series, flat[i], d))

    done = detf_runs(flat, executor, progress, cancel, baselines, row_ready, workers, error_estimate)
    out = []
    for s, ((key, values, series), (cases, h)) in enumerate(zip(specs, parts)):
        mine = list(done[offsets[s]:offsets[s + 1]])
        fresh = {baseline_key(c): d.baseline.duration for (_, _, c), d in zip(cases, mine)
                 if baseline_key(c) not in cached}
        out.append(_sweep_result(case, key, values, series, cases, mine, h, runs=len(mine) + len(fresh),
                                 simulated_time=sum(d.tool.duration for d in mine) + sum(fresh.values())))
    return out


def _sweep_cases(case: Case, key: str, values: list, series) -> tuple[list, float]:
    """The (series value, value, case) of each point of a sweep, on one mesh, and that element length (m)."""
    case.require_oscillator("a DETF sweep")
    series_values = [None] if series is None else list(series[1])
    limits.check_study(len(values) * len(series_values),
                       int(round(case.numerics.longest / case.numerics.sample_interval)))
    cases = []
    for sv in series_values:
        base = case if sv is None else case.with_value(series[0], sv)
        for v in values:
            cases.append((sv, v, base.with_value(key, v)))
    h = min(element_length(c)[0] for _, _, c in cases)
    if case.numerics.element_length is None:
        # One mesh for the whole sweep, the finest any value needs (a frequency sweep would otherwise change
        # the mesh with the frequency): the curve shows the parameter's effect, not mesh jitter, and a
        # parameter that leaves the baseline alone shares one baseline.
        cases = [(sv, v, c.with_value("numerics.element_length", h)) for sv, v, c in cases]
    if key == "oscillator.distance_from_bit" and max(_value_si(c, key) for _, _, c in cases) < MIN_DISTANCE_FROM_BIT:
        # The recommendation needs one; say so before the runs, not after.
        raise InputError(f"placement sweep: no value is at least {MIN_DISTANCE_FROM_BIT:g} m from the bit")
    return cases, h


def _sweep_result(case: Case, key: str, values: list, series, cases: list, done: list, h: float, runs: int,
                  simulated_time: float) -> Sweep:
    """The `Sweep` of a sweep's points (`_sweep_cases`) and their DETFs."""
    table = pd.DataFrame([_row(key, series, c, d) for (_, _, c), d in zip(cases, done)])
    overlay = recommendation = None
    notes = tuple(dict.fromkeys(tuple(case.notes) + tuple(n for d in done for n in d.tool.notes)))
    if key == "oscillator.distance_from_bit":
        overlay = quarter_wave_lines(case, float(table["value"].max()))
        first = table if series is None else table[table["series"] == table["series"].iloc[0]]
        recommendation = recommend_placement(first["value"].to_numpy(), first["detf_N"].to_numpy(),
                                             first["detf_err_N"].to_numpy(), overlay["wavelength_m"])
    return Sweep(key=key, values=tuple(values), series_key=None if series is None else series[0], table=table,
                 overlay=overlay, recommendation=recommendation, notes=notes, runs=runs,
                 simulated_time=simulated_time, element_length=h)


def _row(key, series, c: Case, d: Detf) -> dict:
    """One sweep table row (SI): the swept value(s), DETF with its sampling and numerical errors, the means."""
    row = {"value": _value_si(c, key)}
    if series is not None:
        row["series"] = _value_si(c, series[0])
    r = d.tool
    row.update({"detf_N": d.value, "detf_err_N": d.error, "detf_num_err_N": d.numerical_error,
                "wob_tool_N": r.mean_wob, "wob_baseline_N": d.baseline.mean_wob, "rop_tool_m_s": r.rop,
                "rop_baseline_m_s": d.baseline.rop, "duration_tool_s": r.duration,
                "duration_baseline_s": d.baseline.duration, "converged": bool(r.converged and d.baseline.converged)})
    return row


def _value_si(case: Case, key: str) -> float:
    node = case.document
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return float(node)


def quarter_wave_lines(case: Case, max_distance: float) -> dict:
    """Distances from the bit (m) where DETF peaks (odd ¼λ) and dips (multiples of ½λ) are expected.

    Each line is where the wave's travel time from the bit is an odd number of quarter periods (peaks) or a
    whole number of half periods (dips), with each component's speed sqrt(EA / linear mass) — the speed of the
    model's own bar (tool joints add mass, not EA). `wave_speed_m_s` and `wavelength_m` summarise it over
    [0, max_distance] (travel-time weighted).
    """
    segs = lay_out(case.string, case.bit_depth)
    f = case.oscillator.frequency
    edges = np.array([0.0] + [s.top for s in segs])
    times = np.concatenate([[0.0], np.cumsum([s.length / s.component.wave_speed for s in segs])])
    t_max = float(np.interp(max_distance, edges, times))

    def at_time(t):
        return float(np.interp(t, times, edges))

    peaks = [at_time((2 * n - 1) / (4 * f)) for n in range(1, 400) if (2 * n - 1) / (4 * f) <= t_max]
    dips = [at_time(n / (2 * f)) for n in range(1, 400) if n / (2 * f) <= t_max]
    c = travel_time_wave_speed(segs, 0.0, max_distance)
    return {"wave_speed_m_s": c, "wavelength_m": c / f, "frequency_hz": f, "peaks_m": peaks, "dips_m": dips}


def recommend_placement(distance, detf_n, err_n, wavelength, min_distance=MIN_DISTANCE_FROM_BIT,
                        tolerance=0.01) -> dict:
    """Pick the placement on the plateau of DETF vs distance, at least `min_distance` (m) from the bit.

    A sharp local maximum near the bit is fragile: real BHA parts (MWD, motor rubber) shift it. So each
    candidate is scored by the *worst* DETF within ±λ/8 of it (at least its two neighbours): a high score means
    a neighbourhood that stays high, i.e. a plateau. Among the candidates scoring within `tolerance` (relative)
    or two standard errors of the best, the one nearest the bit is named: the start of the plateau, since
    moving the tool further up buys nothing.
    """
    distance, detf_n, err_n = map(np.asarray, (distance, detf_n, err_n))
    order = np.argsort(distance)
    distance, detf_n, err_n = distance[order], detf_n[order], err_n[order]
    ok = distance >= min_distance
    if not ok.any():
        raise InputError(f"placement sweep: no value is at least {min_distance:g} m from the bit")
    step = np.min(np.diff(distance)) if len(distance) > 1 else 0.0
    half = max(wavelength / 8.0, step * 1.01)
    # The window looks at every swept point, also those closer than the limit: a peak at 75 m is judged by
    # the drop towards the bit too. The sweep's end points are candidates only if nothing else is (their
    # window is one-sided).
    score = np.array([detf_n[np.abs(distance - d) <= half].min() for d in distance])
    inner = ok.copy()
    if len(distance) > 2:
        inner[[0, -1]] = False
    if not inner.any():
        inner = ok
    score = np.where(inner, score, -np.inf)
    top = int(np.argmax(score))
    slack = max(tolerance * abs(score[top]), 2.0 * float(np.max(err_n[ok])))
    best = int(np.flatnonzero(ok & (score >= score[top] - slack))[0])
    peak = int(np.argmax(np.where(ok, detf_n, -np.inf)))
    d = float(distance[best])
    reason = (f"{d:.0f} m from the bit: DETF {detf_n[best] / 1e3:.2f} ± {err_n[best] / 1e3:.2f} kN, and no less than "
              f"{score[best] / 1e3:.2f} kN within ±{half:.0f} m, so small shifts of the peaks by BHA parts cost "
              f"little; placing the tool further up gains at most {(score[top] - score[best]) / 1e3:.2f} kN.")
    peak_floor = float(detf_n[np.abs(distance - distance[peak]) <= half].min())
    if peak != best:
        reason += (f" The highest single value, {detf_n[peak] / 1e3:.2f} kN at {distance[peak]:.0f} m, falls to "
                   f"{peak_floor / 1e3:.2f} kN within ±{half:.0f} m.")
    reason += f" Placements closer than {min_distance:g} m to the bit are excluded (MWD interference)."
    # The same facts as numbers (SI), for callers that word them in other units.
    return {"distance_m": d, "detf_N": float(detf_n[best]), "detf_err_N": float(err_n[best]),
            "plateau_min_N": float(score[best]), "window_m": float(half),
            "gain_further_up_N": float(score[top] - score[best]), "peak_distance_m": float(distance[peak]),
            "peak_detf_N": float(detf_n[peak]), "peak_window_min_N": peak_floor,
            "min_distance_m": float(min_distance), "reason": reason}


@dataclass(frozen=True, eq=False)
class FrictionRelease:
    """Where the gain comes from: along the string, the mean wall friction without the tool minus with it.

    md (m): bin centres; edges (m, len + 1); released (N/m, + = friction the tool frees); sliding_tool and
    sliding_baseline: the fraction of time each bin's nodes slide (tributary-weighted); tool_md (top, bottom)
    and bit_md (m). The budget (N) closes the run's force balances exactly:

        DETF = released_total + weight_change − hookload_change + oscillator − drag_change − momentum_change

    released_total = ∫ released ds; weight_change: the tool string's along-hole weight minus the baseline's
    (the tool is heavier than the pipe it replaces); hookload_change: tool run's hookload minus the
    baseline's (zero on the 'hookload' DETF basis); the rest are small (the pulser's mean force over the
    averaging window, the mud drag's and the momentum's change).
    """

    md: np.ndarray
    edges: np.ndarray
    released: np.ndarray
    sliding_tool: np.ndarray
    sliding_baseline: np.ndarray
    tool_md: tuple[float, float] | None
    bit_md: float
    budget: dict

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame({"md_m": self.md, "friction_released_N_per_m": self.released,
                             "sliding_fraction_with_tool": self.sliding_tool,
                             "sliding_fraction_without_tool": self.sliding_baseline})


def friction_release(d: Detf, bin_length: float = 10.0) -> FrictionRelease:
    """The friction the tool frees along the string (a `Detf` whose runs recorded diagnostics).

    Each run's mean friction is integrated cumulatively over its nodes' tributary lengths, both cumulative
    curves are read on common bins of `bin_length` (m) and differenced: the two runs' meshes differ (the tool
    adds nodes), and differencing cumulative sums keeps the integral exact.
    """
    ft, fb = d.tool.friction, d.baseline.friction
    if ft is None or fb is None:
        raise InputError("friction_release: run the DETF with diagnostics=True")
    top, bit = float(ft.bounds[0]), float(ft.bounds[-1])
    edges = np.linspace(top, bit, max(2, int(math.ceil((bit - top) / bin_length))) + 1)

    def binned(rec, values):
        cum = np.concatenate([[0.0], np.cumsum(values)])
        return np.diff(np.interp(edges, rec.bounds, cum))

    length = np.diff(edges)
    released = (binned(fb, fb.friction) - binned(ft, ft.friction)) / length
    slide_t = binned(ft, ft.sliding * np.diff(ft.bounds)) / length
    slide_b = binned(fb, fb.sliding * np.diff(fb.bounds)) / length
    total = float(np.sum(released * length))
    budget = {"detf_N": d.value, "detf_err_N": d.error, "released_total_N": total,
              "weight_change_N": ft.gravity - fb.gravity, "hookload_change_N": ft.hookload - fb.hookload,
              "oscillator_N": ft.oscillator - fb.oscillator, "drag_change_N": ft.drag - fb.drag,
              "momentum_change_N": ft.momentum_rate - fb.momentum_rate}
    budget["static_penalty_N"] = budget["hookload_change_N"] - budget["weight_change_N"]
    budget["balance_N"] = (total - budget["static_penalty_N"] + budget["oscillator_N"] - budget["drag_change_N"]
                           - budget["momentum_change_N"])
    return FrictionRelease(md=0.5 * (edges[1:] + edges[:-1]), edges=edges, released=released, sliding_tool=slide_t,
                           sliding_baseline=slide_b, tool_md=ft.tool_md, bit_md=bit, budget=budget)


def placement_words(case: Case, system: str = "si") -> dict:
    """The tool's placement as a driller says it (SI numbers and a sentence in `system` units, "si" or
    "field").

    distance_from_bit_m (bit to the tool's lower end), md_m / md_top_m (MD of the tool's lower end and top),
    inclination_deg at the tool's lower end, and the connection nearest to it counted from the bit for the
    string as built: joints_below (joints and single parts below that connection) and offset_m (tool's lower
    end minus that connection, m; the tool replaces pipe, so it rarely sits exactly on one), plus `text`.
    """
    q = wording.q
    osc = case.oscillator
    d = osc.distance_from_bit
    md = case.bit_depth - d
    _, tan, _ = trajectory_of(case).at(np.array([md]))
    inc = float(np.degrees(np.arccos(np.clip(tan[0, 2], -1.0, 1.0))))
    # Connections from the bit up: one per joint (components given as joints × joint length), one at the top
    # of a part given by its length; a 'to surface' part has no joint length in the case, so none inside it.
    conns, labels, z = [0.0], [[]], 0.0
    counts = []
    for rec, comp in zip(case.document["string"], case.string):
        n, step = (int(rec["joints"]), float(rec["joint_length"])) if "joints" in rec else (1, comp.length)
        if comp.to_surface:
            break
        for j in range(n):
            z += step
            conns.append(z)
            labels.append(counts + [(comp.name, j + 1)])
        counts = counts + [(comp.name, n)]
    i = int(np.argmin(np.abs(np.array(conns) - d)))
    below = labels[i]
    joints = sum(c for _, c in below)
    parts = " + ".join(f"{c} × {name}" for name, c in below) or "nothing"
    off = d - conns[i]
    text = (f"{q(d, 'length', system, 0)} above the bit (MD {q(md, 'length', system, 0)}, inclination {inc:.1f}°), "
            f"{'at' if abs(off) < 0.5 else 'nearest'} the connection above joint {joints} from the bit ({parts})"
            + ("" if abs(off) < 0.5 else f", {'+' if off > 0 else '-'}{q(abs(off), 'length', system, 1)} from it"))
    return {"distance_from_bit_m": d, "md_m": md, "md_top_m": md - osc.length, "inclination_deg": inc,
            "joints_below": joints, "offset_m": d - conns[i], "text": text}
