"""Buckling of the drill string in the hole: critical compressive loads, buckled state, helical contact.

Compression F > 0 here (F = −T, T the soft-string tension). Per point of the string, with E I from the tube
(I = π (OD⁴ − ID⁴) / 64, N·m²), radial clearance r = (D_hole − OD_contact) / 2 (m; OD_contact the tool
joint's OD when the component gives one, else the body's), buoyed weight w_b (N/m) and w_n the normal contact
force per length of the soft-string solution (N/m; = w_b sin(inc) in a straight inclined hole, and with the
T·curvature term in a curved one):

- sinusoidal, inclined or curved hole (Dawson & Paslay, "Drillpipe buckling in inclined holes", JPT Oct 1984,
  1734–1738):                                        F_s = 2 √(E I w_n / r)
- helical, inclined or curved hole (Chen, Lin & Cheatham, "Tubing and casing buckling in horizontal wells",
  JPT Feb 1990, 140–141; quoted as F = 2.828 (E I W / r)^½ in Ghalambor & Guo's completion notes):
                                                     F_h = 2√2 √(E I w_n / r)
- vertical hole, buckling under the string's own weight (Wu, Juvkam-Wold & Lu, "Helical buckling of pipes in
  extended reach and horizontal wells", J. Energy Resour. Technol. 115, 1993; reviewed with the above by
  Cunha, "Buckling of tubulars inside wellbores: a review", SPE 87895, 2004):
                                                     F_s = 2.55 (E I w_b²)^⅓,   F_h = 5.55 (E I w_b²)^⅓
- near vertical the larger of the vertical and the inclined values is used (at every inclination: the
  inclined value exceeds the vertical one from ≈ 0.3° for the sinusoidal load and ≈ 0.6° for the helical
  (the ratio of the two crossovers' sin(inc) is (5.55 / 2√2)² / (2.55 / 2)² ≈ 2.4, whatever the pipe) for
  5" drill pipe in an 8½" hole, so taking the larger
  everywhere only matters where the hole is vertical or nearly so).
- extra wall contact of a helically buckled string (Mitchell, "New concepts for helical buckling", SPE
  Drilling Eng., Sept 1988, 303–310): w_h = r F² / (4 E I), N/m, added to the soft-string contact force.

Which clearance to use for pipe with tool joints is itself debated (Mitchell, "Lateral buckling of pipe with
connectors in horizontal wells", SPE 84950, 2003); the pipe rests on its tool joints, so we take the tool
joint's clearance when `tool_joint_od` is given (smaller r: higher critical loads, smaller helical contact).
Above the casing shoe the hole diameter is taken as the bit diameter (the casing ID is not in the case).
"""
from __future__ import annotations

import math

import numpy as np

NONE, SINUSOIDAL, HELICAL = 0, 1, 2
STATE_NAMES = ("none", "sinusoidal", "helical")
SIN_VERTICAL, HEL_VERTICAL = 2.55, 5.55  # Wu & Juvkam-Wold vertical-hole coefficients
SIN_INCLINED, HEL_INCLINED = 2.0, 2.0 * math.sqrt(2.0)  # Dawson–Paslay, Chen–Lin–Cheatham


def bending_stiffness(component) -> float:
    """E I of the component's tube, N·m²."""
    return component.youngs_modulus * math.pi * (component.od**4 - component.id**4) / 64.0


def contact_od(component) -> float:
    """The OD that touches the wall: the tool joint's if given, else the body's (m)."""
    tj = getattr(component, "tool_joint_od", None)
    return max(component.od, tj) if tj else component.od


def radial_clearance(component, hole_diameter: float) -> float:
    """r = (D_hole − OD_contact) / 2, m."""
    return 0.5 * (hole_diameter - contact_od(component))


def critical_loads(w_n, w_b, ei, r):
    """Sinusoidal and helical critical compressive loads (N) per point: the larger of the inclined/curved
    formulas (from the normal contact force per length w_n, N/m) and the vertical ones (from the buoyed weight
    per length w_b, N/m). ei in N·m², r in m; all arrays broadcast."""
    w_n, w_b = np.asarray(w_n, float), np.asarray(w_b, float)
    r = np.asarray(r, float)
    # An at-gauge part (OD = hole: bit, stabiliser) has no room to buckle into: r = 0 gives an infinite load.
    room = r > 0.0
    inclined = np.where(room, np.sqrt(ei * np.maximum(w_n, 0.0) / np.where(room, r, 1.0)), np.inf)
    vertical = np.where(room, np.cbrt(ei * w_b * w_b), np.inf)
    return (np.maximum(SIN_INCLINED * inclined, SIN_VERTICAL * vertical),
            np.maximum(HEL_INCLINED * inclined, HEL_VERTICAL * vertical))


def mitchell_contact(compression, ei, r):
    """Extra wall contact per length (N/m) of a helically buckled string under `compression` (N, > 0)."""
    f = np.maximum(np.asarray(compression, float), 0.0)
    return r * f * f / (4.0 * ei)


def state(compression, f_s, f_h):
    """0 none, 1 sinusoidal, 2 helical, per point (compression in N, > 0)."""
    compression = np.asarray(compression, float)
    return np.where(compression > f_h, HELICAL, np.where(compression > f_s, SINUSOIDAL, NONE)).astype(np.int8)


def intervals(md, states):
    """Buckled intervals along MD: a list of (top, bottom, state name) for runs of state > 0 (m).

    A run between grid points i..j covers md[i]..md[j]; a single buckled point covers nothing and is dropped.
    """
    md, states = np.asarray(md), np.asarray(states)
    out, i, n = [], 0, len(md)
    while i < n:
        if states[i] == NONE:
            i += 1
            continue
        j = i
        while j + 1 < n and states[j + 1] == states[i]:
            j += 1
        if md[j] > md[i]:
            out.append((float(md[i]), float(md[j]), STATE_NAMES[int(states[i])]))
        i = j + 1
    return out


def buckled_lengths(md, states) -> dict:
    """Length (m) of string in each buckled state: trapezoid over the grid, an interval counted in a state
    when both its ends are in it."""
    md, states = np.asarray(md), np.asarray(states)
    ds = np.diff(md)
    both = states[:-1] == states[1:]
    return {name: float(np.sum(ds[both & (states[:-1] == k)])) for k, name in ((SINUSOIDAL, "sinusoidal"),
                                                                              (HELICAL, "helical"))}
