"""The session's model: the current case, the unit system, the results, and the messages for the user.

No widgets here (a test drives it directly). Every input in the app edits the case through
`Session.update`, which validates the new case with the engine (and lays out the string) before accepting
it: a bad value leaves the previous case in place, sets `alert` to the engine's message and keeps the
engine's InputError in `refused` (its `key` says which input it was about).
Values are SI, as in the engine; the views convert to display units (`dashboard.units`).

This module is long because it is the session's whole model, which every view shares: the case with its
selected tool (a case with several tools is edited one tool at a time, `key_for`), the results and whether they
are stale, the messages, and the reading of an opened case.
"""
from __future__ import annotations

import json
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np
import param

from dashboard import tools
from dashboard import units as U
from dashboard.quantities import PLAUSIBLE, QUANTITIES, SWEEPABLE  # noqa: F401  (the views import them from here)
from dashboard.sentences import for_driller, recommended_words, shown_value
from engine import study
from engine.case import BIT_DEPTH_BOUNDS, SCHEMA, Case, canonical_json, load_case, parse_case, parse_study
from engine.case.schema import OPTIONAL_SECTIONS
from engine.errors import InputError
from engine.wording import number

REPO = Path(__file__).resolve().parent.parent
STUDY_CASE = REPO / "data" / "cases" / "study.json"
STUDY_TWO_TOOLS = REPO / "data" / "cases" / "study_two_tools.json"  # the study's tool repeated (README)
EXTENSION_WARNING_M = 100.0  # bit this far below the last survey station: a yellow warning, not a success
EXTENSION_OFFER_M = 1.0  # bit this far below the last station: the station is offered as the bit depth

# Case keys the static profile does not depend on: an edit of one of them reuses the profile.
NOT_IN_PROFILE = {"name": None, "description": None, "study": None, "numerics": None,
                  "oscillator": ("force_amplitude", "frequency", "shock_tool_stiffness", "force_model"),
                  "drilling": ("rop_ref", "wob_ref", "wob_threshold"),
                  "mud": ("plastic_viscosity", "yield_point", "flow_rate")}


# ... except these numerics, which the soft string reads.
NUMERICS_IN_PROFILE = ("helical_contact",)


def profile_key(case: Case) -> str:
    """What the static slack-off profile depends on (survey, bit depth, hole, string, tool geometry and
    placement, mud density, target WOB, the helical-contact option, and the tool's mean pump-open force, which
    the flow rate, the mud and the tool's hydraulics set), as a key."""
    doc = {}
    for k, v in case.document.items():
        drop = NOT_IN_PROFILE.get(k, ())
        if drop is None:
            continue
        doc[k] = {kk: vv for kk, vv in v.items() if kk not in drop} if drop else v
    if "oscillators" in doc:  # several tools: each item as the one tool's block
        doc["oscillators"] = [{kk: vv for kk, vv in item.items() if kk not in NOT_IN_PROFILE["oscillator"]}
                              for item in doc["oscillators"]]
    doc["numerics"] = {k: v for k, v in (case.document.get("numerics") or {}).items() if k in NUMERICS_IN_PROFILE}
    doc["pump_open_force_N"] = [t.pump_open_force for t in case.tools]
    return canonical_json(doc)


class _ProfileCache:
    """A small process-wide LRU of static profiles (profile_key -> TorqueDrag), shared by all sessions."""

    def __init__(self, size: int = 32):
        self._data, self._size, self._lock = OrderedDict(), size, threading.Lock()

    def get(self, key):
        with self._lock:
            if key in self._data:
                self._data.move_to_end(key)
            return self._data.get(key)

    def put(self, key, value):
        with self._lock:
            self._data[key] = value
            while len(self._data) > self._size:
                self._data.popitem(last=False)


PROFILES = _ProfileCache()


def _profile(case: Case, key: str):
    td = study.torque_drag(case)
    PROFILES.put(key, td)
    return td


def schema_entry(key: str):
    """(dimension, default, bounds) of a case key in the engine's schema."""
    if key == "bit_depth":
        return "length", None, BIT_DEPTH_BOUNDS
    section, name = key.split(".")
    return SCHEMA[section][name]


