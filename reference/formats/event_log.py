"""Event logs: the JSON Lines format that other implementations write (spec/event-log.md).

A log is a header, the events of each tick (:mod:`reference.observe`) one line each, and an
end line. :func:`log_lines` and :func:`tick_lines` write one; :class:`LogReader` parses an
untrusted log a line at a time and refuses anything spec/event-log.md section 5 does not
allow, naming the line. The JSON Schema of one line is ``event-log.schema.json`` beside this
file (``spec/event-log.schema.json`` is a symlink to it).
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any, BinaryIO

from reference.errors import Invalid, LogError, quote
from reference.formats.strict_json import strict_json
from reference.io import cannot_read, open_input, too_large
from reference.model import JOINTLY, MESSAGE_KINDS, NONE, VARIANTS, Message, help_slot, slot_task
from reference.observe import Event
from reference.scenario import REQUEST_TYPES, Scenario

FORMAT = "help-alliance-events"
VERSION = 1
KINDS = ("send", "receive", "activate", "release", "found", "fault", "moved", "motivation")
LINE_KINDS = ("header", *KINDS, "end")
"""What a line of a log may be: the header, an event, the end (spec/event-log.md 1)."""
COMPLETABLE = KINDS[:-1]
"""Kinds a header may declare complete: all but ``motivation`` (spec/event-log.md 3)."""
MAX_LINE = 65536
MAX_LOG_BYTES = 256 << 20
"""A log larger than this is refused unread (spec/event-log.md section 5)."""
MAX_NUMBER = 10**9


# --- to JSON ---------------------------------------------------------------------------------
def _id(names: list[str], index: int) -> str | None:
    return names[index] if index != NONE else None


def message_fields(scenario: Scenario, msg: Message) -> dict[str, Any]:
    """The fields of a message in a log line (spec/event-log.md section 2)."""
    robots = [r.name for r in scenario.robots]
    out: dict[str, Any] = {"message": MESSAGE_KINDS[msg.kind]}
    kind = out["message"]
    if kind != "ready":
        out["box"] = scenario.boxes[msg.box].name
    if kind == "declare":
        out["requester"] = _id(robots, msg.a)
        out["jointly"] = msg.b == JOINTLY
    elif kind == "request":
        out["type"] = REQUEST_TYPES[msg.a]
        out["partner"] = _id(robots, msg.b)
    elif kind in ("accept", "prepared"):
        out["requester"] = robots[msg.a]
    elif kind == "start":
        out["helper"] = robots[msg.a]
    return out


def behaviour_fields(scenario: Scenario, slot: int) -> dict[str, Any]:
    box, k = slot_task(scenario, slot)
    out: dict[str, Any] = {"task": "push" if k == NONE else "help"}
    out["box"] = scenario.boxes[box].name
    if k != NONE:
        out["requester"] = scenario.robots[k].name
    return out


def event_to_json(scenario: Scenario, tick: int, event: Event) -> dict[str, Any]:
    out: dict[str, Any] = {"tick": tick}
    if event.robot != NONE:
        out["robot"] = scenario.robots[event.robot].name
    out["kind"] = event.kind
    if event.msg is not None:
        if event.kind == "receive":
            out["from"] = scenario.robots[event.msg.sender].name
        out.update(message_fields(scenario, event.msg))
    elif event.slot != NONE:
        out.update(behaviour_fields(scenario, event.slot))
        if event.kind == "motivation":
            out["value"] = event.value
    elif event.kind == "fault":
        out["fault"] = "crash" if event.value == NONE else "partial"
        if event.value != NONE:
            out["strength"] = event.value
    else:
        out["box"] = scenario.boxes[event.box].name
        if event.kind == "moved":
            out["remaining"] = event.value
    return out


def header(
    scenario: Scenario, complete: Iterable[str], gaps: Iterable[tuple[int, int]], source: str
) -> dict[str, Any]:
    return {
        "kind": "header",
        "format": FORMAT,
        "version": VERSION,
        "scenario": scenario.name,
        **({"variant": scenario.variant} if scenario.variant != "help" else {}),
        "complete": list(complete),
        "gaps": [list(g) for g in gaps],
        "source": source,
    }


def dumps(line: dict[str, Any]) -> str:
    """One log line: compact and with its keys in the order written, as a logger prints."""
    return json.dumps(line, separators=(", ", ": "), ensure_ascii=False) + "\n"


# --- reading (spec/event-log.md section 5) ----------------------------------------------------
@dataclass(frozen=True)
class Line:
    """One event of a log: its line number, its tick, the event in the model's terms."""

    number: int
    tick: int
    event: Event


