"""A divergence in words (spec/conformance.md section 3): what the log says, what the model
does there instead, and why, from the model's own reasons.

The oracle (``model_check.conformance.oracle``) finds the candidate step that got furthest
down the log; these functions word its events and explain its failure from what ``step``
records (the factors of equation (1)), the handshake phases and the channel before the tick.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from reference.model import (
    ACCEPT,
    IDLE,
    NONE,
    PHASES,
    PUSHING_PHASES,
    REQUEST,
    SEARCH_PHASES,
    Acquiescence,
    ActivitySuppression,
    Factors,
    ImpatienceReset,
    Message,
    RobotState,
    SensoryFeedback,
    rules_of,
    search_window,
    slot_name,
    slot_task,
    step,
)
from reference.model.robot import periodic_message
from reference.observe import Event
from reference.scenario import Scenario
from reference.timeline import describe_factors, describe_message

if TYPE_CHECKING:
    from model_check.conformance.oracle import Divergence, Node, _Candidate
    from model_check.conformance.tally import Failure, Tally


def divergence_lines(d: Divergence) -> list[str]:
    """The divergence as the command line prints it: where, what the log says, what the
    model allows there, and why."""
    at = f"{d.where} {d.line}" + (f" (tick {d.tick})" if d.where == "line" else "")
    out = [f"diverges at {at}: {d.says}"]
    if d.allowed:
        out.append("  the model allows there:")
        out.extend(f"    - {a}" for a in d.allowed)
    if d.why:
        out.append("  why:")
        out.extend(f"    {w}" for w in d.why)
    return out


def describe_event(sc: Scenario, ev: Event) -> str:
    """An event in words: 'r2 activated help b1 of r0'."""
    who = sc.robots[ev.robot].name if ev.robot != NONE else ""
    if ev.kind == "send":
        assert ev.msg is not None
        return f"{who} sent {describe_message(sc, ev.msg)}"
    if ev.kind == "receive":
        assert ev.msg is not None
        return f"{who} received {describe_message(sc, ev.msg)}"
    if ev.kind in ("activate", "release"):
        return f"{who} {ev.kind}d {slot_name(sc, ev.slot)}"
    if ev.kind == "motivation":
        return f"{who}'s motivation for {slot_name(sc, ev.slot)} was {ev.value}"
    if ev.kind == "found":
        return f"{who}'s search for {sc.boxes[ev.box].name} ended"
    if ev.kind == "fault":
        return f"{who} crashed" if ev.value == NONE else f"{who}'s strength fell to {ev.value}"
    return f"{sc.boxes[ev.box].name} moved ({ev.value} left)"


def _doing(sc: Scenario, behaviour: int, phase: int) -> str:
    if behaviour == NONE:
        return "idle"
    return f"in {slot_name(sc, behaviour)}, phase {PHASES[phase]}"


def _same_subject(a: Event, b: Event) -> bool:
    """Events about the same thing, so one is what the model does instead of the other."""
    if a.kind == "moved" or b.kind == "moved":
        return a.kind == b.kind and a.box == b.box
    if a.robot != b.robot:
        return False
    if {a.kind, b.kind} <= {"activate", "release", "motivation"}:
        return a.slot == b.slot or a.kind == b.kind
    if a.kind == b.kind and a.msg is not None and b.msg is not None:
        return a.msg.kind == b.msg.kind or a.kind == "send"
    return a.kind == b.kind


def alternatives(sc: Scenario, ev: Event, tried: list[_Candidate], failure: Failure) -> list[str]:
    """What the runs of the model do there instead: the same robot's events of the same sort,
    over every candidate step of the tick (at most eight variants)."""
    seen: list[str] = []
    for cand in tried:
        if failure.problem == "value" and ev.robot != NONE:
            r = cand.after.robots[ev.robot]
            text = f"{sc.robots[ev.robot].name}'s motivation for {slot_name(sc, ev.slot)} is "
            text += f"{r.m[ev.slot]}" if cand.after.alive[ev.robot] else "none (it crashed)"
        elif failure.problem == "over":
            text = "no event: the mission is over (every box at the wall, or no robot left)"
        else:
            same = [e for e in cand.events if _same_subject(e, ev)]
            text = "; ".join(describe_event(sc, e) for e in same) or _nothing(sc, ev)
        if text not in seen:
            seen.append(text)
    if len(seen) > 8:
        seen = [*seen[:8], f"... and {len(seen) - 8} more"]
    return seen


def _nothing(sc: Scenario, ev: Event) -> str:
    who = sc.robots[ev.robot].name if ev.robot != NONE else sc.boxes[ev.box].name
    what = {
        "send": "sends nothing",
        "receive": "receives nothing",
        "activate": "activates nothing",
        "release": "releases nothing",
        "found": "has no search that ends",
        "fault": "has no fault",
        "moved": "does not move",
    }.get(ev.kind, "does nothing of the kind")
    return f"{who} {what}"


def reasons(sc: Scenario, cand: _Candidate, failure: Failure, lines: Tally) -> list[str]:
    """The model's reasons, from the candidate step that got furthest (its factors of
    equation (1), its handshake phase, the channel before the tick); ``lines`` are the
    tick's, for a conflict among them that no step can explain."""
    ev = failure.event
    before = cand.node.state
    if failure.problem == "over":
        return ["the model takes no step from a terminal state (spec/model.md section 5)"]
    conflict = _crash_conflict(sc, ev.robot, lines)
    if conflict:
        return conflict
    if cand.choice is None:
        return []
    why: list[str] = []
    if ev.robot != NONE and not before.alive[ev.robot]:
        return [f"{sc.robots[ev.robot].name} crashed earlier; a crashed robot does nothing"]
    if ev.robot != NONE and ev.kind != "fault" and not cand.after.alive[ev.robot]:
        return [
            f"{sc.robots[ev.robot].name} crashes in this tick in the run that gets furthest, "
            "and a robot that crashes shows its fault and nothing else (D32)"
        ]
    record: list[tuple[int, Factors]] = []
    step(sc, before, cand.choice, record)
    if ev.kind in ("activate", "release", "motivation"):
        why.extend(_why_slot(sc, cand, ev.robot, ev.slot, record))
        other = cand.after.robots[ev.robot].behaviour
        if ev.kind == "activate" and other not in (NONE, ev.slot):
            why.append(f"it is active in {slot_name(sc, other)} after this tick")
    elif ev.kind in ("send", "receive") and ev.msg is not None:
        r = before.robots[ev.robot]
        why.append(
            f"{sc.robots[ev.robot].name} was {_doing(sc, r.behaviour, r.phase)} before this "
            f"tick (spec/handshake.md section 2)"
        )
        if ev.kind == "receive":
            why.extend(_why_copy(sc, cand, ev.robot, ev.msg))
        else:
            after = cand.after.robots[ev.robot]
            why.append(f"and {_doing(sc, after.behaviour, after.phase)} after it")
            if _periodic(sc, ev.robot, r, after, ev.msg):
                p = sc.robots[ev.robot].params
                period = p.request_period if ev.msg.kind == REQUEST else p.broadcast_period
                why.append(
                    f"an active robot re-broadcasts its phase's message every {period} ticks "
                    f"(D13); {min(r.send_age + 1, period)} had passed since its last"
                )
    elif ev.kind == "found":
        r = before.robots[ev.robot]
        if r.phase not in SEARCH_PHASES:
            why.append(f"{sc.robots[ev.robot].name} was not searching ({PHASES[r.phase]})")
        else:
            lo, hi = search_window(sc, ev.robot, slot_task(sc, r.behaviour)[0])
            why.append(
                f"{sc.robots[ev.robot].name} had searched {r.elapsed} ticks for "
                f"{slot_name(sc, r.behaviour)}; its search ends after {lo} to {hi} ticks "
                f"(spec/world.md section 3, D22)"
            )
    elif ev.kind == "moved":
        why.append(_pushers(sc, cand))
    elif ev.kind == "fault":
        mine = [(f, x) for f, x in enumerate(sc.faults) if x.robot == ev.robot]
        for f, x in mine:
            first, last = x.window
            until = "open" if last is None else last
            state = "fired already" if before.fired[f] else f"window [{first}, {until}]"
            what = "crash" if x.kind == "crash" else f"partial fault to strength {x.strength}"
            why.append(f"scenario fault {f}: {what} of {sc.robots[x.robot].name}, {state}")
        if not mine:
            why.append(f"the scenario has no fault of {sc.robots[ev.robot].name}")
        why.append("(spec/world.md section 5, D23)")
    return why


