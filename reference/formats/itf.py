"""Traces as ITF JSON, the Informal Trace Format of Apalache and Quint (spec/trace-format.md).

A trace is the sequence of states of one run with, in each state's ``#meta``, the choice of
the environment that led to it. Every field of :class:`reference.model.State` is written, so
:func:`state_from_itf` rebuilds the exact state and a trace can be replayed through ``step``.
Labels that only help a reader (``doing``, ``phase``, box names) are derived and ignored when
reading back.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

from reference.errors import Invalid, quote
from reference.formats.strict_json import field_path
from reference.model import (
    MESSAGE_KINDS,
    PHASES,
    Choice,
    Copy,
    Message,
    RobotState,
    State,
    initial,
    slot_name,
)
from reference.scenario import Scenario

FORMAT = "ITF"
FORMAT_DESCRIPTION = "https://apalache-mc.org/docs/adr/015adr-trace.html"
VARS = ["tick", "robots", "boxes", "channel", "losses_left", "fired", "clock"]

_ROBOT_FIELDS = RobotState._fields
_REMEMBERED = "heard"
"""The robot field written only under rules that keep it (spec/trace-format.md section 2)."""
_LABELS = ("doing", "phase_name")
"""Robot fields derived for a reader: allowed in a trace, never read back."""
_COPY_FIELDS = ("receiver", "kind", "sender", "box", "a", "b", "age")


def state_to_itf(scenario: Scenario, state: State, tick: int) -> dict[str, Any]:
    robots: dict[str, Any] = {}
    for i, r in enumerate(state.robots):
        rec: dict[str, Any] = {
            "alive": bool(state.alive[i]),
            "strength": state.strength[i],
            "doing": slot_name(scenario, r.behaviour),
            "phase_name": PHASES[r.phase],
        }
        for name in _ROBOT_FIELDS:
            value = getattr(r, name)
            if name != _REMEMBERED or value:
                rec[name] = list(value) if isinstance(value, tuple) else value
        robots[scenario.robots[i].name] = rec
    boxes = {b.name: {"remaining": state.remaining[j]} for j, b in enumerate(scenario.boxes)}
    channel = [
        {
            "receiver": c.receiver,
            "kind": MESSAGE_KINDS[c.msg.kind],
            "sender": c.msg.sender,
            "box": c.msg.box,
            "a": c.msg.a,
            "b": c.msg.b,
            "age": c.age,
        }
        for c in state.channel
    ]
    return {
        "tick": tick,
        "robots": robots,
        "boxes": boxes,
        "channel": channel,
        "losses_left": state.losses_left,
        "fired": list(state.fired),
        "clock": state.clock,
    }


def state_from_itf(scenario: Scenario, value: object, where: str = "state") -> State:
    """The inverse of :func:`state_to_itf`. A value that is not a state of ``scenario`` raises
    :class:`Invalid` naming the field below ``where`` (spec/trace-format.md section 4)."""
    rec = expect_record(value, where, VARS, "a state (a mapping of its variables)", ("#meta",))
    _integer(rec["tick"], f"{where}.tick")
    shape = initial(scenario)  # the lengths of the lists a state of this scenario has
    names = [r.name for r in scenario.robots]
    records = expect_record(rec["robots"], f"{where}.robots", names, "a mapping of robots")
    robots, alive, strength = [], [], []
    for i, name in enumerate(names):
        at = f"{where}.robots.{name}"
        own = shape.robots[i]
        written = [f for f in _ROBOT_FIELDS if f != _REMEMBERED or own.heard]
        robot = expect_record(
            records[name], at, ("alive", "strength", *written), "a robot record", _LABELS
        )
        if not isinstance(robot["alive"], bool):
            raise Invalid(f"{at}.alive: expected true or false, found {quote(robot['alive'])}")
        alive.append(int(robot["alive"]))
        strength.append(_integer(robot["strength"], f"{at}.strength"))
        fields: dict[str, Any] = {}
        for field in written:
            model = getattr(own, field)
            fields[field] = (
                _integers(robot[field], f"{at}.{field}", len(model))
                if isinstance(model, tuple)
                else _integer(robot[field], f"{at}.{field}")
            )
        robots.append(RobotState(**fields))
    boxes = [b.name for b in scenario.boxes]
    records = expect_record(rec["boxes"], f"{where}.boxes", boxes, "a mapping of boxes")
    remaining = []
    for name in boxes:
        at = f"{where}.boxes.{name}"
        box = expect_record(records[name], at, ("remaining",), "a box record")
        remaining.append(_integer(box["remaining"], f"{at}.remaining"))
    if not isinstance(rec["channel"], list):
        raise Invalid(f"{where}.channel: expected a list of copies, found {quote(rec['channel'])}")
    return State(
        robots=tuple(robots),
        remaining=tuple(remaining),
        strength=tuple(strength),
        alive=tuple(alive),
        fired=_integers(rec["fired"], f"{where}.fired", len(scenario.faults)),
        channel=tuple(_copy(c, f"{where}.channel[{k}]") for k, c in enumerate(rec["channel"])),
        losses_left=_integer(rec["losses_left"], f"{where}.losses_left"),
        clock=_integer(rec["clock"], f"{where}.clock"),
    )


def _copy(value: object, where: str) -> Copy:
    rec = expect_record(value, where, _COPY_FIELDS, "a copy in the channel (a mapping)")
    kind = rec["kind"]
    if not isinstance(kind, str) or kind not in MESSAGE_KINDS:
        kinds = ", ".join(MESSAGE_KINDS)
        raise Invalid(f"{where}.kind: expected a message kind ({kinds}), found {quote(kind)}")
    n = {name: _integer(rec[name], f"{where}.{name}") for name in _COPY_FIELDS if name != "kind"}
    msg = Message(MESSAGE_KINDS.index(kind), n["sender"], n["box"], n["a"], n["b"])
    return Copy(n["receiver"], msg, n["age"])


def choice_to_itf(choice: Choice) -> dict[str, list[int]]:
    return {name: list(getattr(choice, name)) for name in Choice._fields}


def choice_from_itf(value: object, where: str = "choice") -> Choice:
    """The inverse of :func:`choice_to_itf`; :class:`Invalid` below ``where`` if malformed."""
    what = f"a choice (a mapping of {', '.join(Choice._fields)})"
    rec = expect_record(value, where, Choice._fields, what)
    return Choice(*(_integers(rec[name], f"{where}.{name}") for name in Choice._fields))


def expect_record(
    value: object, where: str, fields: Sequence[str], what: str, extra: Sequence[str] = ()
) -> dict[str, Any]:
    """``value`` as a mapping with every one of ``fields``, and nothing else but ``extra``; a
    field of neither is refused, not skipped, so a misspelt field is never read as missing."""
    if not isinstance(value, dict):
        raise Invalid(f"{where}: expected {what}, found {quote(value)}")
    for key in value:
        if key not in fields and key not in extra:
            known = ", ".join(fields)
            raise Invalid(
                f"{field_path(where, key)}: expected only the fields {known},"
                " found an unknown field"
            )
    for key in fields:
        expect_field(value, key, where)
    return value


def expect_field(record: dict[str, Any], key: str, where: str) -> Any:
    """``record[key]``, or :class:`Invalid` saying that the field is missing."""
    if key not in record:
        raise Invalid(f"{where}.{key}: expected this field, found nothing: the field is missing")
    return record[key]


def _integer(value: object, where: str) -> int:
    # Plain JSON integers only (section 3): int(x) would read 2.7 as 2, "2" as 2, true as 1.
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    raise Invalid(f"{where}: expected an integer, found {quote(value, 'integer')}")


def _integers(value: object, where: str, length: int | None = None) -> tuple[int, ...]:
    if not isinstance(value, list) or (length is not None and len(value) != length):
        what = "a list of integers" if length is None else f"a list of {length} integers"
        raise Invalid(f"{where}: expected {what}, found {quote(value)}")
    return tuple(_integer(x, f"{where}[{i}]") for i, x in enumerate(value))


def trace_to_itf(
    scenario: Scenario,
    start: State,
    path: Iterable[tuple[Choice, State]],
    source: str,
    loop: int | None = None,
) -> dict[str, Any]:
    """An ITF trace of the run from ``start`` along ``path``, each choice with the state it
    led to. Its ``states`` is an iterator that makes each ITF state as it is read, so that
    :func:`trace_text` can write a run of a million ticks without holding it."""

    def states() -> Iterator[dict[str, Any]]:
        yield {"#meta": {"index": 0, "step": "init"}, **state_to_itf(scenario, start, 0)}
        for t, (choice, state) in enumerate(path, 1):
            meta = {"index": t, "step": "tick", "choice": choice_to_itf(choice)}
            yield {"#meta": meta, **state_to_itf(scenario, state, t)}

    trace: dict[str, Any] = {
        "#meta": {
            "format": FORMAT,
            "format-description": FORMAT_DESCRIPTION,
            "source": source,
            "scenario": scenario.name,
            # The model is every trace's without a word; another variant is named.
            **({"variant": scenario.variant} if scenario.variant != "help" else {}),
        },
        "vars": VARS,
        "states": states(),
    }
    if loop is not None:
        trace["loop"] = loop
    return trace


# No text of a trace holds a NUL: scenario names are [a-z0-9-] and file names cannot have one.
_MARK = "\0state\0"


def trace_text(trace: dict[str, Any]) -> Iterator[str]:
    """The text of ``trace``, ``json.dumps(trace, indent=1)`` and a newline, in pieces of one
    state each: ``trace["states"]`` may be an iterator, read as the text is.

    Where the states go and how they are indented is read off ``json``'s own text of the
    trace with two marks for states, so the pieces are the very text of ``json.dumps``."""
    frame = json.dumps({**trace, "states": [_MARK, _MARK]}, indent=1)
    head, between, tail = frame.split(json.dumps(_MARK))
    indent = "\n" + head[head.rindex("\n") + 1 :]
    for k, state in enumerate(trace["states"]):
        yield (between if k else head) + json.dumps(state, indent=1).replace("\n", indent)
    yield tail + "\n"