@dataclass(frozen=True)
class Log:
    source: str
    scenario: str
    complete: frozenset[str]
    gaps: tuple[tuple[int, int], ...]
    lines: tuple[Line, ...]
    end: int
    end_line: int
    variant: str = "help"


_BEHAVIOUR = {"task": "task", "box": "id", "requester": "id?"}
_MESSAGE: dict[str, dict[str, str]] = {
    "ready": {},
    "declare": {"box": "id", "requester": "id|null", "jointly": "bool"},
    "request": {"box": "id", "type": "rtype", "partner": "id|null"},
    "accept": {"box": "id", "requester": "id"},
    "prepared": {"box": "id", "requester": "id"},
    "start": {"box": "id", "helper": "id"},
    "done": {"box": "id"},
}
_FIELDS: dict[str, dict[str, str]] = {
    "send": {"tick": "tick", "robot": "id", "kind": "kind", "message": "message"},
    "receive": {"tick": "tick", "robot": "id", "kind": "kind", "from": "id", "message": "message"},
    "activate": {"tick": "tick", "robot": "id", "kind": "kind", **_BEHAVIOUR},
    "release": {"tick": "tick", "robot": "id", "kind": "kind", **_BEHAVIOUR},
    "motivation": {"tick": "tick", "robot": "id", "kind": "kind", **_BEHAVIOUR, "value": "count"},
    "found": {"tick": "tick", "robot": "id", "kind": "kind", "box": "id"},
    "fault": {
        "tick": "tick",
        "robot": "id",
        "kind": "kind",
        "fault": "fault",
        "strength": "count?",
    },
    "moved": {"tick": "tick", "kind": "kind", "box": "id", "remaining": "count"},
    "end": {"tick": "count", "kind": "kind"},
    "header": {
        "kind": "kind",
        "format": "format",
        "version": "version",
        "scenario": "text",
        "variant": "text?",
        "complete": "complete",
        "gaps": "gaps?",
        "source": "text?",
    },
}


def _choice(value: object, name: str, options: tuple[str, ...]) -> str:
    """``value`` if it is one of the strings ``options``: a value of another JSON type (a
    list, an object, a number) is refused here, before it meets a lookup or a comparison."""
    if not isinstance(value, str) or value not in options:
        if len(options) == 2:
            expected = f"{options[0]!r} or {options[1]!r}"
        else:
            expected = f"one of {', '.join(options)}"
        raise Invalid(f"{name}: expected {expected}, found {quote(value, json=True)}")
    return value


def event_kind(obj: dict[str, Any], kinds: tuple[str, ...] = KINDS) -> str:
    """The ``kind`` of a line, one of ``kinds`` (spec/event-log.md section 1)."""
    if "kind" not in obj:
        raise Invalid(f"kind: field 'kind' is missing (expected one of {', '.join(kinds)})")
    kind = obj["kind"]
    if not isinstance(kind, str) or kind not in kinds:
        raise Invalid(
            f"kind: unknown event kind {quote(kind, json=True)} (expected one of "
            f"{', '.join(kinds)})"
        )
    return kind