def _crash_conflict(sc: Scenario, robot: int, lines: Tally) -> list[str]:
    """The log says ``robot`` crashed in this tick and has another line of it in the same
    tick: no run has both (a robot that crashes has its fault and no other event, D32), so
    that is the reason, whichever of the two lines the furthest step fails at."""
    if robot == NONE:
        return []
    crash = lines.events.get(Event("fault", robot))
    others = [
        (runs.starts[0], e)
        for e, runs in lines.events.items()
        if e.robot == robot and e.kind != "fault"
    ]
    if crash is None or not others:
        return []
    line, other = min(others)
    return [
        f"the log says {sc.robots[robot].name} crashed in this tick (line {crash.starts[0]}) "
        f"and also that {describe_event(sc, other)} (line {line}): a robot that crashes shows "
        "its fault and nothing else, in that tick or later (D32, spec/event-log.md 1.2)"
    ]


def _periodic(sc: Scenario, i: int, before: RobotState, after: RobotState, msg: Message) -> bool:
    """Whether sending ``msg`` is up to robot ``i``'s period (D13): it is the message its
    phase re-broadcasts, and the robot stays in that phase and behaviour through the tick. A
    message a transition sends (a preparation report when a search ends, a request naming a
    new partner) is not."""
    if before.behaviour == IDLE or (before.behaviour, before.phase) != (
        after.behaviour,
        after.phase,
    ):
        return False
    box, k = slot_task(sc, before.behaviour)
    rules = rules_of(sc)
    return msg == periodic_message(rules, i, after.phase, box, k, after.rtype, after.partner)


