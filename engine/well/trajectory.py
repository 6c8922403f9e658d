"""Well trajectory from survey stations by the minimum-curvature method.

Frame: north, east, down (NED), metres. A unit tangent is
    t = (sin I cos A, sin I sin A, cos I)
for inclination I and azimuth A. Between two stations the hole is a circular arc, so the tangent is the
spherical interpolation (slerp) of the two station tangents, never a linear blend of inc/azi.

Working with tangent vectors rather than angle differences removes the azimuth trap at north
(359° -> 1° is a 2° turn, not 358°): `wrap_azimuth_difference` exists for the places that do report
angle differences.
"""
from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from engine.errors import InputError

DLS_WARN = np.radians(20.0) / 30.0  # rad/m; beyond 20°/30 m a survey is almost surely a typo
SMALL_DOGLEG = 1e-7  # rad; below this an arc is a straight line to double precision
# `Trajectory.at` keeps its last results (by the trajectory's stations and the points asked for): a study
# builds the same well's soft string on the same grid for every sample and placement (an uncertainty study's
# ≈ 1 100 model builds ask for ≈ 100 distinct point sets), and evaluating the arcs was half a build's time.
AT_CACHE_ENTRIES = 256
AT_CACHE: OrderedDict = OrderedDict()  # (stations key, points key) -> (pos, tan, curv)
AT_LOCK = threading.Lock()


def _digest(*arrays) -> bytes:
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.digest()


def wrap_azimuth_difference(d_deg):
    """Azimuth difference wrapped to (-180°, 180°] (a turn through north is short, not ~360°)."""
    d = np.mod(np.asarray(d_deg, dtype=float) + 180.0, 360.0) - 180.0
    return np.where(d == -180.0, 180.0, d)


def tangent(inc_rad, azi_rad):
    """Unit tangent(s) in NED for inclination/azimuth in radians; shape (..., 3)."""
    inc_rad, azi_rad = np.asarray(inc_rad, float), np.asarray(azi_rad, float)
    return np.stack([np.sin(inc_rad) * np.cos(azi_rad), np.sin(inc_rad) * np.sin(azi_rad), np.cos(inc_rad)], axis=-1)


@dataclass(frozen=True)
class Survey:
    """Survey stations: measured depth (m), inclination and azimuth (degrees).

    Validated on construction; `notes` carries what the reader or the tie-in did (shown to the user).
    """

    md: np.ndarray
    inc: np.ndarray
    azi: np.ndarray
    notes: tuple[str, ...] = ()

    def __post_init__(self):
        arrays = {}
        for name in ("md", "inc", "azi"):
            try:
                a = np.asarray(getattr(self, name), dtype=np.float64).reshape(-1)
            except (TypeError, ValueError):
                raise InputError(f"survey: {name} column is not numeric") from None
            arrays[name] = a
            object.__setattr__(self, name, a)
        n = len(arrays["md"])
        if not (len(arrays["inc"]) == n == len(arrays["azi"])):
            raise InputError("survey: md, inc and azi must have the same number of stations")
        if n < 2:
            raise InputError(f"survey: needs at least two stations, got {n}")
        for name, label in (("md", "MD"), ("inc", "inclination"), ("azi", "azimuth")):
            bad = np.flatnonzero(~np.isfinite(arrays[name]))
            if bad.size:
                raise InputError(f"survey row {bad[0] + 1}: {label} is not a finite number")
        steps = np.diff(arrays["md"])
        bad = np.flatnonzero(steps <= 0)
        if bad.size:
            i = bad[0] + 1
            raise InputError(f"survey row {i + 1}: MD {arrays['md'][i]:g} m is not greater than the previous "
                             f"station's {arrays['md'][i - 1]:g} m (MD must be strictly increasing)")
        if arrays["md"][0] < 0:
            raise InputError(f"survey row 1: MD {arrays['md'][0]:g} m is negative")
        bad = np.flatnonzero((arrays["inc"] < 0) | (arrays["inc"] > 180))
        if bad.size:
            raise InputError(f"survey row {bad[0] + 1}: inclination {arrays['inc'][bad[0]]:g}° is outside [0, 180]")
        for a in arrays.values():
            a.setflags(write=False)


