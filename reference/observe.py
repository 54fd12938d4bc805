"""What one tick of the model shows an observer (spec/conformance.md section 1).

:func:`observe` is the observation function: the events of one transition, computed from the
state before it, the environment's choice, the state after it and the messages sent. It reads
the transition; it decides nothing. The event log (:mod:`reference.formats.event_log`) writes
these events as JSON lines, and the oracle compares another implementation's with them.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

from reference.model import IDLE, NONE, Choice, Message, State, slot_task
from reference.scenario import Scenario


class Event(NamedTuple):
    """One observed event of one tick, in the model's terms (indices, not ids).

    ``robot``: the robot it happened to (NONE for ``moved``); ``msg``: the message of a
    ``send`` or ``receive``; ``slot``: the behaviour of ``activate``, ``release`` and
    ``motivation``; ``box``: the box of ``found`` and ``moved``; ``value``: the motivation,
    the remaining distance of ``moved``, or a partial fault's new strength (NONE for a crash).
    """

    kind: str
    robot: int = NONE
    msg: Message | None = None
    slot: int = NONE
    box: int = NONE
    value: int = NONE


def observe(
    scenario: Scenario,
    before: State,
    choice: Choice,
    after: State,
    sent: Iterable[Message],
    motivation: bool = False,
) -> list[Event]:
    """The events of the transition ``before -> after`` under ``choice`` (spec/conformance.md
    section 1); ``sent`` is what ``step`` reported broadcast. In the order a log shows them:
    faults, then robot by robot its receptions, search end, release, activation, sends (and,
    with ``motivation``, its non-zero and active motivations), then the boxes that moved."""
    events: list[Event] = []
    for f in choice.faults:
        fault = scenario.faults[f]
        r = fault.robot
        value = NONE if fault.kind == "crash" else after.strength[r]
        events.append(Event("fault", r, value=value))
    received: list[list[Event]] = [[] for _ in scenario.robots]
    for idx in choice.deliver:
        c = before.channel[idx]
        received[c.receiver].append(Event("receive", c.receiver, c.msg))
    sent_by: list[list[Event]] = [[] for _ in scenario.robots]
    for msg in sent:
        sent_by[msg.sender].append(Event("send", msg.sender, msg))
    found = set(choice.found)
    for i, (old, new) in enumerate(zip(before.robots, after.robots, strict=True)):
        if not after.alive[i]:
            continue
        events.extend(received[i])
        if i in found:
            events.append(Event("found", i, box=slot_task(scenario, old.behaviour)[0]))
        if old.behaviour != new.behaviour:
            if old.behaviour != IDLE:
                events.append(Event("release", i, slot=old.behaviour))
            if new.behaviour != IDLE:
                events.append(Event("activate", i, slot=new.behaviour))
        events.extend(sent_by[i])
        if motivation:
            events.extend(
                Event("motivation", i, slot=s, value=v)
                for s, v in enumerate(new.m)
                if v or s == new.behaviour
            )
    for j, (old_left, new_left) in enumerate(zip(before.remaining, after.remaining, strict=True)):
        if new_left != old_left:
            events.append(Event("moved", box=j, value=new_left))
    return events
