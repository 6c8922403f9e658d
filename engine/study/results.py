"""What the study returns: a DETF (`Detf`, a tool run and its baseline), a sweep (`Sweep`, a table of DETFs
over one parameter) and a batch of DETFs (`Batch`, what `detf_runs` returns). Values only: the analyses that
make them are in `runs` and `sweeps`; one run's own result (`Run`) is in engine.transient.run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from engine.transient.run import Run


@dataclass(frozen=True, eq=False)
class Detf:
    """DETF (N) with its standard error, from a tool run and its baseline."""

    tool: Run
    baseline: Run

    @property
    def value(self) -> float:
        return self.tool.mean_wob - self.baseline.mean_wob

    @property
    def error(self) -> float:
        """Sampling error (N): the block-averaging standard errors of the two means, combined. It says how
        well the run length pins the mean down, not how close the mesh is to the converged answer."""
        return math.hypot(self.tool.mean_wob_err, self.baseline.mean_wob_err)

    sampling_error = error

    @property
    def tool_error(self) -> float:
        """The tool run's part of the sampling error (N): the standard error of its settled block means."""
        return self.tool.mean_wob_err

    @property
    def baseline_error(self) -> float:
        """The baseline's part of the sampling error (N). Every DETF that shares the baseline (all points of a
        placement sweep) carries the same part: it moves the whole curve together, not one point against
        another, so comparing placements needs only the tool parts."""
        return self.baseline.mean_wob_err

    @property
    def numerical_error(self) -> float:
        """Mesh-error estimate (N): |DETF − DETF on the twice coarser companion mesh|, both over the same
        window; NaN without companion runs. A bound for a scheme of observed order ≥ 1 (engine.transient.runner)."""
        t, b = self.tool, self.baseline
        return abs((t.mean_wob - t.mean_wob_coarse) - (b.mean_wob - b.mean_wob_coarse))

    @property
    def simulated_time(self) -> float:
        """Simulated seconds of the two runs (s)."""
        return self.tool.duration + self.baseline.duration


@dataclass(frozen=True, eq=False)
class ToolShares:
    """What each tool of a set adds (several tools in one string): the set's tool run and, per tool, the run of
    the set without that tool (the pipe it replaced back in place); with one tool that run is the baseline.

    adds(i) = mean WOB of the set − mean WOB of the set without tool i (N). The tools' shares need not sum to
    the set's DETF: tools interact through the string (a wave from one reaches the other)."""

    full: Run
    without: tuple[Run, ...]
    labels: tuple[str, ...]  # how the case names each tool ('oscillators[1]')

    def adds(self, i: int) -> float:
        return self.full.mean_wob - self.without[i].mean_wob

    def adds_error(self, i: int) -> float:
        """Sampling error (N) of adds(i): the two runs' standard errors combined."""
        return math.hypot(self.full.mean_wob_err, self.without[i].mean_wob_err)

    @property
    def simulated_time(self) -> float:
        """Simulated seconds of the runs made for the shares (s): the runs without each tool."""
        return sum(r.duration for r in self.without)


@dataclass(frozen=True, eq=False)
class Sweep:
    """A one-parameter sweep (and optional series). `table` has one row per (series value, value)."""

    key: str
    values: tuple
    series_key: str | None
    table: pd.DataFrame
    overlay: dict | None = None  # quarter-wave lines, for placement sweeps
    recommendation: dict | None = None
    notes: tuple[str, ...] = ()
    runs: int = 0  # runs made (tool runs + baselines not taken from the cache)
    simulated_time: float = 0.0  # simulated seconds of those runs, s
    element_length: float = math.nan  # m, the sweep's mesh (one for all its runs)


class Batch(list):
    """What `detf_runs` returns: the list of DETFs per case (in order), with `runs` (tool runs + baselines not
    taken from the cache) and `simulated_time` (s, their simulated seconds)."""

    def __init__(self, detfs, runs: int, simulated_time: float):
        super().__init__(detfs)
        self.runs, self.simulated_time = runs, simulated_time
