"""A transient model's build: it takes from the static soft-string solution only what it uses (the tension,
the friction and gravity integrals, the lock-up), so the curved-hole buckling roots are not computed for it,
and what it uses is the same to the bit as from the full T&D solution."""
import dataclasses

import numpy as np

from engine.td import buckling
from engine.td.softstring import soft_string
from engine.transient import setup
from engine.transient.model import assemble


def _static(case, buckling_loads):
    return soft_string(setup.trajectory_of(case), case.bit_depth, setup.segments_of(case, True),
                       setup.buoyancy(case), case.hole.friction_cased, case.hole.friction_open,
                       case.hole.casing_shoe, "slackoff", case.drilling.wob, max_step=1.0,
                       hole_diameter=case.hole.bit_diameter, helical_contact=case.numerics.helical_contact,
                       casing_id=case.hole.casing_id, buckling_loads=buckling_loads)


def test_model_build_skips_the_buckling_loads(study_case, monkeypatch):
    """build_model never calls buckling.critical_loads (≈ half of a build's 21 ms on the study case)."""
    def refuse(*args, **kwargs):
        raise AssertionError("the transient model computed buckling critical loads")

    monkeypatch.setattr(buckling, "critical_loads", refuse)
    model = setup.build_model(study_case, True)
    assert model.n_nodes > 100
    setup.build_model(study_case, False)


def test_lazy_static_profile_gives_the_same_model_bit_for_bit(study_case):
    """With and without the buckling loads: the same tension, integrals and hookload (helical contact on, at
    a WOB that buckles the lateral helically, so Mitchell's contact is in the integral), hence the same model."""
    case = study_case.with_values({"numerics.helical_contact": True})
    heavy = case.with_values({"drilling.wob": 90e3})
    full, lazy = _static(heavy, True), _static(heavy, False)
    assert np.any(full.buckling_state == buckling.HELICAL)  # the case exercises Mitchell's contact
    assert lazy.sinusoidal_load is None and lazy.buckling_state is None
    for name in ("md", "tension", "cum_gravity", "cum_friction"):
        assert np.array_equal(getattr(full, name), getattr(lazy, name), equal_nan=True), name
    assert (full.hookload, full.locked) == (lazy.hookload, lazy.locked)
    segs, h = setup.segments_of(case, True), setup.element_length(case)[0]
    args = (case.hole.friction_cased, case.hole.friction_open, case.hole.casing_shoe, setup.buoyancy(case),
            case.numerics.damping, case.oscillator, case.drilling.wob, case.drilling.wob_threshold,
            case.drilling.c_rop, h)
    a = assemble(segs, case.bit_depth, setup.trajectory_of(case), _static(case, True), *args)
    b = assemble(segs, case.bit_depth, setup.trajectory_of(case), _static(case, False), *args)
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y, f.name


def test_builds_of_one_well_reuse_its_arc_evaluations(study_case, monkeypatch):
    """A second build of the same well on the same grid (another sample of an uncertainty study: another
    friction) evaluates no arc again (`Trajectory.at` keeps its last results), and gives the model the first
    build would have given without the cache; what `at` returns is the caller's own copy."""
    from engine.well import trajectory

    monkeypatch.setattr(trajectory, "AT_CACHE", trajectory.OrderedDict())
    calls = []
    real = trajectory.Trajectory.evaluate

    def counted(self, s, interval=None):
        calls.append(len(s))
        return real(self, s, interval)

    monkeypatch.setattr(trajectory.Trajectory, "evaluate", counted)
    first = setup.build_model(study_case, True)
    assert calls  # the first build evaluates its arcs
    calls.clear()
    other = study_case.with_values({"hole.friction_open": 0.4})
    again = setup.build_model(other, True)
    assert calls == []
    monkeypatch.setattr(trajectory, "AT_CACHE_ENTRIES", 0)  # no cache: every call evaluates
    monkeypatch.setattr(trajectory, "AT_CACHE", trajectory.OrderedDict())
    fresh = setup.build_model(other, True)
    assert calls
    for name in ("md", "k", "mass", "load", "fric", "u0", "tension0"):
        assert np.array_equal(getattr(again, name), getattr(fresh, name)), name
    assert not np.array_equal(first.fric, again.fric)  # (the friction did change)
    traj = setup.trajectory_of(study_case)
    pos, tan, curv = traj.at(np.array([500.0, 1500.0]))
    tan[:] = 0.0
    assert np.all(np.linalg.norm(traj.at(np.array([500.0, 1500.0]))[1], axis=1) > 0.99)


