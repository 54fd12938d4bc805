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
    Choice,
    Factors,
    Message,
    Options,
    State,
    initial,
    is_terminal,
    options,
    search_window,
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
