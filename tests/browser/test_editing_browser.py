"""Issue 6, responsive editing, in a real browser: a quick second edit is never overwritten by the first's
late write-back.

No clock is asserted here (the machine's load moves round trips; `benchmarks/bench_dashboard.py` prints
them): the tests check what the box and the case show once every answer has arrived.
"""
from __future__ import annotations

import pytest

from browser.test_app_browser import open_app, tab

pytestmark = pytest.mark.browser

# (first text, what the box shows for it, second text typed at once): the first is converted (another text
# comes back), so its write-back differs from what the user types next.
QUICK_EDITS = [("5 klbf", "22.241", "26"), ("4 klbf", "17.793", "25"), ("25.80", "25.8", "27"),
               ("3 klbf", "13.345", "24")]


def test_a_quick_second_edit_is_not_overwritten_by_the_first(page, server_url):
    """Force amplitude (kN): type a value with a unit, press Enter, and at once type a plain number and press
    Enter, without waiting for the first answer. The first answer (the converted value) is then on its way
    while the second is typed, and arrives after it. The box must end on the second value and the case must
    hold it (the tool line 'Runs at … 26.0 kN'). Before the fix the box kept the first's converted value
    (or the typed '5 klbf', echoed back after Enter) while the case held the second: typed 26, box 22.241.
    Four pairs: each is a race the old code lost on this machine, one is enough to fail."""
    open_app(page, server_url)
    tab(page, "Oscillator & operation")
    box = page.locator(".detf-force input").first
    seen = []
    for first, _converted, second in QUICK_EDITS:
        box.fill(first)
        box.press("Enter")
        box.fill(second)  # no wait: the first edit is still being answered
        box.press("Enter")
        page.get_by_text(f"{float(second):.1f} kN", exact=True).first.wait_for(timeout=15_000)  # the case took it
        # The box must come to show the second value (a loaded machine answers late: wait for it, up to 15 s)
        # and keep it: no late write-back of the first edit may land over it afterwards.
        for _ in range(150):
            if box.input_value() == second:
                break
            page.wait_for_timeout(100)
        page.wait_for_timeout(1500)
        seen.append((second, box.input_value()))
    assert all(shown == typed for typed, shown in seen), f"(typed, box shows): {seen}"