def test_grid_is_linspace_on_every_interval():
    """The soft string's grid (made for all intervals at once) is bit for bit the points of np.linspace on
    each interval between the breaks, ends included."""
    from engine.td.softstring import grid_points as grid

    rng = np.random.default_rng(3)
    for _ in range(200):
        depth = rng.uniform(100.0, 6000.0)
        breaks = np.concatenate([rng.uniform(-10.0, depth + 10.0, rng.integers(0, 200)), [0.0, depth]])
        step = float(rng.choice([1.0, 0.5, 1.87, 0.01 + rng.random()]))
        pts = np.unique(np.concatenate([[0.0, depth], breaks[(breaks > 0) & (breaks < depth)]]))
        ref = np.concatenate([pts[:1]] + [np.linspace(a, b, max(1, int(np.ceil((b - a) / step - 1e-9))) + 1)[1:]
                                          for a, b in zip(pts[:-1], pts[1:])])
        assert np.array_equal(grid(depth, breaks, step), ref)


def _node_distances_by_loops(segments, bit_depth, element_length, singles=(), mesh_points=()):
    """The mesh as `model.node_distances` made it with Python loops (min over every node, a linspace per
    interval): the reference its vectorised form must equal bit for bit."""
    own = set([0.0, bit_depth, *(x for pair in singles for x in pair)])
    req = set(own)
    for x in sorted(set(mesh_points) - req):
        if (0.0 < x < bit_depth and not any(lo < x < hi for lo, hi in singles)
                and min(abs(x - y) for y in req) >= 0.5 * element_length):
            req.add(x)
    extra = req - own
    longest_single = max((hi - lo for lo, hi in singles), default=0.0)
    keep = sorted(req)
    for b in [s.bottom for s in segments[1:]]:
        if not any(lo < b < hi for lo, hi in singles) and min(abs(b - x) for x in keep) >= 0.5 * element_length:
            keep.append(b)
    keep = np.array(sorted(keep))
    pieces = [keep[:1]]
    for a, b in zip(keep[:-1], keep[1:]):
        n = max(1, int(np.ceil((b - a) / element_length - 1e-9)))
        if (a, b) in singles or ((a in extra or b in extra) and b - a <= longest_single + 1e-9):
            n = 1
        pieces.append(np.linspace(a, b, n + 1)[1:])
    return np.concatenate(pieces)


def test_node_distances_are_the_loops_mesh_bit_for_bit(study_case):
    """The mesh (nearest-node tests by bisection, the points of all intervals at once) is the one the loops
    gave, on random tools, element lengths and shared mesh points (a sweep's union of tool nodes)."""
    from engine.transient.model import node_distances

    rng = np.random.default_rng(5)
    for _ in range(150):
        case = study_case.with_value("oscillator.distance_from_bit", float(rng.uniform(60.0, 800.0)))
        segments = setup.segments_of(case, bool(rng.random() < 0.8))
        h = float(rng.choice([1.0, 3.11, 3.74, 8.0, rng.uniform(0.5, 12.0)]))
        o = case.oscillator
        singles = (((o.distance_from_bit, o.pulser_distance), (o.pulser_distance, o.distance_from_bit + o.length))
                   if rng.random() < 0.8 else ())
        points = tuple(sorted(set(np.round(rng.uniform(0.0, 700.0, rng.integers(0, 60)), 2).tolist()
                                  + [x for d in (75.0, 100.0, 125.0) for x in (d, d + 1.2, d + 9.0)])))
        mine = node_distances(segments, case.bit_depth, h, singles, points)
        assert np.array_equal(mine, _node_distances_by_loops(segments, case.bit_depth, h, singles, points))
