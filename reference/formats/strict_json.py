"""JSON as a log line or a trace may be: no key twice in one object, no NaN or Infinity, and
every failure an :class:`~reference.errors.Invalid` that says where (spec/trace-format.md
section 4, spec/event-log.md section 5), never a ValueError or RecursionError of the parser.
"""

from __future__ import annotations

import json
import re
from typing import Any

from reference.errors import Invalid


def field_path(where: str, key: str) -> str:
    """The path of field ``key`` below ``where``, as messages give it: ``a.b``, or
    ``a['b c']`` for a key that is not a plain name."""
    if re.fullmatch(r"#?[A-Za-z0-9_-]+", key):
        return f"{where}.{key}" if where else key
    return f"{where}[{key!r}]"


MAX_PATH = 60
"""A field path longer than this is cut in the middle: a message is one readable line."""


def cut_path(path: str) -> str:
    """``path`` as a message gives it, at most ``MAX_PATH`` characters: its start and its end
    (the object that repeats the key), the middle elided."""
    if len(path) <= MAX_PATH:
        return path
    tail = MAX_PATH * 2 // 3
    return f"{path[: MAX_PATH - tail - 3]}...{path[-tail:]}"


class _Twice(Invalid):
    def __init__(self, key: str) -> None:
        super().__init__(f"field {cut_path(repr(key))} appears twice")
        self.key = key


class _Marked(dict[str, Any]):
    """An object that repeats ``twice``: what a second parse makes of it, to find its path."""

    twice: str | None = None


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _Twice(key)
        out[key] = value
    return out


def _marking(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = _Marked()
    for key, value in pairs:
        if key in out and out.twice is None:
            out.twice = key
        out[key] = value
    return out


def _twice_at(text: str) -> str | None:
    """The path of the first object, in document order, that repeats a key; None when the
    text cannot be parsed past the repeat (it fails further on)."""
    try:
        value = json.loads(text, object_pairs_hook=_marking)
    except (ValueError, RecursionError):
        return None
    stack: list[tuple[str, Any]] = [("", value)]
    while stack:
        where, value = stack.pop()
        if isinstance(value, _Marked) and value.twice is not None:
            return where
        if isinstance(value, dict):
            stack.extend(reversed([(field_path(where, k), v) for k, v in value.items()]))
        elif isinstance(value, list):
            stack.extend(reversed([(f"{where}[{i}]", v) for i, v in enumerate(value)]))
    return None


def _no_constant(name: str) -> Any:
    raise Invalid(f"{name} is not a number this format allows")


def strict_json(text: str) -> Any:
    """``text`` as JSON that a log line or a trace may be: :class:`Invalid` for a key twice in
    one object, NaN or Infinity, or a number too long or nesting too deep to parse (which would
    otherwise escape as ValueError or RecursionError); ``json.JSONDecodeError`` if not JSON."""
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
    except _Twice as twice:
        # The hook sees an object's pairs, not where the object is: a second parse marks
        # the objects that repeat a key, and a walk finds the first (a failed read only).
        where = _twice_at(text)
        raise Invalid(f"{cut_path(where)}: {twice}" if where else str(twice)) from None
    except json.JSONDecodeError:
        raise
    except (ValueError, RecursionError):
        raise Invalid("not JSON this format allows (a number too long or too deep)") from None