def whole_number(value: object, name: str, low: int) -> int:
    """``value`` as a whole number in ``low``..10^9; true, 3.0 and "3" are refused."""
    if not isinstance(value, int) or isinstance(value, bool):
        raise Invalid(f"{name}: expected a whole number, found {quote(value, json=True)}")
    if not low <= value <= MAX_NUMBER:
        raise Invalid(f"{name}: expected a whole number in {low}..{MAX_NUMBER}, found {value}")
    return value


_LISTS = (list, tuple, set, frozenset)  # a JSON list, or what a Python caller passes for one


def complete_kinds(complete: object) -> frozenset[str]:
    """A header's ``complete``: event kinds, no repeats, never ``motivation`` (section 3)."""
    if not isinstance(complete, _LISTS):
        raise Invalid(
            f"complete: expected a list of event kinds, found {quote(complete, json=True)}"
        )
    kinds = list(complete)
    for kind in kinds:
        if kind == "motivation":
            raise Invalid("complete: motivation cannot be complete (spec/event-log.md 3)")
        if not isinstance(kind, str) or kind not in COMPLETABLE:
            choices = ", ".join(COMPLETABLE)
            raise Invalid(
                f"complete: expected kinds among {choices}, found {quote(kind, json=True)}"
            )
    if len(set(kinds)) != len(kinds):
        raise Invalid("complete: a kind is listed twice")
    return frozenset(kinds)


def gap_ranges(gaps: object) -> tuple[tuple[int, int], ...]:
    """A header's ``gaps``: ``[first, last]`` tick ranges, none empty, none overlapping."""
    if not isinstance(gaps, _LISTS):
        raise Invalid(
            f"gaps: expected a list of [first, last] ticks, found {quote(gaps, json=True)}"
        )
    ranges: list[tuple[int, int]] = []
    for g in gaps:
        if not isinstance(g, (list, tuple)) or len(g) != 2:
            raise Invalid(f"gaps: expected [first, last] ticks, found {quote(g, json=True)}")
        a, b = whole_number(g[0], "gaps", 1), whole_number(g[1], "gaps", 1)
        if a > b:
            raise Invalid(f"gaps: [{a}, {b}] is empty (first > last)")
        if any(a <= d and c <= b for c, d in ranges):
            raise Invalid(f"gaps: [{a}, {b}] overlaps another gap")
        ranges.append((a, b))
    return tuple(sorted(ranges))


