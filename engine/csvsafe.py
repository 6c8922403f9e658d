"""CSV files that a spreadsheet opens as data, never as formulas (CSV injection).

Excel, LibreOffice and Google Sheets run a cell that starts with ``=``, ``+``, ``-`` or ``@`` as a formula
(``=HYPERLINK(...)`` links out, ``=cmd|...`` asked old Excel to start a program), and a leading tab or carriage
return hides such a start from a quick look. A case's component names and kinds are the user's text and
end up in exported tables, so every CSV this project writes goes through `to_csv` here: a text cell that
starts with one of those characters gets a single quote in front (OWASP's "CSV Injection" guidance), which
the spreadsheet shows as text. Numbers are left alone: a negative number is written as a number (``-60000.0``)
and read back as one; only text that merely looks like a formula changes.
"""
from __future__ import annotations

import pandas as pd

FORMULA_START = ("=", "+", "-", "@", "\t", "\r")  # OWASP's list of characters that start a formula


def neutralise(value):
    """`value` with a single quote in front if it is text that starts like a formula; anything else as is
    (numbers, booleans, None)."""
    if isinstance(value, str) and value.startswith(FORMULA_START):
        return "'" + value
    return value


def safe_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """A copy of `frame` whose text cells and column names are neutralised (`neutralise`); numeric columns
    are not touched, so their values and dtypes stay as they were."""
    out = frame.copy()
    for column in out.columns:
        if out[column].dtype == object or pd.api.types.is_string_dtype(out[column].dtype):
            out[column] = out[column].map(neutralise)
    out.columns = [neutralise(c) for c in out.columns]
    return out


def _has_carriage_return(frame: pd.DataFrame) -> bool:
    texts = [c for c in frame.columns if isinstance(c, str)]
    for column in frame.columns:
        if frame[column].dtype == object or pd.api.types.is_string_dtype(frame[column].dtype):
            texts.extend(v for v in frame[column] if isinstance(v, str))
    return any("\r" in t for t in texts)


def to_csv(frame: pd.DataFrame, path=None) -> str | None:
    """Write `frame` as CSV (no index) to `path`, or return the text when `path` is None, with formula-like
    text cells neutralised (see the module docstring)."""
    safe = safe_frame(frame)
    # Python 3.11's csv writer quotes a field holding a carriage return only if the line terminator holds one:
    # with pandas' "\n" such a field is written bare and splits its row in a spreadsheet. A table with one
    # (only hostile text has it) is written with RFC 4180's "\r\n" line ends, so that field is quoted; every
    # other table keeps pandas' default.
    return safe.to_csv(path, index=False, lineterminator="\r\n" if _has_carriage_return(safe) else None)
