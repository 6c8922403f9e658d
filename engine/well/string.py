"""Drill string: components listed from the bit upward, laid out along the hole.

A component is a length of uniform pipe: OD, ID (m), linear mass (kg/m, the *adjusted* weight including
tool joints, as the user gives it), Young's modulus (Pa) and steel density (kg/m³). Axial stiffness uses
the tube cross-section EA; mass and weight use the linear mass.

The oscillator is not a row: it is placed by its distance from the bit (so it can be swept) and replaces
that length of whatever component is at that depth (`insert_oscillator`).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.errors import InputError

STEEL_E = 206.8e9  # Pa
STEEL_RHO = 7850.0  # kg/m³
TOOL_JOINT_ALLOWANCE = 0.25  # a component may weigh up to 25 % more than a solid bar of its OD
LIBRARY_PATH = Path(__file__).resolve().parents[2] / "data" / "components.json"


@dataclass(frozen=True)
class Component:
    """One string component. Lengths in m, diameters in m, linear mass kg/m, E in Pa, density kg/m³.

    `length` is None when `to_surface` is set: the component fills the rest of the hole.
    """

    name: str
    od: float
    id: float
    linear_mass: float
    length: float | None = None
    kind: str = "pipe"
    youngs_modulus: float = STEEL_E
    density: float = STEEL_RHO
    to_surface: bool = False
    tool_joint_od: float | None = None  # m; the OD that touches the wall (buckling clearance), if given

    def __post_init__(self):
        for f in ("od", "id", "linear_mass", "youngs_modulus", "density"):
            object.__setattr__(self, f, float(getattr(self, f)))
        label = f"string component {self.name!r}"
        if not self.od > 0:
            raise InputError(f"{label}: od must be positive")
        if not 0 <= self.id < self.od:
            raise InputError(f"{label}: id must be at least 0 and less than od ({self.id:g} m vs od {self.od:g} m)")
        if not self.linear_mass > 0:
            raise InputError(f"{label}: linear_mass must be positive")
        if not self.youngs_modulus > 0 or not self.density > 0:
            raise InputError(f"{label}: youngs_modulus and density must be positive")
        if self.tool_joint_od is not None:
            object.__setattr__(self, "tool_joint_od", float(self.tool_joint_od))
            if not self.tool_joint_od >= self.od:
                raise InputError(f"{label}: tool_joint_od {self.tool_joint_od * 1000:g} mm is smaller than the od "
                                 f"{self.od * 1000:g} mm")
        if self.to_surface:
            if self.length is not None:
                raise InputError(f"{label}: give either a length or to_surface, not both")
        else:
            if self.length is None or not float(self.length) > 0:
                raise InputError(f"{label}: length must be positive")
            object.__setattr__(self, "length", float(self.length))

    @property
    def area(self) -> float:
        """Steel cross-section of the tube, m²."""
        return math.pi / 4.0 * (self.od**2 - self.id**2)

    @property
    def axial_stiffness(self) -> float:
        """EA, N."""
        return self.youngs_modulus * self.area

    @property
    def wave_speed(self) -> float:
        """Axial wave speed of the model's bar, sqrt(EA / linear mass), m/s.

        Lower than sqrt(E/rho) when tool joints add mass without adding tube stiffness.
        """
        return math.sqrt(self.axial_stiffness / self.linear_mass)

    def mass_warning(self) -> str | None:
        """A message if the linear mass is implausible for the OD/ID (between the tube and a solid bar + 25 %)."""
        tube = self.density * self.area
        solid = self.density * math.pi / 4.0 * self.od**2 * (1 + TOOL_JOINT_ALLOWANCE)
        if self.linear_mass < tube * 0.99:
            return (f"string component {self.name!r}: linear mass {self.linear_mass:.1f} kg/m is below the plain tube's "
                    f"{tube:.1f} kg/m for OD {self.od * 1000:.1f} mm × ID {self.id * 1000:.1f} mm")
        if self.linear_mass > solid:
            return (f"string component {self.name!r}: linear mass {self.linear_mass:.1f} kg/m exceeds a solid bar of its OD "
                    f"plus 25 % ({solid:.1f} kg/m)")
        return None


@dataclass(frozen=True)
class Oscillator:
    """Hydraulic oscillator: pulser plus shock tool, placed `distance_from_bit` (m) above the bit.

    The tool, `length` (m) long, is a pulser body below and a shock tool (`shock_tool_length`, m) above it.
    distance_from_bit is measured from the bit to the tool's lower end. The shock tool is a spring of stiffness
    `shock_tool_stiffness` (N/m); the pulser node is its lower end, on top of the (rigid steel) pulser body.
    Pulser force F = force_amplitude (N) · sin(2π · frequency (Hz) · t). force_model "pulser" (the study's)
    applies F to the pulser node; "pump_open" applies +F / −F across the shock tool. `phase` (rad): the force
    is F sin(2π f t + phase) — one of several tools in a string may be set against the others (0: in step).
    """

    distance_from_bit: float
    force_amplitude: float
    frequency: float
    shock_tool_stiffness: float
    force_model: str = "pulser"
    length: float = 8.0
    shock_tool_length: float = 4.0
    od: float = 0.172
    id: float = 0.076
    linear_mass: float = 150.0
    youngs_modulus: float = STEEL_E
    phase: float = 0.0

    def __post_init__(self):
        for f in ("distance_from_bit", "force_amplitude", "frequency", "shock_tool_stiffness", "length",
                  "shock_tool_length", "od", "id", "linear_mass", "youngs_modulus", "phase"):
            object.__setattr__(self, f, float(getattr(self, f)))
        if self.force_model not in ("pulser", "pump_open"):
            raise InputError(f"oscillator.force_model: {self.force_model!r} is not 'pulser' or 'pump_open'")
        if self.distance_from_bit < 0:
            raise InputError("oscillator.distance_from_bit: must be at least 0")
        if self.force_amplitude < 0:
            raise InputError("oscillator.force_amplitude: must be at least 0")
        if not self.frequency > 0:
            raise InputError("oscillator.frequency: must be positive")
        if not self.shock_tool_stiffness > 0:
            raise InputError("oscillator.shock_tool_stiffness: must be positive")
        if not self.length > 0 or not self.linear_mass > 0:
            raise InputError("oscillator.length and oscillator.linear_mass must be positive")
        if not 0 < self.shock_tool_length <= self.length:
            raise InputError(f"oscillator.shock_tool_length: must be positive and at most the tool length "
                             f"({self.length:g} m)")

    @property
    def pulser_length(self) -> float:
        """Length of the pulser body below the shock tool, m."""
        return self.length - self.shock_tool_length

    @property
    def pulser_distance(self) -> float:
        """Distance from the bit to the pulser node (the shock tool's lower end), m."""
        return self.distance_from_bit + self.pulser_length

    def as_component(self, part: str = "pulser") -> Component:
        length = self.pulser_length if part == "pulser" else self.shock_tool_length
        return Component(name=f"oscillator {part}", kind="oscillator", od=self.od, id=self.id,
                         linear_mass=self.linear_mass, length=length, youngs_modulus=self.youngs_modulus)


@dataclass(frozen=True)
class Segment:
    """A component laid out in the hole: from `bottom` to `top`, both distances from the bit (m)."""

    component: Component
    bottom: float
    top: float

    @property
    def length(self) -> float:
        return self.top - self.bottom


def lay_out(components: tuple[Component, ...], bit_depth: float) -> tuple[Segment, ...]:
    """Place components from the bit upward; a `to_surface` component (last) fills the rest of the hole.

    Raises InputError if the string is too short to reach surface or longer than the hole.
    """
    segments, z = [], 0.0
    for i, c in enumerate(components):
        if c.to_surface:
            if i != len(components) - 1:
                raise InputError(f"string component {c.name!r}: only the last component may be 'to surface'")
            if z >= bit_depth:
                raise InputError(f"string: the components below {c.name!r} are already {z:g} m long, "
                                 f"beyond the bit depth {bit_depth:g} m")
            segments.append(Segment(c, z, bit_depth))
            return tuple(segments)
        if z + c.length > bit_depth + 1e-6:
            raise InputError(f"string: component {c.name!r} ends {z + c.length:g} m above the bit, beyond the bit "
                             f"depth {bit_depth:g} m (shorten it or make the last component 'to surface')")
        segments.append(Segment(c, z, z + c.length))
        z += c.length
    if z < bit_depth - 1e-6:
        raise InputError(f"string: components total {z:g} m but the bit is at {bit_depth:g} m; "
                         f"make the last component 'to surface'")
    return tuple(segments)


def insert_oscillator(segments: tuple[Segment, ...], osc: Oscillator) -> tuple[Segment, ...]:
    """Replace [d, d + tool length] (distances from the bit) of the laid-out string by the oscillator."""
    lo, hi = osc.distance_from_bit, osc.distance_from_bit + osc.length
    total = segments[-1].top
    if hi > total:
        raise InputError(f"oscillator.distance_from_bit: {lo:g} m puts the tool's top above surface "
                         f"(string length {total:g} m)")
    out = []
    for seg in segments:
        if seg.top <= lo or seg.bottom >= hi:
            out.append(seg)
            continue
        if seg.bottom < lo:
            out.append(Segment(seg.component, seg.bottom, lo))
        if seg.top > hi:
            out.append(Segment(seg.component, hi, seg.top))
    mid = osc.pulser_distance
    if mid > lo:
        out.append(Segment(osc.as_component("pulser"), lo, mid))
    out.append(Segment(osc.as_component("shock tool"), mid, hi))
    return tuple(sorted(out, key=lambda s: s.bottom))


def component_at(segments: tuple[Segment, ...], distance_from_bit: float) -> Component:
    for seg in segments:
        if seg.bottom <= distance_from_bit < seg.top:
            return seg.component
    return segments[-1].component


def travel_time_wave_speed(segments: tuple[Segment, ...], lo: float, hi: float) -> float:
    """Travel-time-weighted axial wave speed over distances [lo, hi] from the bit, m/s."""
    lo, hi = min(lo, hi), max(lo, hi)
    if hi - lo <= 0:
        return component_at(segments, lo).wave_speed
    t = 0.0
    for seg in segments:
        a, b = max(seg.bottom, lo), min(seg.top, hi)
        if b > a:
            t += (b - a) / seg.component.wave_speed
    return (hi - lo) / t


def load_library(path: Path = LIBRARY_PATH) -> dict[str, dict]:
    """The component library: name -> case-file component record (with units as strings)."""
    with open(path) as fh:
        doc = json.load(fh)
    return {entry["name"]: entry for entry in doc["components"]}


def profile_arrays(segments: tuple[Segment, ...]):
    """Piecewise-constant properties for integration: boundaries (m from bit, ascending) and per-segment
    linear mass (kg/m), compliance per length 1/EA (1/N) and OD (m)."""
    edges = np.array([segments[0].bottom] + [s.top for s in segments])
    mass = np.array([s.component.linear_mass for s in segments])
    compliance = np.array([1.0 / s.component.axial_stiffness for s in segments])
    od = np.array([s.component.od for s in segments])
    return edges, mass, compliance, od