class Reader:
    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.robots = {r.name: i for i, r in enumerate(scenario.robots)}
        self.boxes = {b.name: j for j, b in enumerate(scenario.boxes)}

    def robot(self, value: object, name: str) -> int:
        if not isinstance(value, str) or value not in self.robots:
            known = ", ".join(self.robots)
            raise Invalid(
                f"{name}: expected a robot of the scenario ({known}),"
                f" found {quote(value, json=True)}"
            )
        return self.robots[value]

    def robot_or_none(self, value: object, name: str) -> int:
        return NONE if value is None else self.robot(value, name)

    def box(self, value: object, name: str) -> int:
        if not isinstance(value, str) or value not in self.boxes:
            known = ", ".join(self.boxes)
            raise Invalid(
                f"{name}: expected a box of the scenario ({known}), found {quote(value, json=True)}"
            )
        return self.boxes[value]

    def fields(self, obj: dict[str, Any], table: dict[str, str], what: str) -> None:
        for key, spec in table.items():
            if key not in obj and not spec.endswith("?"):
                raise Invalid(f"{what}: field {key!r} is missing")
        for key in obj:
            if key not in table:
                allowed = ", ".join(table)
                raise Invalid(f"{what}: unexpected field {key!r} (expected only {allowed})")

    def message(self, obj: dict[str, Any], sender: int, what: str) -> Message:
        kind = _choice(obj["message"], "message", MESSAGE_KINDS)
        base = _FIELDS[event_kind(obj)]
        self.fields(obj, {**base, **_MESSAGE[kind]}, f"{what} of {kind}")
        code = MESSAGE_KINDS.index(kind)
        if kind == "ready":
            return Message(code, sender)
        box = self.box(obj["box"], "box")
        a = b = NONE
        if kind == "declare":
            a = self.robot_or_none(obj["requester"], "requester")
            if not isinstance(obj["jointly"], bool):
                raise Invalid(
                    f"jointly: expected true or false, found {quote(obj['jointly'], json=True)}"
                )
            if obj["jointly"] and a == NONE:
                raise Invalid("jointly: a declaration for the sender's own task is never jointly")
            b = JOINTLY if obj["jointly"] else NONE
        elif kind == "request":
            rtype = _choice(obj["type"], "type", REQUEST_TYPES)
            a, b = REQUEST_TYPES.index(rtype), self.robot_or_none(obj["partner"], "partner")
        elif kind in ("accept", "prepared"):
            a = self.robot(obj["requester"], "requester")
        elif kind == "start":
            a = self.robot(obj["helper"], "helper")
        if a == sender and kind != "request":
            field = "helper" if kind == "start" else "requester"
            raise Invalid(f"{field}: a robot never names itself in its {kind} ({obj[field]})")
        if kind == "request" and b == sender:
            raise Invalid("partner: a robot never names itself as its own helper")
        return Message(code, sender, box, a, b)

    def behaviour(self, obj: dict[str, Any], robot: int) -> int:
        task = _choice(obj["task"], "task", ("push", "help"))
        box = self.box(obj["box"], "box")
        if task == "push":
            if "requester" in obj:
                raise Invalid("requester: a push behaviour has no requester")
            return box
        if "requester" not in obj:
            raise Invalid("requester: a help behaviour names its requester")
        k = self.robot(obj["requester"], "requester")
        if k == robot:
            raise Invalid("requester: a robot never helps itself")
        return help_slot(self.scenario, box, k)

    def event(self, obj: dict[str, Any]) -> tuple[int, Event]:
        kind = event_kind(obj)
        table = _FIELDS[kind]
        if kind not in ("send", "receive"):
            self.fields(obj, table, kind)
        else:
            for key in ("tick", "robot", "message"):
                if key not in obj:
                    raise Invalid(f"{kind}: field {key!r} is missing")
        tick = whole_number(obj["tick"], "tick", 1)
        robot = self.robot(obj["robot"], "robot") if "robot" in table else NONE
        if kind == "send":
            return tick, Event(kind, robot, self.message(obj, robot, kind))
        if kind == "receive":
            if "from" not in obj:
                raise Invalid("receive: field 'from' is missing")
            sender = self.robot(obj["from"], "from")
            if sender == robot:
                raise Invalid(f"from: a robot never receives its own broadcast ({obj['from']})")
            return tick, Event(kind, robot, self.message(obj, sender, kind))
        if kind in ("activate", "release"):
            return tick, Event(kind, robot, slot=self.behaviour(obj, robot))
        if kind == "motivation":
            value = whole_number(obj["value"], "value", 0)
            return tick, Event(kind, robot, slot=self.behaviour(obj, robot), value=value)
        if kind == "found":
            return tick, Event(kind, robot, box=self.box(obj["box"], "box"))
        if kind == "fault":
            if _choice(obj["fault"], "fault", ("crash", "partial")) == "crash":
                if "strength" in obj:
                    raise Invalid("strength: a crash has no strength")
                return tick, Event(kind, robot)
            if "strength" not in obj:
                raise Invalid("fault: field 'strength' is missing (a partial fault names it)")
            return tick, Event(kind, robot, value=whole_number(obj["strength"], "strength", 0))
        box = self.box(obj["box"], "box")
        return tick, Event(kind, box=box, value=whole_number(obj["remaining"], "remaining", 0))

    def header(
        self, obj: dict[str, Any]
    ) -> tuple[frozenset[str], tuple[tuple[int, int], ...], str]:
        self.fields(obj, _FIELDS["header"], "header")
        if obj["format"] != FORMAT:
            raise Invalid(f"format: expected {FORMAT!r}, found {quote(obj['format'], json=True)}")
        if whole_number(obj["version"], "version", 0) != VERSION:
            raise Invalid(f"version: expected {VERSION}, found {quote(obj['version'], json=True)}")
        if obj["scenario"] != self.scenario.name:
            raise Invalid(
                f"scenario: the log is of {quote(obj['scenario'], json=True)}, "
                f"but the scenario given is {self.scenario.name!r}"
            )
        if "source" in obj and not isinstance(obj["source"], str):
            raise Invalid(f"source: expected text, found {quote(obj['source'], json=True)}")
        variant = obj.get("variant", "help")
        if not isinstance(variant, str) or variant not in VARIANTS:
            known = ", ".join(VARIANTS)
            raise Invalid(f"variant: expected one of {known}, found {quote(variant, json=True)}")
        return complete_kinds(obj["complete"]), gap_ranges(obj.get("gaps", [])), variant


