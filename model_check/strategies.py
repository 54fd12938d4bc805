"""Hypothesis strategies for scenarios, environment choices, runs and event logs.

Exported for other test suites (README, "For implementers"): draw a scenario, draw the
environment's choices tick by tick, drive your implementation with them, log what it does,
and feed the log to :class:`model_check.conformance.oracle.Oracle`. Needs the ``test`` extra
(hypothesis).
"""

from __future__ import annotations

from typing import Any

from hypothesis import strategies as st

from reference.formats.event_log import COMPLETABLE, event_to_json, header
from reference.model import Choice, Message, State, choices, initial, is_terminal, step
from reference.observe import observe
from reference.scenario import (
    Box,
    Channel,
    Fault,
    Params,
    Robot,
    Scenario,
    Simulation,
    validate,
)


@st.composite
def params(draw: st.DrawFn, d_max: int) -> Params:
    broadcast = draw(st.integers(1, 3))
    request = draw(st.integers(1, 3))
    slow = draw(st.integers(1, 2))
    psi = draw(st.integers(0, 6))
    return Params(
        theta=draw(st.integers(1, 8)),
        delta_fast=draw(st.integers(slow, 3)),
        delta_slow=slow,
        tau=max(broadcast, request) + d_max + 1 + draw(st.integers(0, 3)),
        phi=draw(st.integers(1, 14)),
        psi=psi,
        lam=draw(st.integers(max(psi, 1), 30)),
        broadcast_period=broadcast,
        request_period=request,
        reset_period=draw(st.integers(1, 6)),
        help_interval=draw(st.integers(request, 6)),
        help_value=draw(st.integers(1, 2)),
        type_weight=(draw(st.integers(1, 2)), draw(st.integers(1, 2))),
    )


@st.composite
def scenarios(draw: st.DrawFn, max_robots: int = 3, max_boxes: int = 2) -> Scenario:
    """Valid scenarios: spec/scenario-format.md section 3 holds for every one (``validate``)."""
    n = draw(st.integers(2, max_robots))
    m = draw(st.integers(1, max_boxes))
    d_min = draw(st.integers(0, 1))
    d_max = draw(st.integers(d_min, 2))
    strengths = draw(st.lists(st.integers(1, 3), min_size=n, max_size=n))
    top_two = sum(sorted(strengths)[-2:])
    robots = tuple(
        Robot(
            f"r{i}",
            s,
            speed=draw(st.integers(1, 2)),
            efficiency=draw(st.integers(1, 2)),
            params=draw(params(d_max)),
        )
        for i, s in enumerate(strengths)
    )
    boxes = []
    for j in range(m):
        lo = draw(st.integers(1, 2))
        boxes.append(
            Box(
                f"b{j}",
                weight=draw(st.integers(1, top_two)),
                distance=draw(st.integers(1, 3)),
                search=(lo, lo + draw(st.integers(0, 1))),
                priority=draw(st.integers(0, 1)),
                criticality=draw(st.integers(1, 2)),
            )
        )
    faults = []
    if draw(st.booleans()):
        robot = draw(st.integers(0, n - 1))
        kind = draw(st.sampled_from(["partial", "crash"]))
        lo = draw(st.integers(1, 10))
        hi = draw(st.one_of(st.none(), st.integers(lo, lo + 10)))
        faults.append(
            Fault(
                robot,
                kind,
                draw(st.integers(0, strengths[robot] - 1)) if kind == "partial" else 0,
                (lo, hi),
                forced=False,
            )
        )
    channel = Channel(d_min, d_max, draw(st.integers(0, 1)))
    simulation = Simulation(ticks=60, loss_probability=0.2)
    return validate(Scenario("generated", robots, tuple(boxes), channel, tuple(faults), simulation))


@st.composite
def runs(draw: st.DrawFn, scenario: Scenario, max_ticks: int = 30) -> list[tuple[Choice, State]]:
    """A run of the model: each tick an environment choice drawn from ``choices`` (so every
    choice the model allows can be drawn, and shrinking prefers the first: no fault, every
    search that may end ends, every copy delivered at once), with the state it leads to."""
    state = initial(scenario)
    out: list[tuple[Choice, State]] = []
    for _ in range(draw(st.integers(0, max_ticks))):
        if is_terminal(state):
            break
        choice = draw(st.sampled_from(choices(scenario, state)))
        state = step(scenario, state, choice)
        out.append((choice, state))
    return out


@st.composite
def event_logs(
    draw: st.DrawFn, scenario: Scenario, max_ticks: int = 30, motivation: bool = True
) -> list[dict[str, Any]]:
    """The event log of a drawn run, as the JSON objects of its lines (spec/event-log.md):
    a log the oracle must find conforming."""
    state = initial(scenario)
    lines = [header(scenario, COMPLETABLE, (), "hypothesis")]
    ticks = 0
    for t in range(1, draw(st.integers(0, max_ticks)) + 1):
        if is_terminal(state):
            break
        choice = draw(st.sampled_from(choices(scenario, state)))
        sent: list[Message] = []
        after = step(scenario, state, choice, sent=sent)
        for e in observe(scenario, state, choice, after, sent, motivation):
            lines.append(event_to_json(scenario, t, e))
        state, ticks = after, t
    lines.append({"tick": ticks, "kind": "end"})
    return lines
