"""What one transient run gives back: its series and means (`Run`), the per-node friction means of a run with
diagnostics (`FrictionRecord`, made by `friction_record`), and `Cancelled`, raised when a run is cancelled.

These sit below the study: the runner makes them, the study combines them (a DETF is two runs).
"""
from __future__ import annotations

import math
from dataclasses import replace, dataclass, field

import numpy as np
import pandas as pd

from engine.transient.model import Model


class Cancelled(Exception):
    """Raised inside a run when its cancel event is set; partial results are discarded."""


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
    friction: FrictionRecord | None = None  # per-node means after the transient (run with diagnostics)
    blocks: tuple[float, ...] = ()  # a settled tool run: the means of the blocks it averaged (N)

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame({"time_s": self.time, "wob_N": self.wob, "hookload_N": self.hookload,
                             "bit_velocity_m_s": self.bit_velocity, "surface_velocity_m_s": self.top_velocity})

    def without_series(self) -> "Run":
        """This run with its time series and snapshots dropped (its means, errors and notes kept): what a study
        of a thousand runs keeps of each, ~0.8 MB less per run of 24 000 samples."""
        empty = np.empty(0)
        return replace(self, time=empty, wob=empty, bit_velocity=empty, top_velocity=empty, snapshots={})


def friction_record(model: Model, acc_fric, acc_slide, du, dv, t_first, steps, tool_md) -> FrictionRecord:
    """The kernel's per-node sums over `steps` averaged steps turned into means (see FrictionRecord).

    acc_fric, acc_slide: the kernel's friction-impulse / mass (m/s) and moving-step sums over those steps;
    du, dv: the change of the node displacements (m) and velocities (m/s) over them; t_first: the time of the
    first averaged step (s); tool_md: MD of the tool's top and bottom (m), None without the tool."""
    span = steps * model.dt
    # The pulsers' mean force over exactly the averaged steps (each force at each step's start time); a
    # pump-open tool's pair sums to zero.
    t = t_first + model.dt * np.arange(steps)
    osc = 0.0
    for node, pair, amp, omega, phase in zip(model.tool_nodes, model.tool_pair_nodes, model.tool_amps,
                                             model.tool_omegas, model.tool_phases):
        if node >= 0 and pair < 0:
            osc += amp * float(np.mean(np.sin(omega * t + phase)))
    bounds = np.concatenate([[model.md[0]], 0.5 * (model.md[1:] + model.md[:-1]), [model.md[-1]]])
    return FrictionRecord(
        md=model.md.copy(), bounds=bounds, friction=acc_fric * model.mass / model.dt / steps,
        sliding=acc_slide / steps, gravity=float(np.sum(model.load) + model.hookload), hookload=model.hookload,
        oscillator=osc, drag=float(np.sum(model.damp_c * du)) / span,
        momentum_rate=float(np.sum(model.mass * dv)) / span, tool_md=tool_md)