class LogReader:
    """An event log read a line at a time (spec/event-log.md section 5): the header when it is
    made (``complete``, ``gaps``), then an event :class:`Line` for each iteration, then, once
    the iteration is over, the ``end`` tick and its line ``end_line``. Each line is checked as
    it is reached and every problem is a ``LogError`` naming the file and the line, so a
    caller that judges the events as they come (``help-alliance conform``) holds one line of
    the log at a time, never the file. ``limit`` caps the bytes read from a stream of unknown
    size (a pipe, a device); :func:`open_log` refuses a larger regular file before this."""

    def __init__(
        self, stream: BinaryIO, scenario: Scenario, source: str, limit: int | None = None
    ) -> None:
        self.stream = stream
        self.scenario = scenario
        self.source = source
        self.limit = limit
        self.end: int | None = None
        self.end_line: int | None = None
        self._bytes = 0
        self._reader = Reader(scenario)
        self._objects = self._split()
        first = next(self._objects, None)
        if first is None:
            raise LogError(f"{source}: the log is empty: expected a header line first")
        _, obj = first
        try:
            if obj["kind"] != "header":
                raise Invalid(f"expected the header line first, found a {obj['kind']!r} line")
            self.complete, self.gaps, self.variant = self._reader.header(obj)
        except Invalid as e:
            raise LogError(f"{source}:1: {e}") from None

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stream.close()

    def __iter__(self) -> Iterator[Line]:
        last_tick, number = 0, 1
        for number, obj in self._objects:
            try:
                line = self._line(number, obj, last_tick)
            except Invalid as e:
                raise LogError(f"{self.source}:{number}: {e}") from None
            if line is not None:
                last_tick = line.tick
                yield line
        if self.end is None:
            raise LogError(f"{self.source}:{number}: the log has no end line: it is truncated")

    def log(self) -> Log:
        """Every line read into one :class:`Log`."""
        lines = tuple(self)
        assert self.end is not None, "the iteration raises on a log without an end line"
        assert self.end_line is not None
        return Log(
            self.source,
            self.scenario.name,
            self.complete,
            self.gaps,
            lines,
            self.end,
            self.end_line,
            self.variant,
        )

    def _line(self, number: int, obj: dict[str, Any], last_tick: int) -> Line | None:
        """Line ``number`` after the header: an event, or None for the end line."""
        if self.end is not None:
            raise Invalid(f"a line after the end line (line {self.end_line})")
        if obj["kind"] == "header":
            raise Invalid("a second header line")
        if obj["kind"] == "end":
            self._reader.fields(obj, _FIELDS["end"], "end")
            self.end, self.end_line = whole_number(obj["tick"], "tick", 0), number
            if self.end < last_tick:
                raise Invalid(
                    f"tick: the end tick {self.end} is before the last event's {last_tick}"
                )
            return None
        tick, event = self._reader.event(obj)
        if tick < last_tick:
            raise Invalid(f"tick: {tick} goes back from tick {last_tick} of the line before")
        return Line(number, tick, event)

    def _read(self, size: int) -> bytes:
        """Up to ``size`` bytes of the next line, counted against the limit."""
        try:
            chunk = self.stream.readline(size)
        except OSError as exc:
            raise LogError(cannot_read(self.source, "the log", exc)) from None
        self._bytes += len(chunk)
        if self.limit is not None and self._bytes > self.limit:
            raise LogError(too_large(self.source, "the log", self.limit))
        return chunk

    def _split(self) -> Iterator[tuple[int, dict[str, Any]]]:
        """The lines as JSON objects with a kind, numbered from 1."""
        number = 0
        while raw := self._read(MAX_LINE + 2):
            number += 1
            length = len(raw)
            while not raw.endswith(b"\n") and (more := self._read(MAX_LINE)):
                length += len(more)  # a line too long to keep: only its length is wanted
                raw = more
            if not raw.endswith(b"\n"):
                raise LogError(
                    f"{self.source}:{number}: the last line has no line end: "
                    "the log was cut off while written"
                )
            try:
                yield number, _object(raw[:-1], length - 1)
            except Invalid as e:
                raise LogError(f"{self.source}:{number}: {e}") from None


