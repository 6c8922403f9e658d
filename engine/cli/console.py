"""What the command line writes on stderr: one bounded line per message, progress, and what libraries said.

Every message that quotes user input goes through `one_line`, so a refused input is one printable line of at
most MAX_LINE characters (a newline or a terminal escape in a file name is written escaped, kilobytes are cut).
"""
from __future__ import annotations

import contextlib
import logging
import sys
import warnings

MAX_LINE = 300  # characters of one line on stderr: a message quotes the user's text, never kilobytes of it
MAX_LIBRARY_NOTES = 20  # library messages kept as notes (a damaged LAS file can log one per line)


def one_line(text, limit: int = MAX_LINE) -> str:
    """`text` as one printable line of at most `limit` characters: control characters (a newline, a carriage
    return or a terminal escape in the user's text) written escaped, a longer text cut, ending in '…'."""
    raw = str(text)
    # Only the head is looked at: a 20 000-character message costs no more than a short one.
    shown = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in raw[:limit])
    if len(raw) > limit or len(shown) > limit:
        return shown[:limit - 1] + "…"
    return shown


def say(text) -> None:
    """Print one bounded line (`one_line`) on stderr."""
    print(one_line(text), file=sys.stderr, flush=True)


class _NoteHandler(logging.Handler):
    """Keeps a library's log records (WARNING and up) as note texts instead of printing them."""

    def __init__(self, notes: list):
        super().__init__(logging.WARNING)
        self.notes = notes

    def emit(self, record):
        self.notes.append(f"{record.name.split('.')[0]}: {record.getMessage()}")


@contextlib.contextmanager
def library_messages():
    """Collect what libraries would print on stderr while a command runs -- Python warnings (numpy's
    RuntimeWarning, pandas, openpyxl) and lasio's log records ('Could not convert curve #1 ...') -- as a list
    of notes: a refused input then gives one line on stderr, and a good one keeps them among its JSON notes.
    The list is filled when the block ends without an error (deduplicated, each cut to 200 characters, at most
    MAX_LIBRARY_NOTES)."""
    notes: list[str] = []
    raw: list[str] = []
    handler = _NoteHandler(raw)
    lasio_log = logging.getLogger("lasio")
    propagate = lasio_log.propagate
    lasio_log.addHandler(handler)
    lasio_log.propagate = False  # lasio has no handler of its own: Python's last resort would print it
    try:
        # record=True replaces the module-wide warning printer, so warnings of the sweep's worker threads are
        # caught too; the filters stay as they are (an ignored warning stays ignored).
        with warnings.catch_warnings(record=True) as caught:
            yield notes
        raw.extend(f"{w.category.__name__}: {w.message}" for w in caught)
        kept = list(dict.fromkeys(one_line(n, 200) for n in raw))
        notes.extend(kept[:MAX_LIBRARY_NOTES])
        if len(kept) > MAX_LIBRARY_NOTES:
            notes.append(f"{len(kept) - MAX_LIBRARY_NOTES} more library messages not shown")
    finally:
        lasio_log.removeHandler(handler)
        lasio_log.propagate = propagate


def progress_printer(label):
    """Progress on stderr: one line redrawn with a carriage return on a terminal; to a file or a pipe, a
    plain line every 10 % (a log must not fill with carriage returns)."""
    if not sys.stderr.isatty():
        shown = [-1]

        def line(fraction):
            tenth = int(fraction * 10 + 1e-9)
            if tenth > shown[0]:
                shown[0] = tenth
                print(f"{label}: {tenth * 10:3d} %", file=sys.stderr, flush=True)
        line.tty = False
        return line

    def show(fraction):
        print(f"\r{label}: {fraction * 100:5.1f} %", end="", file=sys.stderr, flush=True)
    show.tty = True
    return show


def end_progress(show) -> None:
    """The run is done: show 100 % (an accuracy-controlled run's length is only known at its end, so its
    progress stops short of it) and close a terminal progress line."""
    show(1.0)
    if getattr(show, "tty", True):
        print(file=sys.stderr)


def run_progress(done, total, what):
    """Progress of a batch of runs: done/total in simulated seconds (study.detf_runs), one line per run."""
    print(f"{what}: {done:.1f}/{total:.1f} s simulated", file=sys.stderr, flush=True)
