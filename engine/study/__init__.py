"""Analyses over a case: one simulation, DETF, one-parameter sweeps, quarter-wave lines, placement advice.

    simulate(case, with_tool=True) -> Run
    detf(case) -> Detf                     (tool run minus its baseline; several tools: the set's)
    tool_shares(case, tool, baseline) -> ToolShares   (what each of several tools adds over the set without it)
    sweep(case, key, values, series=...) -> Sweep
    sweeps(case, specs) -> [Sweep, ...]
    detf_runs(cases, executor=None) -> Batch
    torque_drag(case, mode, wob=None) -> TorqueDrag
    recommend_placement(...), quarter_wave_lines(case, d), friction_release(detf), placement_words(case)

DETF = mean WOB with the oscillator running − mean WOB without it, both after the start-up transient. The
baseline is the same well and string without the tool (no pulser, no shock tool: the pipe it would replace).

The rooms (this module only gathers their public names, so `from engine import study; study.X` works):

    runs        simulate, detf, tool_shares, the DETF basis (tool_hookload), baseline_key, limit checks before runs
    sweeps      detf_runs (every batch of runs through one executor), sweep, sweeps, batch splitting
    placement   quarter-wave lines, placement advice, the friction the tool frees, placement in words
    results     Detf, ToolShares, Sweep, Batch
    designmap   DETF over a grid of two parameters (import engine.study.designmap)
    uq          DETF under uncertain inputs (import engine.study.uq)

Below the study: the model set-up from a case (engine.transient.setup: build_model, torque_drag, ...), the
run loop (engine.transient.runner) and a run's result (engine.transient.run: Run, Cancelled); beside it,
where batches run (engine.parallel.executors).
"""
from engine.study.placement import (MIN_DISTANCE_FROM_BIT, FrictionRelease, friction_release, placement_key,
                                    placement_words,
                                    quarter_wave_lines, recommend_placement)
from engine.study.results import Batch, Detf, Sweep, ToolShares
from engine.study.runs import (baseline_key, check_detf, check_runs, detf, expected_duration, simulate,
                               tool_hookload, tool_shares, without_tool_case)
from engine.study.sweeps import detf_runs, run_cost, split_batches, sweep, sweeps
from engine.transient.run import Cancelled, FrictionRecord, Run
from engine.transient.setup import (build_model, buoyancy, check_reachable, element_length, segments_of,
                                    tool_md, torque_drag, trajectory_of)

__all__ = [
    "simulate", "detf", "sweep", "sweeps", "detf_runs", "torque_drag", "build_model",
    "recommend_placement", "quarter_wave_lines", "placement_key", "friction_release", "placement_words",
    "MIN_DISTANCE_FROM_BIT", "Run", "Detf", "Sweep", "Batch", "ToolShares", "tool_shares", "without_tool_case",
    "Cancelled", "FrictionRecord", "FrictionRelease",
    "baseline_key", "tool_hookload", "check_detf", "check_runs", "expected_duration", "split_batches",
    "run_cost", "element_length", "trajectory_of", "segments_of", "buoyancy", "tool_md", "check_reachable",
]
