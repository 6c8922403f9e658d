"""Static soft-string torque & drag (no bending stiffness), vector form.

Per unit length, with unit tangent t(s), curvature vector dt/ds, buoyed weight w_b (N/m) and e_down:

    w_c   = | T dt/ds + w_b (e_down − (e_down·t) t) |        contact force per length, N/m
    dT/ds = −w_b cos(inc) + σ μ w_c                          s measured down the hole

σ = +1 sliding in (slack-off: friction acts up the hole), −1 pickup, 0 rotating (friction goes to torque).
Integrated from the bit (T_bit = −WOB) to surface; hookload = T(0). Tension in N, positive in tension.

In a build section tension pulls the pipe to the high side and gravity to the low side; the vector sum
lets them partly cancel. Adding their magnitudes (a common Johancsik implementation) overstates pickup.

Buckling (`engine.td.buckling`, when the hole diameter is given): per point the sinusoidal and helical critical
compressive loads (the curved-hole root of the criterion on the soft-string contact, and the own-weight
vertical formula). With `helical_contact`, where the compression F = −T exceeds the helical load the string
also presses on the wall with Mitchell's w_h = r_c F² / (4 E I), so dT/ds = −w_b cos(inc) + σ μ (w_c + w_h).
Both w_c and w_h depend only on the local T, so integrating the ODE from the bit *is* the self-consistent
slack-off solution (no outer iteration): the contact, the buckled state and the tension agree at every point.
The F² term can make the compression run away within a finite length (a Riccati equation: F ∝ tan): that is
lock-up. Once F passes RUNAWAY_COMPRESSION the integration goes on in u = 1/F, whose equation
du/ds_up = w_b cos(inc) u² − μ (|−κ u + w_b g_lat u²| + r_c / (4 E I)) is smooth through F = ∞ (u = 0), and
`lockup_md` is where u reaches 0: the MD where the compression is infinite, to the integrator's accuracy.
Above the casing shoe the clearances use `casing_id` when it is given (else the hole diameter).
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
# Compression (N) from which a helically buckled slack-off is integrated in u = 1/F: twice the axial yield load
# of any drill pipe (2–5 MN), so nothing physical happens in the F form above it; from here to F = ∞ is about
# 4 E I / (μ r F) ≈ 37 m of 5" drill pipe at μ 0.3, integrated in u with the grid's RK4 steps.
RUNAWAY_COMPRESSION = 1e7
# Compression (N) taken as lock-up without the helical contact (the soft string alone grows at most
# exponentially, F' ≈ μ |κ| F, and never reaches infinity in a finite length): ~20× any drill pipe's yield
# load, reached only with absurd friction × curvature; lockup_md is then where it passed this cap.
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
    lockup_md: float = float("nan")  # m, where the compression is infinite (with the helical contact; see the
    # module docstring) or passed LOCKUP_COMPRESSION (without it); tension above it is NaN and hookload NaN
    helical_clearance: np.ndarray | None = None  # r_c per grid point (m): what Mitchell's contact uses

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


def grid_points(bit_depth, breaks, max_step):
    """Grid points from 0 to bit_depth (m): every break inside, and each interval between them cut into equal
    steps of at most max_step. The points are those of np.linspace(a, b, n + 1) on each interval (a + i × step,
    its end b exactly), made for all intervals at once (a loop of linspace calls was a third of a build)."""
    breaks = np.asarray(breaks, dtype=float)
    pts = np.unique(np.concatenate([[0.0, bit_depth], breaks[(breaks > 0.0) & (breaks < bit_depth)]]))
    a, b = pts[:-1], pts[1:]
    n = np.maximum(1, np.ceil((b - a) / max_step - 1e-9).astype(np.int64))
    return np.concatenate([pts[:1], equal_steps(a, b, n)])


def equal_steps(a, b, n) -> np.ndarray:
    """The points after a of np.linspace(a[j], b[j], n[j] + 1) for every interval j, one after the other (a + i ×
    step for i = 1 … n, the end b exactly, as linspace gives them), made for all intervals at once."""
    a, b, n = np.asarray(a, dtype=float), np.asarray(b, dtype=float), np.asarray(n, dtype=np.int64)
    if n.size == 0:
        return np.zeros(0)
    step = (b - a) / n
    interval = np.repeat(np.arange(len(n)), n)
    first = np.cumsum(n) - n  # each interval's first point in the output
    i = (np.arange(interval.size) - first[interval] + 1).astype(float)  # 1 … n within each interval
    out = i * step[interval] + a[interval]
    out[np.cumsum(n) - 1] = b  # each interval's end exactly (as linspace sets it)
    return out


def soft_string(trajectory: Trajectory, bit_depth: float, segments: tuple[Segment, ...], buoyancy_factor: float,
                mu_cased: float, mu_open: float, casing_shoe: float, mode: str, wob: float,
                max_step: float = 1.0, hole_diameter: float | None = None,
                helical_contact: bool = False, point_forces=(), casing_id: float | None = None,
                buckling_loads: bool = True) -> TorqueDrag:
    """Integrate the soft-string equation from the bit to surface on a grid of spacing <= max_step (m).

    hole_diameter (m): if given, the buckling loads and state are computed; helical_contact then adds
    Mitchell's contact where helically buckled (see the module docstring). Without it the result is the plain
    soft string (the validation ladder's closed forms). casing_id (m): the hole diameter above the casing shoe
    for the buckling clearances (None: hole_diameter there too).

    Segments are distances from the bit; grid points fall on every survey station, component boundary and
    the casing shoe so that w_b, μ and the arc geometry are smooth within each step (RK4 is then 4th order).
    point_forces: ((distance from the bit (m), force (N, + down)), ...) applied to the string at those points
    (the tool's mean pump-open force, a pair across the shock tool): the tension steps up by the force there,
    going up the hole. The tension at such a grid point is the value just above it.
    buckling_loads False: skip the per-point critical loads (the curved-hole roots, about half the call's time)
    for a caller that needs only the tension, the integrals and the lock-up (the transient model): those are
    the same to the bit, the helical contact included (the integration decides it from the local criterion);
    the buckling fields are then None and `contact` / `friction` per point are the soft string's alone.
    """
    if mode not in MODES:
        raise InputError(f"mode: {mode!r} is not one of slackoff, pickup, rotating")
    sigma = MODES[mode]
    point_md = [bit_depth - d for d, _ in point_forces]
    breaks = np.concatenate([trajectory.md, bit_depth - np.array([s.bottom for s in segments]), [casing_shoe],
                             point_md])
    s = grid_points(bit_depth, breaks, max_step)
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
        cased = (mid <= casing_shoe) & (casing_id is not None)
        d_hole = np.where(cased, casing_id if casing_id is not None else hole_diameter, hole_diameter)
        od = per_interval(np.array([seg.component.od for seg in segments]))
        od_contact = per_interval(np.array([buckling.contact_od(seg.component) for seg in segments]))
        rc, rh = 0.5 * (d_hole - od), 0.5 * (d_hole - od_contact)  # buckling.body_clearance, radial_clearance
        kh = per_interval(np.array([buckling.helical_factor(seg.component) for seg in segments]))
    else:
        ei, rc, rh, kh = np.ones_like(wb), np.ones_like(wb), np.ones_like(wb), np.ones_like(wb)
    helical = bool(helical_contact and hole_diameter is not None)
    n = len(s)
    T = np.empty(n)
    fric_step = np.empty(n - 1)
    torque, lock, lock_md = _integrate(s, t_top, k_top, t_mid, k_mid, t_bot, k_bot, wb, mu, radius, ei, rc, rh,
                                       kh, sigma, float(wob), helical, LOCKUP_COMPRESSION, RUNAWAY_COMPRESSION,
                                       jumps, T, fric_step)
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
    if hole_diameter is not None and buckling_loads:
        ei_node, rc_node, rh_node, kh_node = (np.append(a, a[-1]) for a in (ei, rc, rh, kh))
        compression = -T
        lat_weight = wb_node[:, None] * (E_DOWN[None, :] - t_node[:, 2:3] * t_node)
        f_s, f_h = buckling.critical_loads(np.nan_to_num(compression, nan=0.0), lat_weight, k_node, wb_node,
                                           ei_node, rc_node, kh_node)
        states = buckling.state(np.nan_to_num(compression, nan=np.inf), f_s, f_h)
        w_h = np.where(states == buckling.HELICAL, buckling.mitchell_contact(np.nan_to_num(compression), ei_node,
                                                                             rh_node), 0.0)
        if helical:
            total = wc + w_h
        extra = dict(sinusoidal_load=f_s, helical_load=f_h, buckling_state=states, helical_extra=w_h,
                     soft_contact=wc, helical_contact=helical, helical_clearance=rh_node)
    return TorqueDrag(md=s, tension=T, contact=total, inc=inc, friction=mu_node * total, cum_gravity=cum_gravity,
                      cum_friction=cum_friction, hookload=float(T[0]), torque=float(torque), mode=mode,
                      wob=float(wob), locked=bool(locked), lockup_md=float(lock_md) if locked else float("nan"),
                      **extra)


@jit
def _helical_now(T, wc, w, ei, rc, kh):
    """True where the compression −T (N) exceeds the helical critical load at the soft-string contact wc (N/m):
    the criterion of buckling.critical_loads at the current F (equivalent to F > its root)."""
    if T >= 0.0 or rc <= 0.0:
        return False
    f_h = kh * max(buckling.HEL_INCLINED * math.sqrt(ei * wc / rc), buckling.HEL_VERTICAL * (ei * w * w) ** (1.0 / 3.0))
    return -T > f_h


@jit
def _contact(T, t, k, w, ei, rc, rh, kh, helical):
    """Contact force per length (N/m) at tension T (N): soft string |T k + w_b g_lat|, plus Mitchell's
    r_c F²/(4EI) where the compression F = −T exceeds the helical critical load (buckling.critical_loads)."""
    lx = T * k[0] + w * (0.0 - t[2] * t[0])
    ly = T * k[1] + w * (0.0 - t[2] * t[1])
    lz = T * k[2] + w * (1.0 - t[2] * t[2])
    wc = math.sqrt(lx * lx + ly * ly + lz * lz)
    if helical and _helical_now(T, wc, w, ei, rc, kh):
        wc += rh * T * T / (4.0 * ei)
    return wc


@jit
def _rate_u(u, t, k, w, m, ei, rc, rh, kh):
    """du/ds_up (1/(N·m)) of u = 1/F, F the compression, sliding in with the helical contact: −u² dT/ds with
    u² w_c written so that it stays finite at u = 0: |−k u + w_b g_lat u²| + r_c/(4EI) where helical."""
    lx = -k[0] * u + w * (0.0 - t[2] * t[0]) * u * u
    ly = -k[1] * u + w * (0.0 - t[2] * t[1]) * u * u
    lz = -k[2] * u + w * (1.0 - t[2] * t[2]) * u * u
    wu = math.sqrt(lx * lx + ly * ly + lz * lz)  # = u² |T k + w_b g_lat|
    if rc > 0.0:  # helical when 1 > u f_h, with u f_h finite at u = 0
        uf = kh * max(buckling.HEL_INCLINED * math.sqrt(ei * wu / rc),
                      buckling.HEL_VERTICAL * (ei * w * w) ** (1.0 / 3.0) * abs(u))
        if uf < 1.0:
            wu += rh / (4.0 * ei)
    return w * t[2] * u * u - m * wu


@jit
def _integrate(s, t_top, k_top, t_mid, k_mid, t_bot, k_bot, wb, mu, radius, ei, rc, rh, kh, sigma, wob, helical,
               cap, runaway, jumps, T, fric_step):
    """RK4 from the bit (T[-1] = −wob) up to surface; fills T (N) and fric_step (∫ μ w_c ds per step, N,
    Simpson). jumps (N per grid point): a point force there steps the tension up for the string above it.
    Returns (torque N·m, lock index, lock MD m): lock = j ≥ 0 if the string locks up in step j (T[:j+1] is then
    not set), else −1. With the helical contact, sliding in, a compression above `runaway` is integrated in
    u = 1/F and the lock MD is where u reaches 0 (linear in the step where it changes sign: du/ds is nearly
    constant, −μ r_c/(4EI), there); otherwise the lock is where the compression passed `cap` (lock MD: s[j+1])."""
    n = len(s)
    T[n - 1] = -wob
    torque = 0.0
    for j in range(n - 2, -1, -1):
        h = s[j + 1] - s[j]
        w, m, e, r, r_h, k_h = wb[j], mu[j], ei[j], rc[j], rh[j], kh[j]
        Tj = T[j + 1]
        in_u = helical and sigma > 0.0 and -Tj > runaway  # False for NaN
        if not in_u and not (-Tj < cap):  # also catches NaN / inf: the compression ran away below here
            return torque, j, s[j + 1]
        if in_u:
            u0 = -1.0 / Tj
            q1 = _rate_u(u0, t_bot[j], k_bot[j], w, m, e, r, r_h, k_h)
            q2 = _rate_u(u0 + 0.5 * h * q1, t_mid[j], k_mid[j], w, m, e, r, r_h, k_h)
            q3 = _rate_u(u0 + 0.5 * h * q2, t_mid[j], k_mid[j], w, m, e, r, r_h, k_h)
            q4 = _rate_u(u0 + h * q3, t_top[j], k_top[j], w, m, e, r, r_h, k_h)
            u1 = u0 + h / 6.0 * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
            if not (u1 > 0.0):
                return torque, j, s[j + 1] - h * u0 / (u0 - u1)
            T_top = -1.0 / u1
            T[j] = T_top + jumps[j]
            c_mid = _contact(-2.0 / (u0 + u1), t_mid[j], k_mid[j], w, e, r, r_h, k_h, helical)
            fric_step[j] = m * (_contact(T_top, t_top[j], k_top[j], w, e, r, r_h, k_h, helical) + 4.0 * c_mid
                                + _contact(Tj, t_bot[j], k_bot[j], w, e, r, r_h, k_h, helical)) * h / 6.0
            continue
        # Stepping up the hole: s decreases by h, so each stage subtracts h·dT/ds.
        c1 = _contact(Tj, t_bot[j], k_bot[j], w, e, r, r_h, k_h, helical)
        k1 = -w * t_bot[j][2] + sigma * m * c1
        T2 = Tj - 0.5 * h * k1
        k2 = -w * t_mid[j][2] + sigma * m * _contact(T2, t_mid[j], k_mid[j], w, e, r, r_h, k_h, helical)
        T3 = Tj - 0.5 * h * k2
        c3 = _contact(T3, t_mid[j], k_mid[j], w, e, r, r_h, k_h, helical)
        k3 = -w * t_mid[j][2] + sigma * m * c3
        T4 = Tj - h * k3
        k4 = -w * t_top[j][2] + sigma * m * _contact(T4, t_top[j], k_top[j], w, e, r, r_h, k_h, helical)
        T_top = Tj - h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        T[j] = T_top + jumps[j]  # a point force at s[j] acts on the string above it
        wc_step = (_contact(T_top, t_top[j], k_top[j], w, e, r, r_h, k_h, helical)
                   + 4.0 * c3 + c1) * h / 6.0
        fric_step[j] = m * wc_step
        if sigma == 0.0:
            torque += radius[j] * m * wc_step
    if not (-T[0] < cap) and not (helical and sigma > 0.0 and -T[0] > runaway):
        return torque, 0, s[0]
    return torque, -1, math.nan


def _segment_index(segments, bit_depth, md):
    """Index into `segments` of the segment containing each measured depth (m from surface)."""
    bottoms = np.array([seg.bottom for seg in segments])  # distance from bit, ascending
    dist = bit_depth - np.asarray(md)
    return np.clip(np.searchsorted(bottoms, dist, side="right") - 1, 0, len(segments) - 1)
