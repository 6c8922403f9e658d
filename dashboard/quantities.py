"""The user's inputs as the dashboard names them: each case key's label, display dimension and help text
(`QUANTITIES`, the one list the views, the messages and the report use), the range a driller expects
(`PLAUSIBLE`) and what a sweep can vary (`SWEEPABLE`). Plain data, importing nothing of the dashboard."""
from __future__ import annotations

# Case key -> (label, display dimension, doc). The dimension is a key of `engine.units.UNITS`, or
# "choice" / "bool" for non-numeric keys. This is the single list of user inputs the views and the report use.
QUANTITIES = {
    "bit_depth": ("Bit depth (MD)", "length", "Measured depth of the bit; the string is laid out up from here."),
    "hole.bit_diameter": ("Bit diameter", "diameter", "Hole size; sets the annular gap for the mud drag."),
    "hole.casing_shoe": ("Casing shoe (MD)", "length",
                         "Measured depth of the last casing shoe: cased-hole friction above, open-hole below."),
    "hole.friction_cased": ("Friction, cased hole", "dimensionless", "Coulomb friction coefficient inside casing."),
    "hole.friction_open": ("Friction, open hole", "dimensionless", "Coulomb friction coefficient in open hole."),
    "mud.density": ("Mud density", "density", "Sets the buoyancy factor 1 − ρ_mud/ρ_steel."),
    "mud.plastic_viscosity": ("Plastic viscosity", "viscosity", "Bingham plastic viscosity; sets the mud drag."),
    "mud.yield_point": ("Yield point", "pressure", "Bingham yield point."),
    "mud.flow_rate": ("Flow rate", "flow_rate", "Pump rate through the string."),
    "oscillator.distance_from_bit": ("Distance from bit", "length",
                                     "From the bit to the tool's lower end (the pulser); at least 75 m advised."),
    "oscillator.force_amplitude": ("Force amplitude", "force", "Pulser force F_a in F = F_a sin(2π f t)."),
    "oscillator.frequency": ("Frequency", "frequency", "Pulser frequency f; sets the wavelength λ = c/f."),
    "oscillator.shock_tool_stiffness": ("Shock-tool stiffness", "stiffness",
                                        "Spring in series above the pulser; too soft filters the push."),
    "oscillator.force_model": ("Force model", "choice",
                               "pulser: force on the pulser node (the study's model); pump_open: equal and "
                               "opposite pair across the shock tool."),
    "oscillator.length": ("Tool length", "length", "Length of string the tool replaces."),
    "oscillator.od": ("Tool OD", "diameter", "Outside diameter of the tool."),
    "oscillator.id": ("Tool ID", "diameter", "Bore of the tool."),
    "oscillator.linear_mass": ("Tool linear mass", "linear_mass", "Weight per length of the tool."),
    "oscillator.youngs_modulus": ("Tool Young's modulus", "modulus", "Steel: 206.8 GPa."),
    "drilling.wob": ("Slide WOB (target)", "force",
                     "Surface WOB the driller holds; sets the constant hookload of the run."),
    "drilling.rop_ref": ("Reference ROP", "speed", "Rock law: ROP_ref at WOB_ref, zero at the threshold."),
    "drilling.wob_ref": ("WOB at reference ROP", "force", "Bottom-hole WOB that gives the reference ROP."),
    "drilling.wob_threshold": ("WOB threshold", "force", "Below this WOB the bit does not advance."),
    # The optional rig, bit and MWD sections (dashboard/views/pump.py): the pressure budget and the MWD checks.
    "rig.max_pump_pressure": ("Pump pressure limit", "pump_pressure",
                              "Highest standpipe pressure the pumps and lines are rated for (blank: not checked)."),
    "rig.max_flow_rate": ("Pump flow-rate limit", "flow_rate", "Highest flow rate the pumps give (blank: not checked)."),
    "bit.tfa": ("Bit total flow area", "area", "Nozzle area of the bit (or give the nozzle sizes; blank and no "
                                             "nozzles: a typical bit pressure drop)."),
    "mwd.distance_from_bit": ("MWD distance from bit", "length", "Where the MWD sits: a tool at or below it is a "
                                                                "warning (blank: not checked)."),
    "mwd.placement_limit": ("Tool placement limit (from bit)", "length",
                            "Keep the tool at least this far from the bit (blank: 75 m, typical)."),
    "numerics.element_length": ("Element length", "length",
                                "Mesh size of the lumped model (blank: λ/80 at the tool's frequency, ≤ the tool's "
                                "elements)."),
    "numerics.duration": ("Simulated time", "time",
                          "Length of each transient run (blank: accuracy-controlled, each run as long as it needs)."),
    "numerics.transient": ("Start-up discarded", "time",
                           "Time discarded before averaging WOB (blank: detected in each run)."),
    "numerics.sample_interval": ("Sample interval", "time", "Output interval of WOB(t)."),
    "numerics.time_step_safety": ("Time-step safety", "dimensionless", "Fraction of the CFL limit."),
    "numerics.blocks": ("Averaging blocks", "count", "Blocks for the standard error of the mean WOB."),
    "numerics.bit_model": ("Bit model", "choice", "rock: moving bit with the rock law; fixed: bit held still."),
    "numerics.contact_update": ("Update contact force", "bool",
                                "Recompute contact from the instantaneous tension (off in the study)."),
    "numerics.damping": ("Mud damping (blank: from mud)", "damping",
                         "Viscous drag per length; blank derives it from the mud and the annulus."),
}

# Inputs that take a list (not a number in a unit, so not in QUANTITIES; dashboard/views/pump.py):
# case key -> (label, placeholder, help).
LIST_INPUTS = {
    "bit.nozzles": ("Bit nozzles (32nds of an inch)", "e.g. 3x14 or 14, 14, 12",
                    "Nozzle sizes; or give the total flow area instead (not both)."),
    "mwd.pulse_frequency_band": ("MWD telemetry band (Hz)", "e.g. 0.5:3",
                                 "Low and high frequency the MWD decoder listens to; the tool's frequency and its "
                                 "harmonics are checked against it."),
}

# What a driller expects (typical field values, not from a data sheet): outside, an edit is accepted with a
# yellow warning that gives the range in display units. (SI; None: open.)
PLAUSIBLE = {
    "oscillator.frequency": (5.0, 60.0),  # hydraulic oscillators run at roughly 5-30 Hz; 60 Hz is far beyond
    "oscillator.force_amplitude": (1e3, 200e3),
    "oscillator.shock_tool_stiffness": (1e6, 5e8),
    "drilling.rop_ref": (0.1 / 3600, 200.0 / 3600),
    "drilling.wob": (1e3, 400e3),
    "hole.friction_open": (0.05, 0.6),
    "hole.friction_cased": (0.05, 0.5),
    "mud.density": (800.0, 2300.0),
    "bit_depth": (100.0, 12000.0),
}

# Parameters a sweep can vary: case key -> default range (SI, inclusive) and count.
SWEEPABLE = {
    "oscillator.distance_from_bit": (75.0, 450.0, 16),
    "oscillator.frequency": (10.0, 25.0, 6),
    "oscillator.force_amplitude": (5e3, 40e3, 6),
    "oscillator.shock_tool_stiffness": (5e6, 6e7, 6),
    "hole.friction_open": (0.15, 0.45, 6),
    "drilling.rop_ref": (2.0 / 3600, 12.0 / 3600, 6),
    "drilling.wob": (30e3, 90e3, 5),
}
