"""Results as the command line writes them: SI values converted to the output units, keys named with their
unit, and the CSV files.

With --units si every value is in SI (N, m, m/s, N·m); with --units field in the units `engine.units.UNITS`
lists for the command line (klbf, ft, ft/h, lbf/ft, ft·lbf). A key carries the unit it is written in:
`hookload_N`, `hookload_klbf`, `mud.density_kg_per_m3`.
"""
from __future__ import annotations

import numpy as np

from engine.units import UNITS, convert, written


def unit_suffix(unit: str) -> str:
    """A unit as it ends a key: 'm/s' -> 'm_per_s', 'N*m' -> 'N_m', 'kg/m^3' -> 'kg_per_m3'."""
    return unit.replace("/", "_per_").replace("*", "_").replace("^", "")


class Output:
    """Converts SI values for printing and names each key with its unit, in unit system `system`."""

    def __init__(self, system: str):
        self.system = system

    def unit(self, dimension: str) -> str:
        """The unit (pint's spelling) values of `dimension` are written in; '' for a plain number."""
        return written(dimension, self.system)

    def name(self, base: str, dimension: str) -> str:
        """`base` named with its unit: name('hookload', 'force') -> 'hookload_N' (or 'hookload_klbf')."""
        unit = self.unit(dimension)
        return base if not unit else f"{base}_{unit_suffix(unit)}"

    def value(self, x, dimension: str) -> float:
        """The SI value `x` in the output unit of `dimension`."""
        return convert(float(x), dimension, self.unit(dimension))

    def array(self, x, dimension: str) -> np.ndarray:
        """The SI values `x` in the output unit of `dimension`."""
        unit = self.unit(dimension)
        if unit == UNITS[dimension][0]:
            return np.asarray(x)
        return np.asarray(x) * convert(1.0, dimension, unit)


def write_csv(frame, path) -> None:
    """Write a DataFrame as CSV to `path` (no index), text that starts like a spreadsheet formula quoted
    (`engine.csvsafe`; numbers stay numbers). Every CSV the CLI writes goes through here."""
    from engine.csvsafe import to_csv

    to_csv(frame, path)


def write_rows(args, rows, summary: dict, inline: str | None = None) -> dict:
    """Write the table `rows` (a DataFrame) as CSV to --out and name the file in the summary; without --out,
    put the rows into the summary under `inline` (if given). Returns the summary."""
    if args.out:
        write_csv(rows, args.out)
        summary["out"] = args.out
    elif inline:
        summary[inline] = rows.to_dict(orient="records")
    return summary
