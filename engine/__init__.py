"""DETF engine: trajectory, drill string, soft-string T&D and the axial slide-drilling simulator.

SI units (m, s, N, kg, Pa, rad) throughout; conversion happens only in `engine.case`,
`engine.units`, the CLI and the dashboard widgets. The engine never imports panel/holoviews/bokeh.
"""
from engine.errors import InputError

__all__ = ["InputError"]
