"""Static soft-string torque & drag (no bending stiffness), vector form.

Per unit length, with unit tangent t(s), curvature vector dt/ds, buoyed weight w_b (N/m) and e_down:

    w_c   = | T dt/ds + w_b (e_down − (e_down·t) t) |        contact force per length, N/m
    dT/ds = −w_b cos(inc) + σ μ w_c                          s measured down the hole

σ = +1 sliding in (slack-off: friction acts up the hole), −1 pickup, 0 rotating (friction goes to torque).
Integrated from the bit (T_bit = −WOB) to surface; hookload = T(0). Tension in N, positive in tension.

In a build section tension pulls the pipe to the high side and gravity to the low side; the vector sum
lets them partly cancel. Adding their magnitudes (a common Johancsik implementation) overstates pickup.

Buckling (`engine.td.buckling`, when the hole diameter is given): per point the sinusoidal and helical critical
compressive loads from the local soft-string contact w_c and the buoyed weight. With `helical_contact`, where
the compression F = −T exceeds the helical load the string also presses on the wall with Mitchell's
w_h = r F² / (4 E I), so dT/ds = −w_b cos(inc) + σ μ (w_c + w_h). Both w_c and w_h depend only on the local
T, so integrating the ODE from the bit *is* the self-consistent slack-off solution (no outer iteration):
the contact, the buckled state and the tension agree at every point. The F² term can make the compression
run away within a finite length (a Riccati equation: F ∝ tan): that is lock-up, reported as `locked` with
the MD where the compression passed LOCKUP_COMPRESSION.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from engine.td import buckling
from engine.errors import InputError
from engine.jit import jit
from engine.well.string import Segment
from engine.well.trajectory import Trajectory

G = 9.80665  # m/s²
MODES = {"slackoff": 1.0, "pickup": -1.0, "rotating": 0.0}
E_DOWN = np.array([0.0, 0.0, 1.0])
# Compression (N) taken as lock-up: ~20× the axial yield load of any drill pipe (2–5 MN), reached only when the
# helical-contact feedback runs away (F' ≈ μ r F² / (4 E I) there). From this cap to F = ∞ is 4 E I / (μ r F_cap)
# of string: ≈ 3.7 m for 5" drill pipe in an 8½" hole at μ 0.3 (E I ≈ 1.2 MN·m², r ≈ 0.045 m), so the reported
# lockup_md lies that much deeper than the point where the compression is infinite (not solved exactly here).
LOCKUP_COMPRESSION = 1e8


@dataclass(frozen=True)
class TorqueDrag:
    """Static profile. md (m, from surface, ascending), tension (N), contact (N/m), inc (rad), friction μ w_c
    (N/m); cum_gravity and cum_friction (N): ∫ w_b cos(inc) ds and ∫ μ w_c ds from surface to each md, each
    interval integrated with its own component's weight (Simpson), so a jump in w_b at a component boundary is
    not smeared; hookload (N), surface torque (N·m, rotating mode only, else 0), mode and WOB (N)."""

    md: np.ndarray
    tension: np.ndarray
    contact: np.ndarray
    inc: np.ndarray
    friction: np.ndarray
    cum_gravity: np.ndarray
    cum_friction: np.ndarray
    hookload: float
    torque: float
    mode: str
    wob: float
    # Buckling (when the hole diameter was given; else loads are inf and the state 0). Per grid point:
    # critical compressive loads (N), state 0/1/2 (none/sinusoidal/helical), Mitchell's extra contact (N/m,
    # included in `contact` and `friction` only when helical_contact was on), soft-string contact alone (N/m).
    sinusoidal_load: np.ndarray | None = None
    helical_load: np.ndarray | None = None
    buckling_state: np.ndarray | None = None
    helical_extra: np.ndarray | None = None
    soft_contact: np.ndarray | None = None
    helical_contact: bool = False
    locked: bool = False        # the compression ran away (lock-up) before reaching surface
    lockup_md: float = float("nan")  # m, where the compression passed LOCKUP_COMPRESSION (a few m deeper
    # than where it is infinite, see LOCKUP_COMPRESSION); tension above it is NaN and hookload NaN

    @property
    def intervals(self):
        """Buckled intervals (top md, bottom md, 'sinusoidal' | 'helical'), m."""
        return [] if self.buckling_state is None else buckling.intervals(self.md, self.buckling_state)

    @property
    def buckled_lengths(self) -> dict:
        """Length of string (m) sinusoidally and helically buckled."""
        if self.buckling_state is None:
            return {"sinusoidal": 0.0, "helical": 0.0}
        return buckling.buckled_lengths(self.md, self.buckling_state)

    @property
    def helical_margin(self) -> float:
        """Smallest helical critical load minus compression along the string (N); negative = helically buckled
        somewhere. NaN when locked up or buckling was not computed."""
        if self.helical_load is None or self.locked:
            return float("nan")
        return float(np.min(self.helical_load + self.tension))


def _grid(bit_depth, breaks, max_step):
    pts = np.unique(np.concatenate([[0.0, bit_depth], [b for b in breaks if 0.0 < b < bit_depth]]))
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(1, int(np.ceil((b - a) / max_step - 1e-9)))
        out.append(np.linspace(a, b, n + 1)[1:])
    return np.concatenate(out)


def soft_string(trajectory: Trajectory, bit_depth: float, segments: tuple[Segment, ...], buoyancy_factor: float,
                mu_cased: float, mu_open: float, casing_shoe: float, mode: str, wob: float,
                max_step: float = 1.0, hole_diameter: float | None = None,
                helical_contact: bool = False, point_forces=()) -> TorqueDrag:
    """Integrate the soft-string equation from the bit to surface on a grid of spacing <= max_step (m).

    hole_diameter (m): if given, the buckling loads and state are computed; helical_contact then adds
    Mitchell's contact where helically buckled (see the module docstring). Without it the result is the plain
    soft string (the validation ladder's closed forms).

    Segments are distances from the bit; grid points fall on every survey station, component boundary and
    the casing shoe so that w_b, μ and the arc geometry are smooth within each step (RK4 is then 4th order).
    point_forces: ((distance from the bit (m), force (N, + down)), ...) applied to the string at those points
    (the tool's mean pump-open force, a pair across the shock tool): the tension steps up by the force there,
    going up the hole. The tension at such a grid point is the value just above it.
    """
    if mode not in MODES:
        raise InputError(f"mode: {mode!r} is not one of slackoff, pickup, rotating")
    sigma = MODES[mode]
    point_md = [bit_depth - d for d, _ in point_forces]
    breaks = np.concatenate([trajectory.md, bit_depth - np.array([s.bottom for s in segments]), [casing_shoe],
                             point_md])
    s = _grid(bit_depth, breaks, max_step)
    jumps = np.zeros(len(s))
    for x, (_, force) in zip(point_md, point_forces):
        jumps[int(np.argmin(np.abs(s - x)))] += force
    mid = 0.5 * (s[:-1] + s[1:])
    # Geometry for all RK stages, computed once. Each step's end points are evaluated on the step's own
    # arc: the curvature jumps at a station, and taking it from the next arc makes RK4 first order.
    arc = trajectory.interval(mid)
    _, t_top, k_top = trajectory.at(s[:-1], interval=arc)
    _, t_mid, k_mid = trajectory.at(mid, interval=arc)
    _, t_bot, k_bot = trajectory.at(s[1:], interval=arc)
    _, t_node, k_node = trajectory.at(s)

    def per_interval(values):
        return values[_segment_index(segments, bit_depth, mid)]

    wb = per_interval(np.array([seg.component.linear_mass * G * buoyancy_factor for seg in segments]))
    radius = per_interval(np.array([seg.component.od / 2 for seg in segments]))
    mu = np.where(mid <= casing_shoe, mu_cased, mu_open)

    if hole_diameter is not None:
        ei = per_interval(np.array([buckling.bending_stiffness(seg.component) for seg in segments]))
        rc = per_interval(np.array([buckling.radial_clearance(seg.component, hole_diameter) for seg in segments]))
    else:
        ei, rc = np.ones_like(wb), np.ones_like(wb)
    helical = bool(helical_contact and hole_diameter is not None)
    n = len(s)
    T = np.empty(n)
    fric_step = np.empty(n - 1)
    torque, lock = _integrate(s, t_top, k_top, t_mid, k_mid, t_bot, k_bot, wb, mu, radius, ei, rc, sigma,
                              float(wob), helical, LOCKUP_COMPRESSION, jumps, T, fric_step)
    locked = lock >= 0
    if locked:
        T[:lock + 1] = np.nan  # no static solution above the lock-up point
        fric_step[:lock + 1] = np.nan
    # Contact and friction per length at grid points (interval values on the upper side; last from below).
    wb_node = np.append(wb, wb[-1])
    mu_node = np.append(mu, mu[-1])
    lat = T[:, None] * k_node + wb_node[:, None] * (E_DOWN[None, :] - t_node[:, 2:3] * t_node)
    wc = np.linalg.norm(lat, axis=1)
    inc = np.arccos(np.clip(t_node[:, 2], -1, 1))
    grav_step = wb * (t_top[:, 2] + 4 * t_mid[:, 2] + t_bot[:, 2]) * np.diff(s) / 6.0
    cum_gravity = np.concatenate([[0.0], np.cumsum(grav_step)])
    cum_friction = np.concatenate([[0.0], np.cumsum(fric_step)])
    extra = {}
    total = wc
    if hole_diameter is not None:
        ei_node, rc_node = np.append(ei, ei[-1]), np.append(rc, rc[-1])
        f_s, f_h = buckling.critical_loads(wc, wb_node, ei_node, rc_node)
        compression = -T
        states = buckling.state(np.nan_to_num(compression, nan=np.inf), f_s, f_h)
        w_h = np.where(states == buckling.HELICAL, buckling.mitchell_contact(np.nan_to_num(compression), ei_node,
                                                                             rc_node), 0.0)
        if helical:
            total = wc + w_h
        extra = dict(sinusoidal_load=f_s, helical_load=f_h, buckling_state=states, helical_extra=w_h,
                     soft_contact=wc, helical_contact=helical)
    return TorqueDrag(md=s, tension=T, contact=total, inc=inc, friction=mu_node * total, cum_gravity=cum_gravity,
                      cum_friction=cum_friction, hookload=float(T[0]), torque=float(torque), mode=mode,
                      wob=float(wob), locked=bool(locked), lockup_md=float(s[lock + 1]) if locked else float("nan"),
                      **extra)


@jit
def _contact(T, t, k, w, ei, rc, helical):
    """Contact force per length (N/m) at tension T (N): soft string |T k + w_b g_lat|, plus Mitchell's
    r F²/(4EI) where the compression F = −T exceeds the helical critical load (buckling.critical_loads)."""
    lx = T * k[0] + w * (0.0 - t[2] * t[0])
    ly = T * k[1] + w * (0.0 - t[2] * t[1])
    lz = T * k[2] + w * (1.0 - t[2] * t[2])
    wc = math.sqrt(lx * lx + ly * ly + lz * lz)
    if helical and T < 0.0:
        f_h = max(buckling.HEL_INCLINED * math.sqrt(ei * wc / rc), buckling.HEL_VERTICAL * (ei * w * w) ** (1.0 / 3.0))
        if -T > f_h:
            wc += rc * T * T / (4.0 * ei)
    return wc


@jit
def _integrate(s, t_top, k_top, t_mid, k_mid, t_bot, k_bot, wb, mu, radius, ei, rc, sigma, wob, helical, cap,
               jumps, T, fric_step):
    """RK4 from the bit (T[-1] = −wob) up to surface; fills T (N) and fric_step (∫ μ w_c ds per step, N,
    Simpson). jumps (N per grid point): a point force there steps the tension up for the string above it. Returns (torque N·m, lock index): lock = j ≥ 0 if the compression at grid point j+1 passed
    `cap` or was not finite (lock-up; T[:j+1] is then not set), else −1."""
    n = len(s)
    T[n - 1] = -wob
    torque = 0.0
    for j in range(n - 2, -1, -1):
        h = s[j + 1] - s[j]
        w, m, e, r = wb[j], mu[j], ei[j], rc[j]
        Tj = T[j + 1]
        if not (-Tj < cap):  # also catches NaN / inf: the compression ran away below here
            return torque, j
        # Stepping up the hole: s decreases by h, so each stage subtracts h·dT/ds.
        c1 = _contact(Tj, t_bot[j], k_bot[j], w, e, r, helical)
        k1 = -w * t_bot[j][2] + sigma * m * c1
        T2 = Tj - 0.5 * h * k1
        k2 = -w * t_mid[j][2] + sigma * m * _contact(T2, t_mid[j], k_mid[j], w, e, r, helical)
        T3 = Tj - 0.5 * h * k2
        c3 = _contact(T3, t_mid[j], k_mid[j], w, e, r, helical)
        k3 = -w * t_mid[j][2] + sigma * m * c3
        T4 = Tj - h * k3
        k4 = -w * t_top[j][2] + sigma * m * _contact(T4, t_top[j], k_top[j], w, e, r, helical)
        T_top = Tj - h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        T[j] = T_top + jumps[j]  # a point force at s[j] acts on the string above it
        wc_step = (_contact(T_top, t_top[j], k_top[j], w, e, r, helical)
                   + 4.0 * c3 + c1) * h / 6.0
        fric_step[j] = m * wc_step
        if sigma == 0.0:
            torque += radius[j] * m * wc_step
    if not (-T[0] < cap):
        return torque, 0
    return torque, -1


def _segment_index(segments, bit_depth, md):
    """Index into `segments` of the segment containing each measured depth (m from surface)."""
    bottoms = np.array([seg.bottom for seg in segments])  # distance from bit, ascending
    dist = bit_depth - np.asarray(md)
    return np.clip(np.searchsorted(bottoms, dist, side="right") - 1, 0, len(segments) - 1)
