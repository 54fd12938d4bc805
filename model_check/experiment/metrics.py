"""What one run shows (spec/experiment.md section 3): read from the simulator's ticks, the
states, the messages sent and the factors of equation (1) the model reports. Nothing here
decides what a robot does; each metric counts what the model's run did.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import NamedTuple

from reference.model import (
    ACCEPT,
    DONE,
    IDLE,
    MESSAGE_KINDS,
    P_H_JOINT,
    P_JOINT,
    P_PUSH,
    P_SEARCH,
    P_WAIT,
    REQUEST,
    REQUESTER_PHASES,
    Acquiescence,
    State,
    initial,
    is_terminal,
    slot_task,
)
from reference.scenario import Scenario
from reference.simulate import Tick, run


class Metrics(NamedTuple):
    """One run's metrics, each defined in spec/experiment.md section 3. ``None``: the run has
    no such value (no makespan for a mission not completed, no latency without a request)."""

    completed: bool
    makespan: int | None
    box_ticks: tuple[int | None, ...]
    ticks: int
    fault_tick: int | None
    help_requests: int
    request_to_accept: int | None
    accept_to_joint: int | None
    messages: tuple[int, ...]  # per kind of MESSAGE_KINDS
    give_ups: int
    disturbed: int
    idle: int


def measure(scenario: Scenario, seed: int) -> Metrics:
    """Simulate ``scenario`` with ``seed`` for its tick budget and measure the run."""
    before = initial(scenario)
    box_ticks: list[int | None] = [None] * scenario.m
    messages = [0] * len(MESSAGE_KINDS)
    give_ups = disturbed = idle = requests = 0
    first = _FirstRequest()
    taken = 0
    fault_tick: int | None = None
    for tick in run(scenario, seed, scenario.simulation.ticks):
        after = tick.state
        taken = tick.tick
        moved = [a < b for a, b in zip(after.remaining, before.remaining, strict=True)]
        for j, left in enumerate(after.remaining):
            if moved[j] and left == 0:
                box_ticks[j] = tick.tick
        if tick.choice.faults and fault_tick is None:
            fault_tick = tick.tick
        for msg in tick.sent:
            messages[msg.kind] += 1
        requests += _new_requests(before, tick)
        give_ups += sum(f.reasons.acquiescence == Acquiescence.GIVES_UP for _, f in tick.factors)
        disturbed += _disturbed(scenario, before, after, moved)
        if not is_terminal(after):
            idle += sum(
                1
                for r, alive in zip(after.robots, after.alive, strict=True)
                if alive and r.behaviour == IDLE
            )
        first.see(before, tick, moved)
        before = after
    completed = not any(before.remaining)
    return Metrics(
        completed=completed,
        makespan=taken if completed else None,
        box_ticks=tuple(box_ticks),
        ticks=taken,
        fault_tick=fault_tick,
        help_requests=requests,
        request_to_accept=_between(first.request, first.accept),
        accept_to_joint=_between(first.accept, first.joint),
        messages=tuple(messages),
        give_ups=give_ups,
        disturbed=disturbed,
        idle=idle,
    )


def _between(start: int | None, end: int | None) -> int | None:
    return None if start is None or end is None else end - start


def _requesting(state: State, k: int, box: int) -> bool:
    """Robot ``k`` is, in ``state``, a requester of its own task on ``box``."""
    r = state.robots[k]
    return bool(state.alive[k]) and r.behaviour == box and r.phase in REQUESTER_PHASES


def _new_requests(before: State, tick: Tick) -> int:
    """Help requests that open an episode: a request of a robot that was no requester of
    that box before the tick (the re-broadcasts of one episode count once)."""
    return sum(
        1
        for msg in tick.sent
        if msg.kind == REQUEST and not _requesting(before, msg.sender, msg.box)
    )


@dataclasses.dataclass
class _FirstRequest:
    """The run's first help request and what became of it (spec/experiment.md 3.3)."""

    robot: int = -1
    box: int = -1
    request: int | None = None
    accept: int | None = None
    joint: int | None = None
    open: bool = False

    def see(self, before: State, tick: Tick, moved: Sequence[bool]) -> None:
        if self.request is None:
            for msg in tick.sent:
                if msg.kind == REQUEST:
                    self.robot, self.box, self.request, self.open = (
                        msg.sender,
                        msg.box,
                        tick.tick,
                        True,
                    )
                    return
            return
        k, j = self.robot, self.box
        if not self.open or not _requesting(before, k, j):
            self.open = False  # the episode ended: what comes later answers another request
            return
        if self.accept is None:
            if any(m.kind == ACCEPT and m.box == j and m.a == k for m in tick.sent):
                self.accept = tick.tick
            return
        pushed = tick.state.robots[k].phase == P_JOINT or any(
            m.kind == DONE and m.sender == k and m.box == j for m in tick.sent
        )
        if moved[j] and pushed:
            self.joint, self.open = tick.tick, False


def _disturbed(scenario: Scenario, before: State, after: State, moved: Sequence[bool]) -> int:
    """Boxes that did not move in the tick though two or more robots pushed them, the two
    strongest strong enough together (spec/experiment.md 3.6)."""
    pushers: list[list[int]] = [[] for _ in scenario.boxes]
    for i, (old, new) in enumerate(zip(before.robots, after.robots, strict=True)):
        if not after.alive[i] or new.behaviour == IDLE:
            continue
        pushing = new.phase in (P_PUSH, P_JOINT, P_H_JOINT)
        # A solo push that moved nothing ends in wait, from the search that ended or the push.
        failed = (
            new.phase == P_WAIT
            and old.phase in (P_SEARCH, P_PUSH)
            and old.behaviour == new.behaviour
        )
        if pushing or failed:
            pushers[slot_task(scenario, new.behaviour)[0]].append(i)
    lost = 0
    for j, who in enumerate(pushers):
        if moved[j] or before.remaining[j] == 0 or len(who) < 2:
            continue
        strongest = sorted((after.strength[i] for i in who), reverse=True)[:2]
        lost += sum(strongest) >= scenario.boxes[j].weight
    return lost
