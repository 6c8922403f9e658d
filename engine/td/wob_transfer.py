"""Slack-off WOB transfer and lock-up: how much of the weight slacked off at surface reaches the bit.

The slack-off hookload H(WOB) of the soft string (with buckling and helical contact as the case says) falls
as the WOB rises. The surface weight slacked off is S = H(0) − H(WOB), H(0) the off-bottom slack-off
hookload. The WOB-transfer curve is WOB against S; its slope dWOB/dS is 1 in a straight hole, whatever the
friction (the wall contact there is the weight's alone, w_b sin(inc), and does not grow with the compression:
1.0 at 45° and μ 0.3). Only what makes the contact grow with the compression lowers it: curvature (T κ) and
Mitchell's helical contact. Lock-up is where more slack-off no longer raises the WOB (dWOB/dS → 0): with Mitchell's
helical contact the compression obeys F' ∝ F² in the buckled part and runs away (S → ∞ at a finite WOB).
The rig also cannot slack off more than the whole hookload (H ≥ 0: the surface cannot push), so the highest
reachable WOB is where H = 0 or the string locks up, whichever comes first.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine import study
from engine.case import Case

BISECTION_TOLERANCE = 10.0  # N of WOB: far below a WOB reading's resolution (~1 kN)


@dataclass(frozen=True, eq=False)
class Transfer:
    """WOB transfer of a case in slack-off. Forces in N.

    wob, hookload, slackoff: the curve (slackoff = H(0) − hookload); wob_max: the highest reachable WOB and
    max_reason why ("hookload reaches zero" or "lock-up at MD … m"); target: the case's WOB; lockup: the target
    is beyond wob_max; efficiency: dWOB/dS at the target (NaN when locked)."""

    wob: np.ndarray
    hookload: np.ndarray
    slackoff: np.ndarray
    wob_max: float
    max_reason: str
    target: float
    lockup: bool
    efficiency: float


def _hookload(case, wob):
    td = study.torque_drag(case, "slackoff", wob=wob)
    return td, (not td.locked and td.hookload >= 0.0)


def reachable_wob(case: Case, upper: float | None = None) -> tuple[float, str]:
    """Highest WOB (N) the rig can put on the bit by slacking off, and why not more (bisection on WOB; H is
    monotone in WOB). `upper` bounds the search (default: the string's buoyed weight, which no WOB exceeds)."""
    td0, ok = _hookload(case, 0.0)
    if not ok:
        return 0.0, "lock-up off bottom" if td0.locked else "hookload below zero off bottom"
    hi = upper if upper is not None else max(float(td0.cum_gravity[-1]), case.drilling.wob) * 1.5
    td, ok = _hookload(case, hi)
    if ok:
        return hi, f"search limit {hi / 1e3:.0f} kN"
    lo = 0.0
    while hi - lo > BISECTION_TOLERANCE:
        mid = 0.5 * (lo + hi)
        t, ok = _hookload(case, mid)
        if ok:
            lo = mid
        else:
            hi, td = mid, t
    reason = f"lock-up at MD {td.lockup_md:.0f} m" if td.locked else "hookload reaches zero"
    return lo, reason


def wob_transfer(case: Case, points: int = 41) -> Transfer:
    """The slack-off WOB-transfer curve of `case` from 0 to the highest reachable WOB, and the lock-up check
    of the case's target WOB."""
    target = case.drilling.wob
    wob_max, reason = reachable_wob(case)
    wobs = np.unique(np.concatenate([np.linspace(0.0, wob_max, points), [min(target, wob_max)]]))
    hook = np.array([study.torque_drag(case, "slackoff", wob=w).hookload for w in wobs])
    keep = np.isfinite(hook)  # off-bottom lock-up leaves no curve at all
    wobs, hook = wobs[keep], hook[keep]
    lockup = bool(target > wob_max)
    efficiency = float("nan")
    if not lockup:
        dw = max(1e3, 1e-3 * target)
        lo, hi = max(0.0, target - dw), min(wob_max, target + dw)
        h_lo = study.torque_drag(case, "slackoff", wob=lo).hookload
        h_hi = study.torque_drag(case, "slackoff", wob=hi).hookload
        efficiency = float((hi - lo) / (h_lo - h_hi)) if h_lo > h_hi else float("nan")
    return Transfer(wob=wobs, hookload=hook, slackoff=hook[0] - hook if len(hook) else hook, wob_max=float(wob_max), max_reason=reason,
                    target=float(target), lockup=lockup, efficiency=efficiency)