@dataclass(frozen=True)
class Trajectory:
    """Minimum-curvature trajectory through the stations of a survey.

    md (m), tangents (n, 3) unit NED, positions (n, 3) NED in m, dogleg (n-1,) rad per interval.
    Evaluate anywhere along hole with `at(s)`; beyond the last station the last tangent is extended.
    """

    md: np.ndarray
    tangents: np.ndarray
    positions: np.ndarray
    dogleg: np.ndarray
    notes: tuple[str, ...] = field(default=())

    @property
    def dls(self):
        """Dogleg severity per interval, rad/m."""
        return self.dogleg / np.diff(self.md)

    @property
    def inc_deg(self):
        return np.degrees(np.arccos(np.clip(self.tangents[:, 2], -1, 1)))

    @property
    def azi_deg(self):
        return np.mod(np.degrees(np.arctan2(self.tangents[:, 1], self.tangents[:, 0])), 360.0)

    def interval(self, s):
        """Index of the survey interval (arc) containing each measured depth `s` (m)."""
        return np.clip(np.searchsorted(self.md, np.asarray(s, dtype=float), side="right") - 1, 0, len(self.md) - 2)

    @cached_property
    def stations_key(self) -> bytes:
        """A digest of the stations (md, tangents, positions, doglegs): equal for equal trajectories."""
        return _digest(self.md, self.tangents, self.positions, self.dogleg)

    def at(self, s, interval=None):
        """Position (m, NED), unit tangent and curvature vector dt/ds (1/m) at measured depths `s` (m).

        The curvature jumps at a station; pass `interval` (from `interval(...)` of a nearby point) to
        evaluate an end point on a given arc (a one-sided limit), as an integrator stepping along that arc
        must. Returns three arrays of shape (len(s), 3) (the caller's own: copies of the cached results of
        the AT_CACHE_ENTRIES last distinct calls, by the stations and the points).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        key = (self.stations_key, _digest(s, np.asarray(-1 if interval is None else interval)))
        with AT_LOCK:
            hit = AT_CACHE.get(key)
            if hit is not None:
                AT_CACHE.move_to_end(key)
        if hit is None:
            hit = self.evaluate(s, interval)
            with AT_LOCK:
                AT_CACHE[key] = hit
                while len(AT_CACHE) > AT_CACHE_ENTRIES:
                    AT_CACHE.popitem(last=False)
        return tuple(a.copy() for a in hit)

    def evaluate(self, s, interval=None):
        """`at` without the cache (s: an array of MDs, m)."""
        md = self.md
        j = self.interval(s) if interval is None else np.asarray(interval)
        beyond = s > md[-1]
        dmd = md[j + 1] - md[j]
        sigma = np.clip((s - md[j]) / dmd, 0.0, 1.0)[:, None]
        beta = self.dogleg[j][:, None]
        t1, t2 = self.tangents[j], self.tangents[j + 1]
        straight = beta < SMALL_DOGLEG
        # The slerp weights divide by sin(beta): at a zero dogleg use their limit (linear weights),
        # which is exact there because t1 == t2.
        b = np.where(straight, 1.0, beta)
        sb = np.sin(b)
        w1 = np.where(straight, 1.0 - sigma, np.sin((1.0 - sigma) * b) / sb)
        w2 = np.where(straight, sigma, np.sin(sigma * b) / sb)
        tan = w1 * t1 + w2 * t2
        tan /= np.linalg.norm(tan, axis=1)[:, None]
        d1 = np.where(straight, -1.0, -b * np.cos((1.0 - sigma) * b) / sb)
        d2 = np.where(straight, 1.0, b * np.cos(sigma * b) / sb)
        curv = (d1 * t1 + d2 * t2) / dmd[:, None]  # on a "straight" interval: (t2 − t1)/ΔMD, the limit
        # Position: integral of the slerp tangent along the arc (its limit on a straight interval).
        # Written as products of sines: the differences of cosines they equal lose digits at small doglegs.
        p1 = np.where(straight, sigma - sigma**2 / 2, 2 * np.sin((2 - sigma) * b / 2) * np.sin(sigma * b / 2) / (b * sb))
        p2 = np.where(straight, sigma**2 / 2, 2 * np.sin(sigma * b / 2) ** 2 / (b * sb))
        pos = self.positions[j] + dmd[:, None] * (p1 * t1 + p2 * t2)
        if beyond.any():
            ds = (s[beyond] - md[-1])[:, None]
            tan[beyond] = self.tangents[-1]
            curv[beyond] = 0.0
            pos[beyond] = self.positions[-1] + ds * self.tangents[-1]
        return pos, tan, curv

    def vertical_section(self, azimuth_deg: float, positions=None):
        """Horizontal departure projected on the vertical-section azimuth (m)."""
        p = self.positions if positions is None else positions
        a = np.radians(azimuth_deg)
        return p[:, 0] * np.cos(a) + p[:, 1] * np.sin(a)


def minimum_curvature_inner(md, inc_rad, azi_rad):
    """Pure maths: positions (n,3) NED, tangents (n,3) and doglegs (n-1) for stations in radians.

    The ratio factor RF = (2/β) tan(β/2) tends to 1 as the dogleg β -> 0 and is computed as a limit
    there; β comes from atan2 of |t2 - t1| and |t2 + t1|, exact for tiny and for large doglegs alike
    (arccos of a dot product loses half the digits near zero).
    """
    t = tangent(inc_rad, azi_rad)
    dt_ = np.linalg.norm(t[1:] - t[:-1], axis=1)
    st = np.linalg.norm(t[1:] + t[:-1], axis=1)
    beta = 2.0 * np.arctan2(dt_, st)
    rf = np.ones_like(beta)
    big = beta > SMALL_DOGLEG
    rf[big] = 2.0 / beta[big] * np.tan(beta[big] / 2.0)
    dmd = np.diff(md)
    steps = 0.5 * dmd[:, None] * rf[:, None] * (t[:-1] + t[1:])
    pos = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    return pos, t, beta


def minimum_curvature(survey: Survey, bit_depth: float | None = None) -> Trajectory:
    """Trajectory of `survey`, with a vertical tie-in to MD 0 and a note if the bit is beyond the last station."""
    md, inc, azi = survey.md, survey.inc, survey.azi
    notes = list(survey.notes)
    if md[0] > 0:
        # A survey that starts below the rig floor (e.g. first MWD station) is tied in to a vertical hole at
        # surface; if the first station is not vertical, the interval to it is a minimum-curvature arc.
        md = np.concatenate([[0.0], md])
        inc = np.concatenate([[0.0], inc])
        azi = np.concatenate([[azi[0]], azi])
        notes.append(f"survey starts at MD {survey.md[0]:g} m: tied in to a vertical hole at MD 0")
    pos, t, beta = minimum_curvature_inner(md, np.radians(inc), np.radians(azi))
    reversal = np.flatnonzero(beta > np.pi - 1e-6)
    if reversal.size:
        # Opposite tangents: no unique circular arc joins them (and no drill string could follow it).
        row = reversal[0] + 2 - (len(md) - len(survey.md))
        raise InputError(f"survey row {row}: the hole turns back on itself (a 180° dogleg from the previous "
                         f"station); no arc joins the two stations")
    dls = beta / np.diff(md)
    worst = int(np.argmax(dls)) if len(dls) else 0
    if len(dls) and dls[worst] > DLS_WARN:
        notes.append(f"survey interval ending at MD {md[worst + 1]:g} m has a dogleg severity of "
                     f"{np.degrees(dls[worst]) * 30:.1f}°/30 m, beyond {np.degrees(DLS_WARN) * 30:.0f}°/30 m: check the survey")
    if bit_depth is not None and bit_depth > md[-1] + 1e-9:
        notes.append(f"bit depth {bit_depth:g} m is below the last survey station ({md[-1]:g} m): "
                     f"the last tangent is extended {bit_depth - md[-1]:g} m")
    for a in (md, t, pos, beta):
        a.setflags(write=False)
    return Trajectory(md=md, tangents=t, positions=pos, dogleg=beta, notes=tuple(notes))
