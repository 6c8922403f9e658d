"""The static profile of an edit runs on the profile view's own runner (the Torque & drag tab's mechanism: a
thread, progress, Cancel), without a browser: served, the session hands each edit's profile to
`ProfileView.background`; these tests capture that hand-off (as `test_app` does) and run it blocking. Progress
says what is computed, Cancel keeps the previous profile on both tabs (and Compute again brings the new one),
the newest edit wins, and the Torque & drag tab shows the same runner's progress and Cancel."""
from __future__ import annotations

import pytest

from dashboard.app import App
from dashboard.views.results import PROFILE_READY, profile_status


@pytest.fixture
def app():
    app = App()
    app.pending = []
    app.session.background = lambda compute, apply: app.pending.append((compute, apply))
    return app


# Each test moves the bit to a depth of its own, used by no other test: profiles are cached process-wide
# (state.PROFILES), and a cached one is not computed again.
def test_an_edit_profile_is_computed_on_the_runner_with_progress(app):
    view, session = app.profile, app.session
    statuses = []
    view.runner.param.watch(lambda e: statuses.append(e.new), "status")
    assert session.update({"bit_depth": 2687.7})
    assert session.profile_case.bit_depth == 4134.0  # not computed yet: the old profile still on screen
    (compute, apply), = app.pending
    view.background(compute, apply, blocking=True)
    assert session.profile_case is session.case and session.profile.md[-1] == pytest.approx(2687.7)
    assert "Static profile: the soft string from the bit to surface" in statuses, statuses
    assert profile_status(view.runner.status) == PROFILE_READY
    assert app.torque_drag.profile_live.pipe.data["td"] is session.profile  # the T&D tab draws it too


def test_cancel_keeps_the_previous_profile_and_compute_again_brings_the_new_one(app):
    view, session = app.profile, app.session
    before = session.profile
    assert session.update({"bit_depth": 2688.3})
    (compute, apply), = app.pending

    presses = []

    def pressed_cancel_meanwhile():  # the user presses Cancel while the soft string integrates (once)
        if not presses:
            presses.append(view.cancel())
        return compute()
    view.background(pressed_cancel_meanwhile, apply, blocking=True)
    assert session.profile is before and app.torque_drag.profile_live.pipe.data["td"] is before
    assert view.runner.status == "Run cancelled: previous results kept." and not view.runner.running
    assert view.again_button.visible
    assert view.compute_again(blocking=True)
    assert session.profile.md[-1] == pytest.approx(2688.3) and not view.again_button.visible


def test_the_newest_edit_wins_while_an_earlier_profile_computes(app):
    """A profile still computing when the next edit comes: the next waits, starts when the first has ended (the
    runner takes one job at a time), and is the one shown (the first one's apply drops its result: not the
    current case's)."""
    import time

    view, session = app.profile, app.session
    assert session.update({"bit_depth": 3003.1})
    assert session.update({"bit_depth": 2689.9})
    (c1, a1), (c2, a2) = app.pending
    first_done = []

    def second():
        assert first_done, "the second profile started before the first ended"
        return c2()

    def slow_first():
        view.background(second, a2)  # the second edit arrives while the first computes: it waits
        time.sleep(0.2)
        td = c1()
        first_done.append(True)
        return td
    view.background(slow_first, a1, blocking=True)
    assert view.runner.wait(30)  # the second, started when the first ended, in a thread of its own
    assert session.profile.md[-1] == pytest.approx(2689.9) and session.profile_case is session.case
    assert session.alert == ""


def test_the_torque_drag_tab_shows_the_profile_runner_progress_and_cancel(app):
    layout = app.torque_drag.__panel__()
    found = [w for w in layout.select(lambda o: getattr(o, "css_classes", None) and
                                      "detf-td-profile-status" in o.css_classes)]
    assert found and app.profile.cancel_button in layout.select(type(app.profile.cancel_button))
