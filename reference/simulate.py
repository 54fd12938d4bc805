"""The simulator: one run of the model, the environment drawn by a seeded RNG (spec/simulation.md).

The simulator knows no rule of the model. It reads the environment's :class:`Options`, draws one
:class:`Choice` from them, and calls ``step``; so every run it produces is a path of the graph
the explorer searches, and the same seed gives the same run.
"""

from __future__ import annotations

import random
from collections.abc import Iterator
from typing import NamedTuple

from reference.model import (
    JOINTLY,
    MESSAGE_KINDS,
    NONE,
    PHASES,
    Choice,
    Factors,
    Message,
    Options,
    State,
    initial,
    is_terminal,
    options,
    search_window,
    slot_name,
    slot_task,
    step,
)
from reference.scenario import Scenario


class Tick(NamedTuple):
    """One simulated tick: the choice taken, the state reached, what robots evaluated and
    the messages they broadcast."""

    tick: int
    choice: Choice
    state: State
    factors: list[tuple[int, Factors]]
    sent: list[Message]


def draw(scenario: Scenario, state: State, opts: Options, rng: random.Random) -> Choice:
    """Draw one choice (spec/simulation.md section 2).

    An optional fault fires at a uniform tick of its window (open windows end at the tick
    budget); a search ends at a uniform tick of its window; a copy is lost with the scenario's
    loss probability while budget remains, else delivered after a uniform delay in
    [d_min, d_max]. Only ``rng.random()`` is used, whose sequence Python keeps stable.
    """
    tick = state.clock + 1
    faults: list[int] = []
    for f, forced in opts.faults:
        hi = scenario.faults[f].window[1]
        end = hi if hi is not None else max(tick, scenario.simulation.ticks)
        if forced or rng.random() < 1 / (end - tick + 1):
            faults.append(f)
    found: list[int] = []
    for i, forced in opts.found:
        if forced:
            found.append(i)
            continue
        r = state.robots[i]
        hi = search_window(scenario, i, slot_task(scenario, r.behaviour)[0])[1]
        if rng.random() < 1 / (hi - r.elapsed):
            found.append(i)
    deliver: list[int] = []
    lose: list[int] = []
    budget = opts.losses_left
    d_max = scenario.channel.delay_max
    for idx, can_hold, can_lose in opts.copies:
        if can_lose and budget > len(lose) and rng.random() < scenario.simulation.loss_probability:
            lose.append(idx)
        elif not can_hold or rng.random() < 1 / (d_max - state.channel[idx].age + 1):
            deliver.append(idx)
    return Choice(tuple(faults), tuple(found), tuple(deliver), tuple(lose))


def run(scenario: Scenario, seed: int, ticks: int) -> Iterator[Tick]:
    """Simulate up to ``ticks`` ticks, stopping early when the mission is over."""
    rng = random.Random(seed)
    state = initial(scenario)
    for t in range(1, ticks + 1):
        if is_terminal(state):
            return
        choice = draw(scenario, state, options(scenario, state), rng)
        factors: list[tuple[int, Factors]] = []
        sent: list[Message] = []
        state = step(scenario, state, choice, factors, sent=sent)
        yield Tick(t, choice, state, factors, sent)


# --- the readable timeline (spec/simulation.md section 3) ---------------------------------------
def describe_message(scenario: Scenario, msg: Message) -> str:
    robot = scenario.robots
    parts = [robot[msg.sender].name]
    if msg.box != NONE:
        parts.append(scenario.boxes[msg.box].name)
    kind = MESSAGE_KINDS[msg.kind]
    if kind == "request":
        parts.append(("heavy", "fault")[msg.a])
        parts.append("partner " + (robot[msg.b].name if msg.b != NONE else "none"))
    elif kind in ("declare", "accept", "prepared") and msg.a != NONE:
        parts.append("for " + robot[msg.a].name)
        if msg.b == JOINTLY:
            parts.append("jointly")
    elif kind == "start":
        parts.append("helper " + robot[msg.a].name)
    return f"{kind}({' '.join(parts)})"


def describe_factors(scenario: Scenario, f: Factors) -> str:
    hr = f" x(1+{f.help_request})" if f.help_request else ""
    return (
        f"{slot_name(scenario, f.slot)}={f.motivation}"
        f" [({f.previous}+{f.impatience}) sf{f.sensory_feedback} sup{f.activity_suppression}"
        f" rst{f.impatience_reset}{hr} acq{f.acquiescence}]"
    )


def _matters(scenario: Scenario, active: int, f: Factors) -> bool:
    """A slot worth showing: active, with a motivation that is or was non-zero, or a help slot
    with sensory feedback (someone asks this robot for help)."""
    is_help = slot_task(scenario, f.slot)[1] != NONE
    return bool(f.slot == active or f.previous or f.motivation or (is_help and f.sensory_feedback))


def timeline(scenario: Scenario, before: State, tick: Tick) -> list[str]:
    """The lines printed for one tick: each robot, then messages delivered, lost and sent."""
    lines = [f"t={tick.tick}"]
    state = tick.state
    for i, r in enumerate(state.robots):
        name = scenario.robots[i].name
        if not state.alive[i]:
            lines.append(f"  {name:<6} crashed")
            continue
        shown = [
            describe_factors(scenario, f)
            for j, f in tick.factors
            if j == i and _matters(scenario, before.robots[i].behaviour, f)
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
    boxes = " ".join(f"{b.name}:{state.remaining[j]}" for j, b in enumerate(scenario.boxes))
    lines.append(f"  {'boxes':<10} {boxes}")
    return lines
