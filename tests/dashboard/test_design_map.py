"""The "Design map & uncertainty" tab without a browser: runs on the shortened study case, the heat map and
the band drawn and exported, where runs go shown, and an unreachable scheduler reported with results kept.
"""
from __future__ import annotations

import socket

import holoviews as hv
import numpy as np
import pytest

from dashboard.app import App
from dashboard.plots.design_map import band, heat_map
from dashboard.views.design_map import MapExportBar, band_frame, map_frame
from engine.parallel import clusters, executors
from engine.parallel.clusters import configured

QUICK = {"numerics.transient": 1.0, "numerics.duration": 3.0, "numerics.element_length": 8.0}


@pytest.fixture(scope="module")
def app():
    """One app with a small map (4 placements × 2 frequencies) and uncertainty (3 samples) already run."""
    a = App()
    assert a.session.update(QUICK), a.session.alert
    m = a.design
    m.x_settings.param.update(start=75.0, stop=150.0, count=4)
    m.y_settings.param.update(key="oscillator.frequency", start=15.0, stop=20.0, count=2)
    m.samples = 3
    assert m.run_map(blocking=True) and m.runner.status.startswith("Done"), m.runner.status
    assert m.run_uncertainty(blocking=True) and m.runner.status.startswith("Done"), m.runner.status
    return a


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_map_and_band_results_and_summary(app):
    """The map is 2 × 4 cells at the chosen values, the uncertainty has 3 samples at the 4 placements, and the
    summary names the best cell, the robust region and the P10-based placement."""
    m = app.design
    dm, u = m.results.design_map, m.results.uncertainty
    assert dm.detf.shape == (2, 4) and list(dm.y) == [15.0, 20.0]
    assert u.inputs.shape == (3, 3) and len(u.values) == 4 and np.all(u.p10 <= u.p90)
    assert "Best cell:" in m.summary.object and "robust region" in m.summary.object
    assert "Judged by P10" in m.summary.object
    app.session.units = "field"
    assert " ft, frequency" in m.summary.object
    app.session.units = "si"


def test_the_summary_reads_in_field_units(app):
    """In field units the map's cells and the uncertainty's recommendation (P10, P50, P90, distances) are in
    ft and klbf by the quantities' rules, with the varied inputs by their labels: nothing in m or kN."""
    import re

    from dashboard import units as U

    m = app.design
    app.session.units = "field"
    try:
        text = m.summary.object
        unc = text[text.index("**Uncertainty**"):]
        rec = m.results.uncertainty.recommendation
        assert f"There P50 is {U.shown(rec['p50_N'], 'force', 'field')} and P90" in unc
        assert re.search(r"Recommended placement: [\d,]+ ft from the bit", unc)
        assert "klbf" in unc and "friction, open hole" in unc and "hole.friction_open" not in unc
        assert not re.search(r"\d (m|kN)\b", text), text
        assert U.shown(m.results.design_map.best["detf_N"], "force", "field") in text
        # The plots' titles by the same rule.
        def title(obj):
            return hv.Store.lookup_options("bokeh", obj, "plot").kwargs["title"]
        assert f"best {U.shown(m.results.design_map.best['detf_N'], 'force', 'field')};" in title(
            heat_map(m.results.design_map, "field"))
        assert (f"robust placement {U.shown(rec['distance_m'], 'length', 'field')} "
                f"(P10 {U.shown(rec['p10_N'], 'force', 'field')})") in title(band(m.results.uncertainty, "field"))
    finally:
        app.session.units = "si"


def test_heat_map_draws_lines_cells_and_region(app):
    """The heat map overlays the grid (QuadMesh), one curve per ¼λ peak / ½λ dip present in the grid, the best
    cell and the robust region's box; the band plot an Area from P10 to P90 around the case's own curve."""
    dm, u = app.design.results.design_map, app.design.results.uncertainty
    fig = heat_map(dm, "si")
    kinds = [type(el).__name__ for el in fig]
    assert kinds[0] == "QuadMesh" and "Bounds" in kinds and kinds.count("Scatter") == 2
    assert kinds.count("Curve") == sum(1 for name in ("peaks_m", "dips_m")
                                       for n in range(max(len(r[name]) for r in dm.lines))
                                       if any(len(r[name]) > n and 62.5 <= r[name][n] <= 162.5 for r in dm.lines))
    hv.render(fig, backend="bokeh")
    b = band(u, "si")
    area = [el for el in b if isinstance(el, hv.Area)][0]
    assert np.allclose(area.dimension_values(1), u.p10 / 1e3) and np.allclose(area.dimension_values(2), u.p90 / 1e3)
    assert any(isinstance(el, hv.Curve) and el.label == "this case" for el in b)
    hv.render(b, backend="bokeh")


def test_exports_of_map_and_band(app):
    """Both plots export as PNG, SVG, HTML and CSV (the CSV in display units, a row per cell / per value)."""
    s = app.session
    bars = [MapExportBar("map", s, lambda be: heat_map(app.design.results.design_map, s.units, be),
                         lambda: map_frame(app.design.results.design_map, s.units)),
            MapExportBar("band", s, lambda be: band(app.design.results.uncertainty, s.units, be),
                         lambda: band_frame(app.design.results.uncertainty, s.units))]
    for bar in bars:
        for fmt, head in (("png", b"\x89PNG"), ("svg", b"<?xml"), ("html", b"<!DOCTYPE html>")):
            bar.fmt = fmt
            assert bar._bytes().getvalue().startswith(head), (bar.plot, fmt)
        bar.fmt = "csv"
        lines = bar._bytes().getvalue().decode().splitlines()
        assert len(lines) == 1 + (8 if bar.plot == "map" else 4) and "DETF" in lines[0] and "(kN)" in lines[0]