def value_of(case: Case, key: str):
    """The SI value (or choice) of a dotted key in the case's normalised document."""
    node = case.document
    try:
        for part in key.split("."):
            node = node[int(part)] if isinstance(node, list) else node[part]
    except (KeyError, IndexError):
        # The document keeps only what the user gave; a tool value from the catalogue, the defaults or the
        # hydraulics (frequency and force from the flow rate) is read from the resolved oscillator (of the list:
        # `oscillators.<i>.<x>`, tool i's).
        section, _, name = key.partition(".")
        i, attr = tools.index_of(key), tools.form_key(key)[len(tools.PREFIX):]
        if i is not None and i < len(case.oscillators) and hasattr(case.oscillators[i], attr):
            return getattr(case.oscillators[i], attr)
        if section == "oscillator" and getattr(case, "oscillator", None) is not None and hasattr(case.oscillator, name):
            return getattr(case.oscillator, name)
        if section in OPTIONAL_SECTIONS and name in SCHEMA[section]:
            return SCHEMA[section][name][1]  # an optional section's key the case does not give: its default
        raise
    return node


class Session(param.Parameterized):
    """One browser session's case, unit system and results."""

    case = param.ClassSelector(class_=Case, doc="The validated case; edited only through update().")
    units = param.Selector(default="si", objects=["si", "field"], doc="Unit system of the display.")
    trajectory = param.Parameter(default=None, doc="Minimum-curvature trajectory of the case's survey.")
    profile = param.Parameter(default=None, doc="Static slack-off torque & drag of the case (TorqueDrag).")
    profile_case = param.ClassSelector(class_=Case, default=None,
                                       doc="The case `profile` was computed for (a new one may be on its way).")
    vs_azimuth = param.Number(default=None, allow_None=True, bounds=(0, 360),
                              doc="Vertical-section azimuth (degrees); None: towards the bit.")
    survey_source = param.String(default="", doc="Where the survey came from (file name or case).")
    survey_notes = param.List(default=[], doc="What the survey reader detected, assumed or converted.")
    alert = param.String(default="", doc="Last message for the user (an error keeps the previous state).")
    alert_kind = param.Selector(default="info", objects=["info", "success", "warning", "danger"])
    study_setup = param.Dict(default=None, allow_None=True,
                             doc="The `study` block of the last opened case (sweep set-up, SI), for the settings.")
    suggested_bit_depth = param.Number(default=None, allow_None=True,
                                       doc="MD of the last survey station (m) when the bit is below it, else None.")
    case_changed = param.Event(doc="Fired when the well changes (a case opened, the study case restored, a new "
                                   "survey), after the session has dropped the old well's results and messages: "
                                   "each view drops what it keeps of the old well (fits, measured points, "
                                   "upload boxes, messages).")
    name_typed = param.Boolean(default=False, doc="The user named the case (typed, or it came with an opened "
                                                  "case): a new survey does not rename it then.")
    tool = param.Integer(default=0, bounds=(0, None),
                         doc="The tool the Oscillator tab edits: its index in the case's `oscillators` list (file "
                             "order); 0 for a case with one tool. The forms' `oscillator.<x>` keys edit it "
                             "(`key_for`).")

    detf = param.Parameter(default=None, doc="study.Detf at the current placement (tool vs baseline).")
    placement = param.Parameter(default=None, doc="study.Sweep of DETF versus distance from bit.")
    sweep = param.Parameter(default=None, doc="study.Sweep over another parameter.")
    shares = param.Parameter(default=None, doc="study.ToolShares: what each tool of a set adds (None: one tool, "
                                               "or not run).")
    result_cases = param.Dict(default={}, doc="Result name -> the Case it was computed for.")

    def __init__(self, case: Case | None = None, **params):
        case = load_case(STUDY_CASE) if case is None else case
        super().__init__(case=case, **params)
        # background(compute, apply): run compute() off the event loop, then apply(result) on it. Set by the
        # app when it is served; None (tests, notebooks): everything is computed at once.
        self.background = None
        # The engine's refusal of the last edit (update, set_string), None if it was accepted: its `key` and `row`
        # say which input, so a view points at it without reading the message.
        self.refused: InputError | None = None
        self.survey_source, self.survey_notes = _provenance(case, "study case (reconstructed profile)")
        self.param.update(suggested_bit_depth=self._suggestion(case), **self._derive(case))

    # ---------------------------------------------------------------- editing the case
    def _derive(self, case: Case, defer: bool = False) -> dict:
        """Trajectory and static profile of `case` (parse_case has validated the layout). The trajectory is
        kept (same object: its views do not redraw) when survey and bit depth are unchanged; the profile is
        taken from the process-wide cache when only values it does not depend on changed. With `defer` and
        a `background` runner, a new profile is computed off the event loop (≈ 2 s) and published later."""
        out = {}
        old = self.case
        if not (self.trajectory is not None and old is not None and old.bit_depth == case.bit_depth
                and old.document["survey"] == case.document["survey"]):
            out["trajectory"] = study.trajectory_of(case)
        key = profile_key(case)
        td = PROFILES.get(key)
        if td is None and defer and self.background is not None:
            self.background(lambda: _profile(case, key), lambda td: self._publish_profile(td, case, key))
            return out
        td = td if td is not None else _profile(case, key)
        if td is not self.profile:  # param fires on every set, even of the same object: views redraw for nothing
            out["profile"] = td
        out["profile_case"] = case
        return out

    def _publish_profile(self, td, case: Case, key: str) -> None:
        """A profile computed in the background: shown only if it still belongs to the current case (a
        later edit's profile is never overwritten by an earlier, slower one)."""
        if profile_key(self.case) == key:
            self.param.update(profile=td, profile_case=case)

    def _accept(self, case: Case, tool: int | None = None) -> None:
        # One update: a view watching `profile` (or `case`) sees the new case with its own profile and
        # trajectory, never the new profile beside the previous case (the oscillator marker lagged an edit);
        # nor the selected tool's index beside a case without it (`tool`: the new selection, if it changes).
        derived = self._derive(case, defer=True)
        if tool is not None:
            derived["tool"] = tool
        self.param.update(case=case, suggested_bit_depth=self._suggestion(case), **derived)

    @staticmethod
    def _suggestion(case: Case):
        """The last survey station's MD when the bit is extended below it (else None): offered as the bit depth."""
        last = float(case.survey.md[-1])
        return last if case.bit_depth - last > EXTENSION_OFFER_M else None

    def use_last_station_as_bit_depth(self) -> bool:
        """The one-click answer to an extended survey: the bit at the last survey station."""
        if self.suggested_bit_depth is None:
            return False
        return self.update({"bit_depth": self.suggested_bit_depth})

    def _change_well(self, case: Case, source: str, notes: list) -> None:
        """Another well (a case opened, the study case restored, a new survey): nothing of the old one stays.
        The results, the message and a run's refusal go here; `case_changed` tells the views to drop theirs.
        The caller says what happened afterwards (its message must not be cleared by a view)."""
        self.refused = None
        self._accept(case)
        self.param.update(detf=None, placement=None, sweep=None, shares=None, result_cases={}, alert="",
                          alert_kind="info", survey_source=source, survey_notes=list(notes), tool=0)
        self.param.trigger("case_changed")

    def reset_to_study(self, path: Path = STUDY_CASE) -> None:
        """Back to a shipped study case: the study case, as at the start of a session, or its two-tool form
        (`STUDY_TWO_TOOLS`). Read from the server's own data (an uploaded case may not name a file)."""
        case = load_case(path)
        self.name_typed = False
        self._change_well(case, *_provenance(case, "study case (reconstructed profile)"))
        self.notify("info", f"Study case restored: {case.name}.")

    # ---------------------------------------------------------------- the selected tool (several tools)
    def key_for(self, key: str) -> str:
        """The case key an input's key edits: `oscillator.<x>` is the selected tool's (`oscillators.<i>.<x>`
        in a case with a list, `tools.case_key`); every other key as it is. The one seam between the forms
        (keyed as QUANTITIES) and a case with several tools."""
        return tools.case_key(self.case, key, self.selected)

    @property
    def selected(self) -> int:
        """The selected tool's index, within the case's tools (0 for one tool or none)."""
        return max(0, min(self.tool, tools.count(self.case) - 1))

    def value(self, key: str):
        """The SI value of input `key` (of the selected tool, for a tool input) in the current case."""
        return value_of(self.case, self.key_for(key))

    def tool_item(self) -> dict:
        """The case document's record of the selected tool (what the case gives for it)."""
        return tools.item(self.case, self.selected)

    def tool_settings(self):
        """What the selected tool runs with (engine ToolSettings), None without a tool."""
        return self.case.tools[self.selected] if self.case.tools else None

    def select_tool(self, i: int) -> None:
        """Edit tool `i` (its index in the case's list) on the Oscillator tab."""
        self.tool = max(0, min(int(i), max(tools.count(self.case) - 1, 0)))

    def add_tool(self) -> bool:
        """A copy of the selected tool a quarter wavelength above it (`tools.with_tool_added`), selected; a one-
        tool case becomes a list of two. False, with a message, if it does not fit."""
        if self.case.oscillator is None:
            self.notify("danger", "Not added: the case has no tool to copy.")
            return False
        from engine.case.schema import MAX_TOOLS

        if tools.count(self.case) >= MAX_TOOLS:  # each tool adds a run to a DETF: the case's limit
            self.notify("warning", f"Not added: a case takes at most {MAX_TOOLS} tools.")
            return False
        src, one = self.selected, tools.count(self.case) == 1
        before = self.case.oscillators[src].distance_from_bit
        doc, new, distance = tools.with_tool_added(self.case, src)
        if not self._set_document(doc, "New tool", tool=new):
            return False
        u = self.units
        self.notify("success", f"Added {tools.word(new)}: a copy of {'the tool' if one else tools.word(src)} a "
                               f"quarter wavelength above it, {U.shown(distance, 'length', u)} from the bit (it is "
                               f"at {U.shown(before, 'length', u)}). Press Run for the set's DETF and what each "
                               "tool adds.")
        return True

    def remove_tool(self) -> bool:
        """Take the selected tool out (the pipe it replaced back in place); one tool left is the one-tool case
        again. The last tool stays (the dashboard places a tool)."""
        n = tools.count(self.case)
        if n < 2:
            self.notify("warning", "Not removed: the case has one tool, and the dashboard places a tool.")
            return False
        gone = self.selected
        if not self._set_document(tools.with_tool_removed(self.case, gone), "Tool removal", tool=min(gone, n - 2)):
            return False
        self.notify("success", f"Removed {tools.word(gone)}: "
                               + (f"{n - 1} tools left." if n > 2 else "one tool left."))
        return True

    def update(self, changes: dict) -> bool:
        """Apply {dotted key: SI value}; a tool input's key (`oscillator.<x>`) edits the selected tool
        (`key_for`). On bad input keep the case, set `alert`, return False. A new name counts as typed by the
        user (a new survey keeps it)."""
        asked, changes = changes, {self.key_for(k): v for k, v in changes.items()}
        try:
            case = self.case.with_values(changes)
            self._accept(case)
        except InputError as exc:
            self.refused = exc
            self.notify("danger", f"Not applied: {exc}")
            return False
        if "name" in changes:
            self.name_typed = True
        self.refused = None
        self.alert = ""
        self._warn_placement()
        self._warn_plausible(asked)
        return True

    def _warn_plausible(self, changes: dict) -> None:
        """A yellow note for an accepted value outside what a driller expects (PLAUSIBLE), in display units."""
        for key in changes:
            if key not in PLAUSIBLE:
                continue
            lo, hi = PLAUSIBLE[key]
            v = self.value(key)
            if (lo is None or v >= lo) and (hi is None or v <= hi):
                continue
            text, dim, _ = QUANTITIES[key]
            text = self._tool_prefix(key) + text
            u = U.label(dim, self.units)
            shown = lambda x: f"{U.fmt_number(U.to_display(x, dim, self.units), 4)} {u}".strip()  # noqa: E731
            self.notify("warning", f"{text} {shown(v)} is outside the usual {shown(lo)} to {shown(hi)}: accepted, "
                                   "but check the value (a typical range, not a limit of the model).")

    def _tool_prefix(self, key: str) -> str:
        """'Tool 2: ' before a tool input's label in a case with several tools, else ''."""
        return f"Tool {self.selected + 1}: " if key.startswith(tools.PREFIX) and tools.count(self.case) > 1 else ""

    def _warn_placement(self) -> None:
        """A yellow note when a tool sits inside the MWD limit (accepted, but advised against)."""
        from engine.well.mwd import placement_limit

        limit = placement_limit(self.case)[0]  # mwd.placement_limit, default 75 m (typical)
        u = U.label("length", self.units)
        for i, osc in enumerate(self.case.oscillators):
            d = osc.distance_from_bit
            if d < limit:
                who = f"Tool {i + 1}: d" if tools.count(self.case) > 1 else "D"
                self.notify("warning", f"{who}istance from bit {U.to_display(d, 'length', self.units):.4g} {u} is "
                                       f"inside the {U.to_display(limit, 'length', self.units):.4g} {u} MWD limit: "
                                       "accepted, but the tool may disturb the MWD readings.")
                return

    def set_string(self, components: list[dict]) -> bool:
        """Replace the string (component records from the bit up, SI numbers)."""
        doc = dict(self.case.document, string=components)
        return self._set_document(doc, "String")

    def _set_document(self, doc: dict, what: str, base_dir=None, tool: int | None = None) -> bool:
        self.refused = None
        try:
            case = parse_case(doc, base_dir=base_dir)
            self._accept(case, tool)
        except InputError as exc:
            self.refused = exc
            self.notify("danger", f"{what} not applied: {exc}")
            return False
        except (RecursionError, ValueError, TypeError, OverflowError) as exc:  # a hostile document
            self.notify("danger", f"{what} not applied: the document is malformed ({exc.__class__.__name__})")
            return False
        self.alert = ""
        return True

    def upload_survey(self, data: bytes, filename: str, md_unit: str | None = None, table=None) -> bool:
        """Read an uploaded survey export; on success it replaces the case's survey (bit depth kept).
        `table`: the file already read (`read_survey`, in a worker thread)."""
        from engine.readers.surveys import read_survey

        from dashboard.text import quote

        filename = quote(filename, 80)
        try:
            table = read_survey(data, filename=filename, md_unit=md_unit) if table is None else table
            survey = {"stations": np.column_stack([table.md, table.inc, table.azi]).tolist(), "source": filename,
                      "notes": list(table.notes)}
            # The old description was the old well's: the new one says where the survey came from.
            doc = dict(self.case.document, survey=survey,
                       description=f"Survey {filename} ({len(table.md)} stations); the rest of the case as edited.")
            renamed = not self.name_typed
            if renamed:  # named after each new survey until the user types a name
                doc["name"] = Path(filename).stem.strip() or "uploaded survey"
            case = parse_case(doc)
            self._change_well(case, filename, list(table.notes))
        except InputError as exc:
            self.notify("danger", f"Survey {filename!r} refused, previous trajectory kept: {exc}")
            return False
        traj_notes = [n for n in self.trajectory.notes if n not in table.notes and "below the last survey" not in n]
        lu = U.label("length", self.units)
        last = float(table.md[-1])
        extension = self.case.bit_depth - last
        text = (f"Survey {filename!r} loaded: {len(table.md)} stations to MD "
                f"{U.to_display(last, 'length', self.units):,.1f} {lu}."
                + (f" Case named {self.case.name!r} (type the well's name on this tab)." if renamed else ""))
        if extension > EXTENSION_OFFER_M:
            kind = "warning" if extension > EXTENSION_WARNING_M else "info"
            below = number(U.to_display(extension, 'length', self.units), 0 if extension >= 10 else 1)
            self.notify(kind, text + f" The bit (MD {U.to_display(self.case.bit_depth, 'length', self.units):,.1f} "
                                     f"{lu}) is {below} {lu} below the last station: the trajectory is extended "
                                     "that far along the last station's inclination and azimuth (a straight line, "
                                     "no survey there). Use the last station as the bit depth, or type the bit "
                                     "depth.")
            return True
        self.notify("success", text + "".join(f" {n}." for n in traj_notes))
        return True

    def load_case_bytes(self, data: bytes, filename: str, read=None) -> bool:
        """Open a case file (the engine's JSON). Its survey must be inline: a survey 'file' is refused (an
        uploaded case must not read the server's files). Its `study` block (the sweep set-up) goes to
        `study_setup` for the sweep settings, not into the session's case: the case's content hash, and so the
        result cache, depends on what is simulated only. `read`: what `read_case_upload(data, filename)`
        returned or raised, already made in a worker thread (a large case must not hold the event loop)."""
        from dashboard.text import quote

        filename = quote(filename, 80)
        try:
            if read is None:
                read = read_case_upload(data, filename)
            elif isinstance(read, Exception):
                raise read
            case, setup = read
            source, notes = _provenance(case, f"case {filename}")
            # A name the case came with is the user's, unless it is its survey file's (the next survey renames).
            typed = case.name != Path(case.document["survey"].get("source", "")).stem
            self._change_well(case, source, notes)
            self.name_typed = typed
        except InputError as exc:
            self.notify("danger", f"Case {filename!r} not opened: {exc}")
            return False
        except (RecursionError, ValueError, TypeError, OverflowError) as exc:  # a hostile document
            self.notify("danger", f"Case {filename!r} not opened: the document is malformed "
                                  f"({exc.__class__.__name__})")
            return False
        except TimeoutError:
            self.notify("danger", f"Case {filename!r} not opened: reading it took too long")
            return False
        self.study_setup = setup
        self.notify("success", f"Case {filename!r} opened: {self.case.name}")
        return True

    def case_bytes(self, study_block: dict | None = None) -> bytes:
        """The case as the engine's JSON case file (what save_case writes), with the sweep set-up as its
        `study` block if given."""
        doc = dict(self.case.document)
        if study_block:
            doc["study"] = parse_study(study_block)
        return (json.dumps(doc, indent=2) + "\n").encode()

    def notify(self, kind: str, text: str) -> None:
        """Show `text` to the user, in the driller's words (no internal key or exception names)."""
        self.param.update(alert_kind=kind, alert=for_driller(text))

    def apply_recommended(self) -> bool:
        """Move the tool to the placement sweep's recommendation, snapped to the nearest connection (the tool
        goes in at a connection: joints counted from the component below it). False, with a message, if there
        is no recommendation or the tool cannot sit there."""
        rec = None if self.placement is None else self.placement.recommendation
        if not rec:
            self.notify("warning", "No recommendation yet: press Run (the placement sweep gives one).")
            return False
        words = recommended_words(self.case, rec, self.units)
        if words is None:
            self.notify("danger", "The recommended placement does not fit this string: set the distance by hand.")
            return False
        # The recommendation is the lowest tool's (the placement sweep moves it): that tool moves, whichever
        # is selected.
        if not self.update({tools.run_key(self.case, "oscillator.distance_from_bit"): words["snapped_m"]}):
            return False
        self.notify("success", f"Tool moved to the recommended placement, at the nearest connection: "
                               f"{words['snapped']['text']}. Press Run for the WOB comparison there.")
        return True

    # ---------------------------------------------------------------- results
    def set_result(self, name: str, value, case: Case) -> None:
        """Store a result ('detf', 'placement' or 'sweep') computed for `case`."""
        self.result_cases = dict(self.result_cases, **{name: case})
        setattr(self, name, value)

    def set_results(self, results: dict, case: Case) -> None:
        """Store several results computed for `case` in one update (the views redraw once, as a set). A new WOB
        comparison without what each tool adds (one tool) drops the shares of an earlier set: they are not this
        run's, and would call it stale."""
        cases = dict(self.result_cases, **{n: case for n in results})
        if "detf" in results and "shares" not in results and "shares" in cases:
            del cases["shares"]
            results = dict(results, shares=None)
        self.param.update(result_cases=cases, **results)

    def is_stale(self, name: str) -> bool:
        """True if the result was computed for inputs other than the current ones (its name, description and
        where the survey came from do not count)."""
        c = self.result_cases.get(name)
        if c is None:
            return False
        # A sweep holds for any value of the key it varies (the placement sweep for any tool position; with
        # several tools, the lowest tool's, which it moves).
        varied = getattr(getattr(self, name, None), "key", None)
        return (simulated_key(c, ignore=varied and tools.run_key(c, varied))
                != simulated_key(self.case, ignore=varied and tools.run_key(self.case, varied)))

    def stale_changes(self, names=("detf", "placement", "sweep", "shares")) -> list[str]:
        """What differs between the current inputs and those of the results `names` (the first stale one), in
        the driller's words and the display units: ['Slide WOB (target) 13.49 → 16 klbf', 'the survey'];
        [] if none is stale."""
        stale = next((n for n in names if self.is_stale(n)), None)
        if stale is None:
            return []
        old, varied = self.result_cases[stale], getattr(getattr(self, stale), "key", None)
        out = []
        n_old, n_new = tools.count(old), tools.count(self.case)
        if n_old != n_new:
            out.append(f"the tools ({n_old} → {n_new})")
        for key, (text, dim, _) in QUANTITIES.items():
            # A tool input: once per tool (with several, named 'Tool 2: Distance from bit'); the varied key is
            # the lowest tool's.
            per_tool = key.startswith(tools.PREFIX) and n_old == n_new
            for i in range(n_new if per_tool else 1):
                ka, kb = (tools.case_key(old, key, i), tools.case_key(self.case, key, i)) if per_tool else (key, key)
                if varied is not None and kb == tools.run_key(self.case, varied):
                    continue
                try:
                    a, b = value_of(old, ka), value_of(self.case, kb)
                except (KeyError, IndexError, TypeError):
                    continue
                if a != b:
                    who = f"Tool {i + 1}: " if per_tool and n_new > 1 else ""
                    out.append(f"{who}{text} {shown_value(a, dim, self.units, key)} → "
                               f"{shown_value(b, dim, self.units, key)}")
        for part, words in (("survey", "the survey"), ("string", "the string")):
            if simulated_key(old, part) != simulated_key(self.case, part):
                out.append(words)
        return out or ["other inputs"]