def _why_slot(
    sc: Scenario,
    cand: _Candidate,
    robot: int,
    slot: int,
    record: list[tuple[int, Factors]],
) -> list[str]:
    name = sc.robots[robot].name
    theta = sc.robots[robot].params.theta
    factors = [f for i, f in record if i == robot and f.slot == slot]
    if not factors:
        return [f"{name} has no motivation for {slot_name(sc, slot)} (nobody helps itself)"]
    f = factors[0]
    out = [
        f"{name}'s equation (1) for {describe_factors(sc, f)} with theta = {theta}"
        f" (spec/motivation.md section 3)"
    ]
    r = cand.node.state.robots[robot]
    after = cand.after.robots[robot]
    box, k = slot_task(sc, slot)
    pair = box * sc.n + k if k != NONE else NONE
    t = cand.node.tick + 1
    why = f.reasons  # the model's own (reference/model/motivation.py)
    if f.sensory_feedback == 0:
        if why.sensory_feedback == SensoryFeedback.DONE:
            out.append(f"sensory feedback 0: {name} knows {sc.boxes[box].name} is at the wall")
        elif why.sensory_feedback == SensoryFeedback.NO_STRENGTH:
            out.append(f"sensory feedback 0: {name} has no strength left")
        elif why.sensory_feedback == SensoryFeedback.NO_HELP:
            out.append("sensory feedback 0: the rules run have no help behaviours")
        elif why.sensory_feedback == SensoryFeedback.HELP_ASKED:
            out.append(
                f"sensory feedback 0: another robot's help request for {sc.boxes[box].name} "
                f"was heard within tau (D4)"
            )
        elif why.sensory_feedback == SensoryFeedback.CLAIMED:
            out.append(
                f"sensory feedback 0: another robot was heard on {sc.boxes[box].name}, and the"
                " rules run do not reallocate a task (D38)"
            )
        elif why.sensory_feedback == SensoryFeedback.NOT_REQUESTED:
            tau = sc.robots[robot].params.tau
            out.append(
                f"sensory feedback 0: no request of {sc.robots[k].name} for "
                f"{sc.boxes[box].name} heard within tau = {tau} (D5)"
            )
        else:  # OTHER_PARTNER or LOWER_ID_ASKS
            partner = after.req_partner[pair]
            named = sc.robots[partner].name if partner != NONE else "none"
            out.append(
                f"sensory feedback 0: the request names partner {named}, or a lower id "
                f"asks for help with {sc.boxes[box].name} (D5, D26)"
            )
    if f.activity_suppression == 0:
        rule = (
            "of no lower priority (D6, D29)"
            if why.activity_suppression == ActivitySuppression.NO_LOWER_PRIORITY
            else "and the rules run let it suppress every other (Parker's)"
        )
        out.append(
            f"activity suppression 0: {name} was active in {slot_name(sc, r.behaviour)}, {rule}"
        )
    if f.impatience_reset == 0:
        if why.impatience_reset == ImpatienceReset.NEW_EPISODE:
            out.append(f"impatience reset 0: a new robot was heard on {sc.boxes[box].name} (D9)")
        elif why.impatience_reset == ImpatienceReset.FIRST_HEARING:
            out.append(
                f"impatience reset 0: a teammate was heard on {sc.boxes[box].name} for the"
                " first time (Parker's one-shot reset, D36)"
            )
        else:  # IN_FORCE
            since = t - after.reset_age[pair]
            who = _acceptance_heard(sc, cand, robot, box, k, since)
            out.append(
                f"impatience reset 0: its impatience reset for ({sc.boxes[box].name}, "
                f"{sc.robots[k].name}) has been in force since tick {since}, when {who} "
                f"reached it (D9)"
            )
    if f.acquiescence == 0:
        p = sc.robots[robot].params
        if why.acquiescence == Acquiescence.GIVES_UP:
            out.append(f"acquiescence 0: active {r.active_age + 1} ticks > lambda = {p.lam}")
        else:  # YIELDS
            who = "a lower id" if rules_of(sc).yield_to_lower_id else "another robot"
            out.append(f"acquiescence 0: it yields to {who} on the task after psi = {p.psi}")
    if f.motivation >= theta and after.behaviour != slot and r.behaviour != slot:
        out.append(
            f"motivation reached theta but {name} activated "
            f"{slot_name(sc, after.behaviour)} (tie-break D3, inhibition D18)"
        )
    return out


