"""Project exceptions.

`InputError` is what every validation raises: its message names the field (and row, where there is one) and
the reason, so the CLI can print it on one line and the dashboard can show it. The same facts ride along as
fields (`key`, `row`), so a program that points at the input (the dashboard's box, its table row) reads them
instead of the message text.
"""
from __future__ import annotations


class InputError(ValueError):
    """Bad user input: a case key, a survey row, a unit. The message names what is wrong.

    `key`: the input the message is about, spelt as the message names it ('drilling.wob', 'string[2].od',
    'survey.stations', 'numerics.duration'), None when the message names none. `row`: the 0-based index of
    the list item the message is about (a component of the string, a survey station), None when there is none;
    messages count survey rows from 1, as people do.
    """

    def __init__(self, message: str, *, key: str | None = None, row: int | None = None):
        super().__init__(message)
        self.key = key
        self.row = row
