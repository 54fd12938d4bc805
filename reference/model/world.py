"""The world around the robots: faults, the channel, the push and what pushers sense
(steps 1, 2, 4, 5 and 6 of spec/model.md section 3; spec/world.md)."""

from __future__ import annotations

from reference.scenario import FAULT, HEAVY, Scenario

from .rules import Rules
from .state import (
    DONE,
    IDLE,
    NONE,
    P_H_JOINT,
    P_IDLE,
    P_JOINT,
    P_PUSH,
    P_TRY,
    P_WAIT,
    PUSHING_PHASES,
    READY,
    REQUEST,
    Choice,
    Copy,
    Message,
    RobotState,
    State,
    blank_robot,
    help_slot,
    new_copy,
    slot_task,
)


def faults(
    scenario: Scenario,
    choice: Choice,
    robots: list[RobotState],
    alive: list[int],
    strength: list[int],
    fired: list[int],
) -> None:
    """Step 1 (spec/world.md section 5, D23): inject the chosen faults. A crashed robot's
    record becomes the blank one: nothing of it matters any more."""
    for f in choice.faults:
        fault = scenario.faults[f]
        fired[f] = 1
        if fault.kind == "crash":
            alive[fault.robot] = 0
            robots[fault.robot] = blank_robot(scenario, fault.robot)
        else:
            strength[fault.robot] = min(strength[fault.robot], fault.strength)


def channel(
    state: State, choice: Choice, alive: list[int]
) -> tuple[list[list[Message]], list[Copy], int]:
    """Step 2 (spec/world.md section 4, D21): deliver, lose or hold each copy in flight. The
    inbox of each robot, the copies held (one tick older) and how many were lost. A copy to
    a robot that crashed vanishes; it is not a loss."""
    inbox: list[list[Message]] = [[] for _ in alive]
    deliver, lose = set(choice.deliver), set(choice.lose)
    held: list[Copy] = []
    lost = 0
    for idx, c in enumerate(state.channel):
        if not alive[c.receiver]:
            continue
        if idx in deliver:
            inbox[c.receiver].append(c.msg)
        elif idx in lose:
            lost += 1
        else:
            held.append(new_copy(c.receiver, c.msg, c.age + 1))
    return inbox, held, lost


def push(
    scenario: Scenario,
    rules: Rules,
    robots: list[RobotState],
    alive: list[int],
    strength: list[int],
    remaining: list[int],
) -> list[bool]:
    """Step 4 (spec/world.md section 2, D2): move every box that is pushed validly, by one
    robot strong enough, or by a requester in joint and its partner in help-joint."""
    pushers: list[list[int]] = [[] for _ in scenario.boxes]
    for i, r in enumerate(robots):
        if alive[i] and r.phase in PUSHING_PHASES:
            pushers[slot_task(scenario, r.behaviour)[0]].append(i)
    moved = [False] * scenario.m
    for j, who in enumerate(pushers):
        if remaining[j] == 0 or not who:
            continue
        weight = scenario.boxes[j].weight
        if len(who) == 1:
            (i,) = who
            strong = strength[i] >= weight or not rules.heavy_needs_two
            ok = robots[i].phase in (P_TRY, P_PUSH) and strong
        elif len(who) == 2:
            a, b = who
            if robots[b].phase == P_JOINT:
                a, b = b, a
            ok = (
                robots[a].phase == P_JOINT
                and robots[a].partner == b
                and robots[b].phase == P_H_JOINT
                and robots[b].behaviour == help_slot(scenario, j, a)
                and strength[a] + strength[b] >= weight
            )
        else:
            ok = False
        if ok:
            remaining[j] -= 1
            moved[j] = True
    return moved


def sense(
    scenario: Scenario,
    rules: Rules,
    i: int,
    r: RobotState,
    moved: list[bool],
    remaining: list[int],
    outbox: list[Message],
) -> RobotState:
    """Step 5 (D1, D14, D20): a pusher sees whether its box moved and whether it reached the
    wall. A box at the wall ends the task; a solo push that moved nothing asks for help."""
    box, k = slot_task(scenario, r.behaviour)
    if remaining[box] == 0:
        # The task is over: what this robot said for it in this tick is withdrawn (D19, D20).
        outbox[:] = [msg for msg in outbox if msg.sender != i]
        if k == NONE:
            outbox.append(Message(DONE, i, box))
        outbox.append(Message(READY, i))
        m = list(r.m)
        m[r.behaviour] = 0
        done = list(r.done)
        done[box] = 1
        return r._replace(
            behaviour=IDLE,
            phase=P_IDLE,
            partner=NONE,
            partner_age=scenario.robots[i].params.tau,
            active_age=0,
            send_age=0,
            rtype=HEAVY,
            m=tuple(m),
            done=tuple(done),
        )
    if moved[box]:
        return r._replace(phase=P_PUSH) if r.phase == P_TRY else r
    if r.phase in (P_TRY, P_PUSH):
        rtype = HEAVY if r.phase == P_TRY else FAULT
        if rules.help:
            outbox.append(Message(REQUEST, i, box, rtype, NONE))
        return r._replace(phase=P_WAIT, rtype=rtype, send_age=0)
    return r


def broadcast(outbox: list[Message], alive: list[int], held: list[Copy]) -> None:
    """Step 6 (D21): a copy of each message for every live robot but its sender."""
    for msg in outbox:
        for k in range(len(alive)):
            if k != msg.sender and alive[k]:
                held.append(new_copy(k, msg, 0))