def _acceptance_heard(sc: Scenario, cand: _Candidate, robot: int, box: int, k: int, at: int) -> str:
    """Which acceptance for (box, k) robot heard at tick ``at``: walk back the run."""
    node: Node | None = cand.node
    choice = cand.choice
    while node is not None and node.tick + 1 > at:
        choice, node = node.choice, node.parent
    if node is None or choice is None:
        return "an acceptance"
    for idx in choice.deliver:
        c = node.state.channel[idx]
        m = c.msg
        if c.receiver == robot and m.kind == ACCEPT and m.box == box and m.a == k:
            return f"the acceptance of {sc.robots[m.sender].name}"
    return "an acceptance"


def _why_copy(sc: Scenario, cand: _Candidate, robot: int, msg: Message) -> list[str]:
    ch = sc.channel
    copies = [c for c in cand.node.state.channel if c.receiver == robot and c.msg == msg]
    text = describe_message(sc, msg)
    if not copies:
        return [
            f"no copy of {text} to {sc.robots[robot].name} was in flight: it was never sent, "
            f"or was delivered or lost already (spec/world.md section 4)"
        ]
    ages = ", ".join(str(c.age) for c in copies)
    return [
        f"copies of {text} in flight to {sc.robots[robot].name}, aged {ages}: a copy is "
        f"delivered at an age in [{ch.delay_min}, {ch.delay_max}] or lost while the budget "
        f"lasts ({cand.node.state.losses_left} left) (D21)"
    ]


def _pushers(sc: Scenario, cand: _Candidate) -> str:
    who = [
        f"{sc.robots[i].name} ({PHASES[r.phase]}, strength {cand.after.strength[i]})"
        for i, r in enumerate(cand.after.robots)
        if r.phase in PUSHING_PHASES
    ]
    return "pushers after the tick: " + (", ".join(who) or "none") + " (D2, spec/world.md 2.2)"
