"""Project exceptions.

`InputError` is what every validation raises: its message names the field (and row, where
there is one) and the reason, so the CLI can print it on one line and the dashboard can show it.
"""


class InputError(ValueError):
    """Bad user input: a case key, a survey row, a unit. The message names what is wrong."""
