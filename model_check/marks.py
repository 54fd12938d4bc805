"""What a tick shows the reader of a run: a behaviour that becomes active, a motivation an
impatience reset takes back, a help request sent. One definition for the two charts that mark
them, the HTML report's (spec/report.md) and ``simulate --plot``'s (spec/simulation.md section
5), so the two cannot mark different events. Each reads what the reference reported; none
computes a rule.
"""

from __future__ import annotations

from collections.abc import Iterable

from reference.model import IDLE, REQUEST, Factors, Message, State


def activated(before: State, after: State, i: int) -> int | None:
    """The slot robot ``i`` makes active in the tick from ``before`` to ``after``, or None (it
    keeps its behaviour, or goes idle)."""
    now = after.robots[i].behaviour
    return now if now != before.robots[i].behaviour and now != IDLE else None


def resets(factors: Iterable[tuple[int, Factors]]) -> list[tuple[int, Factors]]:
    """The evaluations, ``(robot, factors)``, whose impatience reset took a motivation above 0
    back to 0 (``factors.previous`` is where it was)."""
    return [(i, f) for i, f in factors if f.impatience_reset == 0 and f.previous > 0]


def requests(sent: Iterable[Message]) -> list[Message]:
    """The help requests among the messages broadcast."""
    return [msg for msg in sent if msg.kind == REQUEST]
