"""The readable timeline ``simulate`` prints, tick by tick (spec/simulation.md section 3): each
robot's behaviour, phase and the motivations worth showing, then the faults, the copies
delivered and lost, the broadcasts and the boxes. The oracle's explanations name messages and
factors in the same words.
"""

from __future__ import annotations

from collections.abc import Collection

from reference.model import (
    IDLE,
    JOINTLY,
    MESSAGE_KINDS,
    NONE,
    PHASES,
    Factors,
    Message,
    RobotState,
    State,
    slot_name,
    slot_task,
)
from reference.scenario import REQUEST_TYPES, Scenario
from reference.simulate import Tick


def describe_message(scenario: Scenario, msg: Message) -> str:
    robot = scenario.robots
    parts = [robot[msg.sender].name]
    if msg.box != NONE:
        parts.append(scenario.boxes[msg.box].name)
    kind = MESSAGE_KINDS[msg.kind]
    if kind == "request":
        parts.append(REQUEST_TYPES[msg.a])
        parts.append("partner " + (robot[msg.b].name if msg.b != NONE else "none"))
    elif kind in ("declare", "accept", "prepared") and msg.a != NONE:
        parts.append("for " + robot[msg.a].name)
        if msg.b == JOINTLY:
            parts.append("jointly")
    elif kind == "start":
        parts.append("helper " + robot[msg.a].name)
    return f"{kind}({' '.join(parts)})"


def describe_factors(scenario: Scenario, f: Factors, held: tuple[int, str] | None = None) -> str:
    """``slot=m [factors]``; with ``held``, the value the state holds after the tick and why it
    is not equation (1)'s, which then follows the factors: ``slot=0 [... = 6, preempted]``."""
    hr = f" x(1+{f.help_request})" if f.help_request else ""
    shown, after = (
        (f.motivation, "") if held is None else (held[0], f" = {f.motivation}, {held[1]}")
    )
    return (
        f"{slot_name(scenario, f.slot)}={shown}"
        f" [({f.previous}+{f.impatience}) sf{f.sensory_feedback} sup{f.activity_suppression}"
        f" rst{f.impatience_reset}{hr} acq{f.acquiescence}{after}]"
    )


def _held(active: int, after: RobotState, f: Factors) -> tuple[int, str] | None:
    """The slot's value in the state after the tick and why, when equation (1)'s value did not
    stay (spec/simulation.md section 3): the active slot is zeroed when the robot activates
    another (preempted) or its box reaches the wall (done); another candidate at theta when a
    higher one activates (inhibited, D18)."""
    value = after.m[f.slot]
    if value == f.motivation:
        return None
    if f.slot != active:
        return value, "inhibited"
    return value, "done" if after.behaviour == IDLE else "preempted"


def _matters(scenario: Scenario, active: int, f: Factors) -> bool:
    """A slot worth showing: active, with a motivation that is or was non-zero, or a help slot
    with sensory feedback (someone asks this robot for help)."""
    is_help = slot_task(scenario, f.slot)[1] != NONE
    return bool(f.slot == active or f.previous or f.motivation or (is_help and f.sensory_feedback))


def timeline(
    scenario: Scenario,
    before: State,
    tick: Tick,
    only: Collection[int] | None = None,
    boxes: bool = True,
) -> list[str]:
    """The lines printed for one tick: each robot (or the robots ``only``), then messages
    delivered, lost and sent, then the boxes (unless not ``boxes``)."""
    lines = [f"t={tick.tick}"]
    state = tick.state
    for i, r in enumerate(state.robots):
        if only is not None and i not in only:
            continue
        name = scenario.robots[i].name
        if not state.alive[i]:
            lines.append(f"  {name:<6} crashed")
            continue
        active = before.robots[i].behaviour
        shown = [
            describe_factors(scenario, f, _held(active, r, f))
            for j, f in tick.factors
            if j == i and _matters(scenario, active, f)
        ]
        partner = f" partner {scenario.robots[r.partner].name}" if r.partner != NONE else ""
        lines.append(
            f"  {name:<6} {slot_name(scenario, r.behaviour):<18} {PHASES[r.phase]:<12}"
            f"{partner} {'; '.join(shown)}".rstrip()
        )
    for f in tick.choice.faults:
        fault = scenario.faults[f]
        strength = state.strength[fault.robot]  # after every fault of the tick (D31)
        what = "crash" if fault.kind == "crash" else f"partial fault, strength {strength}"
        lines.append(f"  fault      {scenario.robots[fault.robot].name}: {what}")
    for label, indices in (("delivered", tick.choice.deliver), ("lost", tick.choice.lose)):
        if indices:
            copies = [before.channel[k] for k in indices]
            text = ", ".join(
                f"{describe_message(scenario, c.msg)}->{scenario.robots[c.receiver].name}"
                for c in copies
            )
            lines.append(f"  {label:<10} {text}")
    if tick.sent:  # every broadcast, in order, even one no live robot receives (D32)
        text = ", ".join(describe_message(scenario, m) for m in tick.sent)
        lines.append(f"  {'sent':<10} {text}")
    if boxes:
        left = " ".join(f"{b.name}:{state.remaining[j]}" for j, b in enumerate(scenario.boxes))
        lines.append(f"  {'boxes':<10} {left}")
    return lines
