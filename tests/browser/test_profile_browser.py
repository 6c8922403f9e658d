"""The static profile in a real browser: an edit's profile comes from the profile tab's runner (served, the
session hands it over through `ProfileView.background`), its status is shown on the Static profile and Torque &
drag tabs, and both tabs' MD axes follow the bit when it moves (4134 → 2691 m; the linked layout kept 0–4134 m).
Read from the page's own Bokeh document, as in test_wellplan_browser."""
from __future__ import annotations

import pytest

from browser.test_app_browser import open_app, set_number, tab

pytestmark = pytest.mark.browser

# The end of every Range1d in the page's Bokeh documents (the figures' axis ranges).
RANGE_ENDS_JS = """() => {
  const out = [];
  for (const doc of Bokeh.documents) for (const m of doc.all_models)
    if (m.constructor.__name__ === "Range1d") out.push(m.end);
  return out;
}"""

READY = "Static profile of the current inputs."


def wait_for(page, check, timeout=15.0):
    """Poll `check()` until it is true or `timeout` s pass (the page updates asynchronously); its last value."""
    import time

    end = time.time() + timeout
    while not (value := check()) and time.time() < end:
        page.wait_for_timeout(250)
    return value


def _ends(page):
    return page.evaluate(RANGE_ENDS_JS)


def _status(page, css_class):
    loc = page.locator(f".{css_class}").first
    return loc.evaluate("el => (el.shadowRoot || el).textContent")


def test_an_edit_profile_is_drawn_from_the_runner_on_both_tabs_and_the_md_axes_follow_the_bit(page, server_url):
    open_app(page, server_url)
    tab(page, "Static profile")
    assert wait_for(page, lambda: 4134.0 in _ends(page), timeout=60.0), _ends(page)
    assert wait_for(page, lambda: READY in _status(page, "detf-profile-status")), _status(page, "detf-profile-status")
    tab(page, "Trajectory")
    set_number(page, "detf-bit-depth", 2691)
    tab(page, "Static profile")
    assert wait_for(page, lambda: 2691.0 in _ends(page) and 4134.0 not in _ends(page), timeout=30.0), _ends(page)
    assert wait_for(page, lambda: READY in _status(page, "detf-profile-status")), _status(page, "detf-profile-status")
    tab(page, "Torque & drag")
    assert wait_for(page, lambda: _ends(page).count(2691.0) >= 2, timeout=30.0), _ends(page)  # + the buckling
    assert wait_for(page, lambda: READY in _status(page, "detf-td-profile-status")), \
        _status(page, "detf-td-profile-status")
    assert page.detf_errors == []
