"""The project's exceptions: one base, and one branch for input the user must fix.

Everything the project raises on purpose is a :class:`HelpAllianceError`. An
:class:`InputError` means the input (a scenario, a trace, a log, a flag, an output path) is
not what it must be: the command line prints its one-line message and exits 2 (README
"Command line"). Any other exception reaching the command line is a bug.

:func:`quote` is how every message says what it found.
"""

from __future__ import annotations

import math
from datetime import date
from json import dumps
from pathlib import Path


class HelpAllianceError(Exception):
    """Raised on purpose by help-alliance."""


class InputError(HelpAllianceError, ValueError):
    """Bad input: the message names the file, line or field and what was expected (exit 2)."""


class ScenarioError(InputError):
    """A scenario that cannot be run, with where and why (spec/scenario-format.md section 4)."""


class LogError(InputError):
    """An event log that cannot be judged, with where and why (spec/event-log.md section 5)."""


class TooLarge(InputError):
    """Text longer than the limit it was written under (:class:`reference.io.Output`): the
    output the input asked for is more than its reader reads."""

    def __init__(self, target: Path, limit: int) -> None:
        super().__init__(f"{target}: expected at most {limit} bytes, found more")
        self.target = target
        self.limit = limit


class Invalid(HelpAllianceError):
    """A problem in one line of a log or one value of a trace; the caller adds the file and
    raises its own :class:`InputError`. Not a ValueError, so that an ``except ValueError``
    around a parse does not take it for the parser's own error."""


def quote(value: object, expected: str | None = None, *, json: bool = False) -> str:
    """``value`` as the "found" half of a message says it, cut to about 40 characters.

    In words ("the string 'r1'", "an empty value (null)"), with a hint when the value is of
    a kind easily mistaken for the ``expected`` JSON Schema type ("integer", "number" or
    "string"). With ``json``, as the JSON text that wrote it (a string quoted as Python
    does), for the messages about event logs and choices, which quote the line's own text."""
    if json:
        text = dumps(value) if not isinstance(value, str) else repr(value)
        return text if len(text) <= 40 else text[:37] + "..."
    if isinstance(value, bool):
        text = f"the boolean {str(value).lower()}"
        if expected in ("integer", "number"):
            return text + " (a boolean is not a number)"
        if expected == "string":
            return text + " (YAML reads unquoted true/false/yes/no/on/off as booleans; quote it)"
        return text
    if value is None:
        return "an empty value (null)"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "infinity" if value > 0 else "minus infinity"
        if expected == "integer" and value.is_integer():
            return f"{value!r} (a number with a decimal point; write {int(value)})"
        return repr(value)
    if isinstance(value, str):
        if not value:
            return "an empty string"
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"the string {shown!r}"
    if isinstance(value, date):
        text = f"the date {value.isoformat()}"
        return text + " (quote it to mean text)" if expected == "string" else text
    if isinstance(value, list):
        if not value:
            return "an empty list"
        return f"a list of {len(value)} item{'s' if len(value) != 1 else ''}"
    if isinstance(value, dict):
        return "a mapping" if value else "an empty mapping"
    if isinstance(value, bytes):
        return "binary data"
    if isinstance(value, (set, frozenset)):
        return "a set"
    return f"a value of type {type(value).__name__}"
