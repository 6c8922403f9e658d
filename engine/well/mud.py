"""Mud properties the mechanics needs: buoyancy and the viscous drag on an axially moving pipe."""
from __future__ import annotations

import numpy as np


def buoyancy_factor(mud_density: float, steel_density: float) -> float:
    """1 − ρ_mud/ρ_steel (open-ended pipe full of the same mud)."""
    return 1.0 - mud_density / steel_density


def couette_drag(plastic_viscosity, hole_diameter, pipe_od):
    """Viscous drag per unit length and unit axial velocity, c (N·s/m²), of a pipe in an annulus.

    Axial Couette flow of a Newtonian fluid between a pipe of radius r_p moving at speed v and a still wall of
    radius r_h has the exact shear force per length F = 2π μ v / ln(r_h/r_p) (e.g. Bird, Stewart & Lightfoot,
    *Transport Phenomena*, §2.4 problem on annular flow with a moving core). We use the mud's plastic viscosity
    for μ. The yield point adds a velocity-independent drag τ_y·π·OD (~4 N/m for the study's mud, ~1 % of the
    wall friction) and the net flow of the mud adds an offset; both are left out, so this is a lower bound and
    the run's damping comes mostly from Coulomb friction, as in the study. Above the casing shoe the hole
    diameter is taken as the bit diameter (the casing ID is not in the case).
    """
    ratio = np.maximum(np.asarray(hole_diameter, float) / np.asarray(pipe_od, float), 1.05)
    # A tool joint nearly filling the hole would make ln(r_h/r_p) -> 0; clamp to a 5 % clearance.
    return 2.0 * np.pi * plastic_viscosity / np.log(ratio)