def simulated_key(case: Case, part: str | None = None, ignore: str | None = None) -> str:
    """What a run of `case` depends on (its document without the name, the description and the survey's
    source and notes), or of one `part` of it, as a key; `ignore`: a dotted key left out too (what a sweep
    varies)."""
    doc = {k: v for k, v in case.document.items() if k not in ("name", "description")}
    if "survey" in doc:
        doc["survey"] = {"stations": doc["survey"].get("stations")}
    if ignore and "." in ignore:
        section, name = ignore.split(".", 1)
        if isinstance(doc.get(section), dict):
            doc[section] = {k: v for k, v in doc[section].items() if k != name}
        elif isinstance(doc.get(section), list) and tools.index_of(ignore) is not None:  # oscillators.<i>.<x>
            i, name = tools.index_of(ignore), name.split(".", 1)[1]
            doc[section] = [{k: v for k, v in item.items() if k != name} if j == i else item
                            for j, item in enumerate(doc[section])]
    return canonical_json(doc if part is None else doc.get(part))


def _provenance(case: Case, fallback: str) -> tuple[str, list]:
    """(where the case's survey came from, what its reader found): as the case keeps them, else `fallback`
    and the case's survey notes."""
    survey = case.document.get("survey", {})
    notes = survey.get("notes")
    if notes is None:
        notes = [n for n in case.notes if "survey" in n or "column" in n or "MD unit" in n]
    return survey.get("source") or fallback, list(notes)


def read_case_upload(data: bytes, filename: str):
    """An uploaded case file read and checked, touching no session: (Case, study set-up or None), or
    InputError saying why it is not opened (no JSON, no tool, a bad study block, a bad case).
    Safe to run in a worker thread; `Session.load_case_bytes` applies it."""
    from engine.case import NO_FILES, case_json

    try:
        doc = case_json(data, filename)
    except InputError as exc:
        reason = str(exc).split(": ", 1)[-1]  # without the "case file NAME: " prefix
        raise InputError(f"not a JSON case file ({reason})") from None
    setup = None
    if isinstance(doc, dict):
        # One tool (`oscillator`) or several (`oscillators`, edited one at a time on the Oscillator tab).
        if "oscillator" not in doc and "oscillators" not in doc:
            raise InputError("it has no oscillator block, and the dashboard places a tool (the command line runs "
                             "`detf td` on it).")
        doc = dict(doc)
        raw = doc.pop("study", None)
        if isinstance(raw, dict) and "detf_basis" in raw:
            doc["study"] = {"detf_basis": raw["detf_basis"]}  # changes the tool run: stays in the case
        if raw is not None:
            setup = parse_study(raw)
    return parse_case(doc, base_dir=NO_FILES), setup
