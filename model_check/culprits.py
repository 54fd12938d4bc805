"""Where a trace breaks its property, and what breaks it: the robots, boxes and messages that
``help-alliance report`` names as the culprits (spec/report.md section 2).

The culprits are read off the property's own predicate, never guessed from the rules: at the
first state (invariant) or step (step property) where the predicate fails, each part of the
state is taken out in turn (a robot made blank, a copy or a broadcast removed, a box held
still) and the predicate asked again. The parts whose removal makes it hold, the fewest that
do, are the culprits. For a liveness property the culprits are the instances (``box b0``,
``robot r0, box b1``) whose goal the lasso's loop, or the run's last state, never reaches.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from model_check.properties import Kind, Property, pushers
from reference.model import IDLE, PHASES, Choice, Message, State, blank_robot, slot_name, slot_task
from reference.scenario import Scenario
from reference.timeline import describe_message

Part = tuple[str, int]
"""A part of a state or step that can be taken out: ("robot", i), ("copy", k): the copy at
index k of the channel, ("sent", k): the k-th broadcast of the step, ("delivered", k): the
k-th copy the step's choice delivers, ("box", j)."""

MOST_PARTS = 2
"""Sets of parts are tried up to this size: every property of the catalogue is broken by
one part (a robot, a copy) or by a pair (two robots in one box's push)."""


@dataclass(frozen=True)
class Breach:
    """Where the run breaks the property and the culprits there."""

    tick: int | None  # the state (invariant) or the step's target state; None: the lasso
    robots: tuple[int, ...] = ()
    boxes: tuple[int, ...] = ()
    messages: tuple[tuple[int, Message], ...] = ()  # (receiver or -1 for a broadcast, message)
    instances: tuple[str, ...] = ()  # a liveness property's instances that fail


def breach(
    sc: Scenario,
    prop: Property,
    states: Sequence[State],
    steps: Sequence[Choice],
    loop: int | None,
) -> Breach | None:
    """Where the run ``states`` (with ``steps`` between them, and a lasso back to ``loop``)
    breaks ``prop``; None where it does not."""
    if prop.kind == Kind.INVARIANT and prop.state is not None:
        pred = prop.state
        for t, s in enumerate(states):
            if not pred(sc, s):
                return _invariant(sc, pred, s, t)
        return None
    if prop.kind in (Kind.STEP,) and prop.step is not None:
        step_pred = prop.step
        for t, choice in enumerate(steps, 1):
            s, s2 = states[t - 1], states[t]
            if not step_pred(sc, s, choice, s2):
                return _step(sc, step_pred, s, choice, s2, t)
        return None
    failing = _liveness(sc, prop, states, loop)
    return Breach(None, instances=failing) if failing else None


def _fewest(parts: Sequence[Part], holds: Callable[[frozenset[Part]], bool]) -> set[Part]:
    """Every part of the smallest sets of ``parts`` whose removal makes ``holds`` true."""
    for size in range(1, MOST_PARTS + 1):
        found = [set(c) for c in itertools.combinations(parts, size) if holds(frozenset(c))]
        if found:
            return set().union(*found)
    return set()


def _without_robots(sc: Scenario, s: State, gone: frozenset[Part]) -> State:
    robots = tuple(
        blank_robot(sc, i) if ("robot", i) in gone else r for i, r in enumerate(s.robots)
    )
    return s._replace(robots=robots)


def _invariant(sc: Scenario, pred: Callable[[Scenario, State], bool], s: State, t: int) -> Breach:
    parts = [("robot", i) for i in range(sc.n)] + [("copy", k) for k in range(len(s.channel))]

    def holds(gone: frozenset[Part]) -> bool:
        kept = tuple(c for k, c in enumerate(s.channel) if ("copy", k) not in gone)
        return pred(sc, _without_robots(sc, s, gone)._replace(channel=kept))

    found = _fewest(parts, holds)
    messages = [(s.channel[k].receiver, s.channel[k].msg) for kind, k in found if kind == "copy"]
    return _named(sc, s, t, found, messages)


