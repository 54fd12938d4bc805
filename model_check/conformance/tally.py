"""The lines of one tick as the oracle judges them (spec/conformance.md sections 2 and 3).

A :class:`Tally` counts the lines of a tick as rules 1 and 2 count them, a multiset: each
distinct event once, with how many lines claim it and where they are. It is filled a line at
a time as the log is read and keeps no line: the line numbers of an event are kept as runs of
consecutive numbers, so a tick of 10^6 identical lines costs what a tick of one line does
(spec/event-log.md section 5). :func:`judge` compares one step of the model with a tally.
"""

from __future__ import annotations

from array import array
from bisect import bisect_right
from collections import Counter
from collections.abc import Set
from dataclasses import dataclass, field

from reference.model import Message, State
from reference.observe import Event


@dataclass(slots=True)
class Runs:
    """Where the lines of one event are: the runs of consecutive line numbers, each its first
    number and how many lines of the event come before it, so the k-th line is a bisection."""

    starts: array[int] = field(default_factory=lambda: array("q"))
    before: array[int] = field(default_factory=lambda: array("q"))
    count: int = 0
    last: int = 0

    def add(self, number: int) -> None:
        if not self.count or number != self.last + 1:
            self.starts.append(number)
            self.before.append(self.count)
        self.count += 1
        self.last = number

    def nth(self, k: int) -> int:
        """The line number of the event's ``k``-th line (from 0), in file order."""
        run = bisect_right(self.before, k) - 1
        return self.starts[run] + k - self.before[run]


class Tally:
    """The lines of one tick: each distinct event with its :class:`Runs`, the receptions and
    search ends the lines claim (for the shortcuts of spec/conformance.md section 2), how many
    lines there are, and the first and last."""

    def __init__(self) -> None:
        self.events: dict[Event, Runs] = {}
        self.receive: Counter[tuple[int, Message | None]] = Counter()
        self.found: set[int] = set()
        self.count = 0
        self.first: tuple[int, Event] | None = None
        self.last = 0

    def add(self, number: int, event: Event) -> None:
        """Count line ``number`` of the tick (line numbers only grow)."""
        runs = self.events.get(event)
        if runs is None:
            runs = self.events[event] = Runs()
        runs.add(number)
        if event.kind == "receive":
            self.receive[event.robot, event.msg] += 1
        elif event.kind == "found":
            self.found.add(event.robot)
        if self.first is None:
            self.first = (number, event)
        self.count += 1
        self.last = number


@dataclass
class Failure:
    """Where one candidate step first disagrees with the log: the higher ``position`` the
    further it got. ``position`` is a line number, or the last line of the tick + 0.5 for an
    event the model has and a complete log lacks; ``line`` is then the next line."""

    position: float
    line: int
    problem: str  # "unlogged", "missing", "value", "over"
    event: Event


def judge(
    events: list[Event],
    after: State,
    lines: Tally,
    complete: Set[str],
    after_block: float,
    over: bool,
) -> tuple[Failure | None, int]:
    """How one candidate step disagrees with the tick's lines (rules 1 and 2 of
    spec/conformance.md section 2): the first disagreement in the order of the log, and how
    many there are. Lines of one event are taken in file order, each matched while the step
    has that event left, so the line that fails is the first the step has no event for."""
    if over:
        if lines.first is None:
            return None, 0
        first, event = lines.first
        return Failure(first, first, "over", event), lines.count
    produced = Counter(events)
    failure: Failure | None = None
    wrong = 0
    for ev, runs in lines.events.items():
        if ev.kind == "motivation":
            if after.alive[ev.robot] and after.robots[ev.robot].m[ev.slot] == ev.value:
                continue
            at, problem = runs.starts[0], "value"
            wrong += runs.count
        else:
            have = produced[ev]
            produced[ev] = have - runs.count
            if have >= runs.count:
                continue
            at, problem = runs.nth(have), "unlogged"
            wrong += runs.count - have
        if failure is None or at < failure.line:
            failure = Failure(at, at, problem, ev)
    for ev in events:
        left = produced[ev]
        if ev.kind in complete and left > 0:
            wrong += left
            produced[ev] = 0
            if failure is None:
                failure = Failure(after_block, int(after_block + 0.5), "missing", ev)
    return failure, wrong