def test_unreachable_scheduler_is_a_message_and_results_stay(app):
    """A scheduler nobody listens on: the run fails within seconds with a message naming it, the tab says
    where runs were meant to go, and the previous map stays."""
    m = app.design
    before = m.results.design_map
    address = f"tcp://127.0.0.1:{_free_port()}"
    m.offer(configured({"DETF_SCHEDULERS": f"gone={address}"}))
    m.scheduler = "gone"
    assert address.replace(".", "\\.") in m.where.object or address in m.where.object
    m.run_map(blocking=True)
    assert "cannot reach a dask scheduler" in app.session.alert and address in app.session.alert
    assert m.results.design_map is before
    m.offer(configured({}))


def test_runs_go_to_a_dask_cluster_and_give_the_same_map(app):
    """With a LocalCluster's address in the settings the tab says so (scheduler address and workers) and the
    map equals the one run on this machine's threads, cell for cell."""
    m = app.design
    before = m.results.design_map
    cluster, client = executors.local_cluster(workers=2)
    try:
        client.wait_for_workers(2, timeout=60)
        m.offer(configured({"DETF_SCHEDULER": cluster.scheduler_address}), cluster.scheduler_address)
        assert m.scheduler == cluster.scheduler_address  # the operator's $DETF_SCHEDULER is the default
        assert m.run_map(blocking=True), m.runner.status
        assert "dask scheduler tcp://127" in m.where.object and "2 worker threads" in m.where.object
        assert np.array_equal(m.results.design_map.detf, before.detf)
    finally:
        clusters.close_shared()  # the tab's connection to this cluster (shared process-wide) goes with it
        client.close()
        cluster.close()
        m.offer(configured({}))


def test_a_pair_map_runs_through_the_view_from_the_engines_pair_map():
    """'Map a pair of tools' on the study case (one tool, repeated): the tab runs designmap.pair_map off the
    loop (the runner's job) on the lower tool's distance × the spacing; its cells, spacing lines, lower-tool
    lines and best / robust cells are those of pair_map called directly on the same two-tool case; the heat
    map draws each ¼λ / ½λ spacing inside the grid as a horizontal line, and the summary names them."""
    from engine.study.designmap import pair_map
    from dashboard import units as U
    from dashboard.views.design_map import pair_case

    a = App()
    assert a.session.update(QUICK), a.session.alert
    m = a.design
    m.x_settings.param.update(start=150.0, stop=250.0, count=3)
    m.param.update(pair=True, spacing_start=50.0, spacing_stop=250.0, spacing_count=3)
    assert m.run_map(blocking=True) and m.runner.status.startswith("Done"), m.runner.status
    dm = m.results.design_map
    case = pair_case(a.session.case)
    assert [o.distance_from_bit for o in case.oscillators] == [201.0, 209.0]  # the tool, and again above it
    ref = pair_map(case, [150.0, 200.0, 250.0], [50.0, 150.0, 250.0])
    assert dm.x_key == "oscillators.0.distance_from_bit" and dm.y_key == "spacing"
    assert list(dm.x) == [150.0, 200.0, 250.0] and list(dm.y) == [50.0, 150.0, 250.0]
    assert np.allclose(dm.detf, ref.detf, rtol=1e-9, atol=1e-6)
    assert dm.best == pytest.approx(ref.best) and dm.robust["x"] == ref.robust["x"]
    assert dm.robust["y"] == ref.robust["y"] and dm.robust["region_min_N"] == pytest.approx(ref.robust["region_min_N"])
    assert dm.spacing["quarter_m"] == pytest.approx(ref.spacing["quarter_m"])
    assert dm.spacing["half_m"] == pytest.approx(ref.spacing["half_m"])
    assert dm.lines[0]["peaks_m"] == pytest.approx(ref.lines[0]["peaks_m"])
    fig = heat_map(dm, "si")
    flat = [el for el in fig if isinstance(el, hv.Curve)
            and len(set(el.dimension_values(1))) == 1]  # horizontal: a spacing line
    inside = [v for v in dm.spacing["quarter_m"] + dm.spacing["half_m"] if 0.0 <= v <= 300.0]
    assert sorted(el.dimension_values(1)[0] for el in flat) == pytest.approx(sorted(inside))
    upright = [el for el in fig if isinstance(el, hv.Curve) and len(set(el.dimension_values(0))) == 1]
    along = [v for v in dm.lines[0]["peaks_m"] + dm.lines[0]["dips_m"] if 100.0 <= v <= 300.0]
    assert sorted(el.dimension_values(0)[0] for el in upright) == pytest.approx(sorted(along))
    hv.render(fig, backend="bokeh")
    text = m.summary.object
    assert "Best cell:" in text and "spacing to the upper tool" in text
    assert all(U.shown(v, "length", "si") in text for v in dm.spacing["quarter_m"])
    assert map_frame(dm, "si").shape == (9, 4)