def _step(
    sc: Scenario,
    pred: Callable[[Scenario, State, Choice, State], bool],
    s: State,
    choice: Choice,
    s2: State,
    t: int,
) -> Breach:
    broadcasts = sorted({c.msg for c in s2.channel if c.age == 0})
    parts = (
        [("robot", i) for i in range(sc.n)]
        + [("box", j) for j in range(sc.m)]
        + [("sent", k) for k in range(len(broadcasts))]
        + [("delivered", k) for k in range(len(choice.deliver))]
    )

    def holds(gone: frozenset[Part]) -> bool:
        unsent = {broadcasts[k] for kind, k in gone if kind == "sent"}
        channel = tuple(c for c in s2.channel if not (c.age == 0 and c.msg in unsent))
        remaining = tuple(
            s.remaining[j] if ("box", j) in gone else r for j, r in enumerate(s2.remaining)
        )
        deliver = tuple(x for k, x in enumerate(choice.deliver) if ("delivered", k) not in gone)
        after = _without_robots(sc, s2, gone)._replace(channel=channel, remaining=remaining)
        return pred(sc, _without_robots(sc, s, gone), choice._replace(deliver=deliver), after)

    found = _fewest(parts, holds)
    messages = [(-1, broadcasts[k]) for kind, k in found if kind == "sent"]
    messages += [
        (s.channel[choice.deliver[k]].receiver, s.channel[choice.deliver[k]].msg)
        for kind, k in found
        if kind == "delivered"
    ]
    return _named(sc, s2, t, found, messages)


def _named(
    sc: Scenario,
    s: State,
    t: int,
    found: set[Part],
    messages: list[tuple[int, Message]],
) -> Breach:
    """The culprits in names: the parts found, the robots on the boxes found (``pushers``),
    the boxes of the robots found, and the robots and box of each message found."""
    robots = {i for kind, i in found if kind == "robot"}
    boxes = {j for kind, j in found if kind == "box"}
    for j in list(boxes):
        robots.update(pushers(sc, s, j))
    for i in list(robots):
        if s.robots[i].behaviour != IDLE:
            boxes.add(slot_task(sc, s.robots[i].behaviour)[0])
    for receiver, msg in messages:
        robots.update(x for x in (receiver, msg.sender) if x >= 0)
        if msg.box >= 0:
            boxes.add(msg.box)
    return Breach(t, tuple(sorted(robots)), tuple(sorted(boxes)), tuple(sorted(set(messages))))


def _liveness(
    sc: Scenario, prop: Property, states: Sequence[State], loop: int | None
) -> tuple[str, ...]:
    """The instances the run fails: whose goal no state of the loop (or the last state of a
    run that ends) reaches, after a trigger (leads-to); or whose class the loop keeps."""
    names = prop.instances(sc)
    tail = states[loop:] if loop is not None else states[-1:]
    if prop.kind == Kind.RECURRENCE and prop.persists is not None:
        persists = prop.persists
        classes = [persists(sc, s) for s in tail]
        return tuple(
            name
            for x, name in enumerate(names)
            if classes[0][x] >= 0 and all(c[x] == classes[0][x] for c in classes)
        )
    if prop.goal is None:
        return ()
    goal = prop.goal
    trigger = prop.trigger
    return tuple(
        name
        for x, name in enumerate(names)
        if not any(goal(sc, s)[x] for s in tail)
        and (trigger is None or any(trigger(sc, s)[x] for s in states))
    )


def describe(
    sc: Scenario,
    prop: Property | None,
    b: Breach | None,
    states: Sequence[State],
    loop: int | None,
) -> str:
    """The culprits of ``b`` in one sentence: which robots (and what they do there), which
    box, which message; for a liveness property, the instances its loop or end never serves.
    ``states`` is the run, ``states[t]`` at tick t."""
    if b is None:
        return "nothing: the property's predicate holds on every state and step of the trace"
    last = len(states) - 1
    if b.tick is None:
        where = f"the loop (ticks {loop} to {last})" if loop is not None else ""
        where = where or f"the run's end (tick {last})"
        if prop is not None and prop.kind == Kind.RECURRENCE:
            return f"{'; '.join(b.instances)}: the same in every state of {where}"
        return f"{'; '.join(b.instances)}: never reached in {where}"
    parts = []
    if b.robots:
        at = states[b.tick]
        doing = [
            f"{sc.robots[i].name} in {PHASES[at.robots[i].phase]}"
            + (
                f" ({slot_name(sc, at.robots[i].behaviour)})"
                if at.robots[i].behaviour != IDLE
                else ""
            )
            for i in b.robots
        ]
        parts.append(("robot " if len(b.robots) == 1 else "robots ") + ", ".join(doing))
    if b.boxes:
        names = ", ".join(sc.boxes[j].name for j in b.boxes)
        parts.append(("box " if len(b.boxes) == 1 else "boxes ") + names)
    for receiver, msg in b.messages:
        to = f" to {sc.robots[receiver].name}" if receiver >= 0 else ""
        parts.append(f"message {describe_message(sc, msg)}{to}")
    what = "state" if prop is not None and prop.state is not None else "step"
    return f"{what} {b.tick}: " + ("; ".join(parts) or "the state as a whole")