def _object(raw: bytes, length: int) -> dict[str, Any]:
    """One line (``length`` bytes long, without its line end) as a JSON object with a kind;
    ``raw`` is the line itself unless it is too long to be one."""
    if length > MAX_LINE:
        raise Invalid(f"the line is {length} bytes long; at most {MAX_LINE} are allowed")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise Invalid("not UTF-8 text") from None
    if not text.strip():
        raise Invalid("an empty line: every line is one JSON object")
    try:
        obj = strict_json(text)
    except json.JSONDecodeError as e:
        raise Invalid(f"not JSON: {e.msg} at column {e.colno}") from None
    if not isinstance(obj, dict):
        raise Invalid(f"expected a JSON object, found {type(obj).__name__}")
    event_kind(obj, LINE_KINDS)
    return obj


def open_log(path: str | os.PathLike[str], scenario: Scenario) -> LogReader:
    """An event log file of ``scenario``, its header read, to read line by line in a ``with``
    block (spec/event-log.md section 5)."""
    name = os.fspath(path)
    stream = open_input(name, "the log", LogError, MAX_LOG_BYTES)
    try:
        return LogReader(stream, scenario, name, MAX_LOG_BYTES)
    except BaseException:
        stream.close()
        raise


def read_log(path: str | os.PathLike[str], scenario: Scenario) -> Log:
    """Read a whole event log of ``scenario`` from a file (spec/event-log.md section 5)."""
    with open_log(path, scenario) as reader:
        return reader.log()


def parse_log(data: bytes, scenario: Scenario, source: str = "<log>") -> Log:
    """Parse the bytes of an event log; every problem is a ``LogError`` naming the line."""
    return LogReader(io.BytesIO(data), scenario, source).log()


def log_lines(
    scenario: Scenario,
    ticks: Iterable[tuple[int, list[Event]]],
    end: int,
    complete: Iterable[str] = COMPLETABLE,
    gaps: Iterable[tuple[int, int]] = (),
    source: str = "",
) -> list[str]:
    """The lines of a log: the header, the events of every tick in order, the end."""
    out = [dumps(header(scenario, complete, gaps, source))]
    for tick, events in ticks:
        out.extend(tick_lines(scenario, tick, events))
    out.append(end_line(end))
    return out


def tick_lines(scenario: Scenario, tick: int, events: Iterable[Event]) -> list[str]:
    """The lines of the events of one tick, for a writer that writes a log as it goes."""
    return [dumps(event_to_json(scenario, tick, e)) for e in events]


def end_line(end: int) -> str:
    return dumps({"tick": end, "kind": "end"})
