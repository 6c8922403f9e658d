"""Studies with enough runs per worker step a baseline's tool runs on one shared mesh (the union of their tool
nodes) in the shared-mesh kernel (`engine.transient.shared`): a sweep on one worker, a design map and an
uncertainty study on two. The kernel's groups are counted where they are made, so these tests fail if the
shared mesh or the kernel is removed on the way. Runs are short (1 s fixed, 8 m elements)."""
import numpy as np
import pytest

from conftest import STUDY_CASE
from engine import study
from engine.case import load_case
from engine.study.designmap import design_map
from engine.study.uq import uncertainty
from engine.parallel.executors import LocalThreads
from engine.transient import shared

QUICK = {"numerics.duration": 1.0, "numerics.transient": 0.5, "numerics.element_length": 8.0}
PLACE = "oscillator.distance_from_bit"
PLACEMENTS = [75.0 + 25.0 * i for i in range(16)]


@pytest.fixture(scope="module")
def quick_case():
    return load_case(STUDY_CASE).with_values(QUICK)


@pytest.fixture
def shared_groups(monkeypatch):
    """(run count, the set of its runs' node counts) of every SharedGroup stepped, at its first step."""
    made, seen = [], set()
    real = shared.SharedGroup.advance

    def counting(self, *args, **kwargs):
        if id(self) not in seen:
            seen.add(id(self))
            made.append((len(self.jobs), {j.model.n_nodes for j in self.jobs}))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(shared.SharedGroup, "advance", counting)
    return made


def test_sweep_on_one_worker_steps_its_tool_runs_on_one_mesh(quick_case, shared_groups):
    s = study.sweep(quick_case, PLACE, PLACEMENTS, workers=1)
    assert [(n, len(nodes)) for n, nodes in shared_groups] == [(16, 1)]  # all 16 tool runs, one mesh
    assert np.all(np.isfinite(s.table["detf_N"]))


def test_two_workers_small_sweep_keeps_the_padded_kernel(quick_case, shared_groups):
    """17 runs on two workers: batches below SHARED_MIN_RUNS, so no shared mesh (each run keeps its own)."""
    study.sweep(quick_case, PLACE, PLACEMENTS, workers=2)
    assert shared_groups == []


def test_design_map_and_uncertainty_use_the_shared_kernel(quick_case, shared_groups):
    design_map(quick_case, PLACE, PLACEMENTS, "oscillator.frequency", [12.0, 15.0], executor=LocalThreads(2))
    assert sum(n for n, _ in shared_groups) >= 24 and all(len(nodes) == 1 for _, nodes in shared_groups)
    shared_groups.clear()
    uncertainty(quick_case, {"hole.friction_open": (0.25, 0.40)}, 2, PLACE, PLACEMENTS, seed=1,
                executor=LocalThreads(2))
    assert sum(n for n, _ in shared_groups) >= 24
