"""Properties of the transition function over random scenarios and environment choices.

Each test names the rule of spec/ it checks. Runs are drawn with the simulator's own policy
(``reference.simulate.draw``) from a Hypothesis-controlled RNG, so Hypothesis shrinks them.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.strategies import scenarios
from reference.formats.itf import choice_from_itf, state_from_itf, trace_text, trace_to_itf
from reference.model import (
    IDLE,
    P_H_JOINT,
    P_JOINT,
    P_PUSH,
    PUSHING_PHASES,
    VARIANTS,
    Choice,
    Factors,
    State,
    choices,
    initial,
    is_terminal,
    options,
    slot_task,
    step,
    successors,
)
from reference.scenario import Scenario
from reference.simulate import draw

RUNS = settings(max_examples=60, deadline=None)


def walk(sc: Scenario, rng: random.Random, ticks: int = 40):  # type: ignore[no-untyped-def]
    """Yield (before, choice, after, factors) along one run."""
    state = initial(sc)
    for _ in range(ticks):
        if is_terminal(state):
            return
        choice = draw(sc, state, options(sc, state), rng)
        record: list[tuple[int, Factors]] = []
        after = step(sc, state, choice, record)
        yield state, choice, after, record
        state = after


@RUNS
@given(scenarios(), st.randoms(use_true_random=False))
def test_motivation_is_zero_at_start_and_stays_in_0_theta(sc: Scenario, rng: random.Random) -> None:
    """spec/motivation.md section 3: m(0) = 0, and 0 <= m <= theta (saturation, D15)."""
    assert all(m == 0 for r in initial(sc).robots for m in r.m)
    for _, _, after, _ in walk(sc, rng):
        for i, r in enumerate(after.robots):
            theta = sc.robots[i].params.theta
            assert all(0 <= m <= theta for m in r.m)


@RUNS
@given(scenarios(), st.randoms(use_true_random=False), st.sampled_from(sorted(VARIANTS)))
def test_every_reset_condition_zeroes_motivation(
    sc: Scenario, rng: random.Random, variant: str
) -> None:
    """spec/motivation.md section 3.7: sensory feedback, suppression, impatience reset and
    acquiescence are each 0 or 1; one at 0 makes m = 0; otherwise m = (m(t-1) + impatience)
    (1 + help request), up to theta. Under every variant (variants.md: the factors are the
    model's, their conditions differ)."""
    sc = dataclasses.replace(sc, variant=variant)
    for _, _, after, record in walk(sc, rng):
        for i, f in record:
            theta = sc.robots[i].params.theta
            binary = (
                f.sensory_feedback,
                f.activity_suppression,
                f.impatience_reset,
                f.acquiescence,
            )
            assert set(binary) <= {0, 1}, f
            zero = 0 in binary
            if zero:
                assert f.motivation == 0
                assert after.robots[i].m[f.slot] == 0
            else:
                assert f.motivation == min(
                    theta, (f.previous + f.impatience) * (1 + f.help_request)
                )


@RUNS
@given(scenarios(), st.randoms(use_true_random=False))
def test_one_active_behaviour(sc: Scenario, rng: random.Random) -> None:
    """spec/motivation.md section 4 (D15, D18): the active slot is at theta and is the only
    slot at theta; an idle or crashed robot has none."""
    for _, _, after, _ in walk(sc, rng):
        for i, r in enumerate(after.robots):
            theta = sc.robots[i].params.theta
            at_theta = {s for s, m in enumerate(r.m) if m >= theta}
            if r.behaviour == IDLE:
                assert at_theta == set()
            else:
                assert at_theta == {r.behaviour}
            if not after.alive[i]:
                assert r.behaviour == IDLE


@RUNS
@given(scenarios(), st.randoms(use_true_random=False))
def test_messages_are_delivered_only_within_their_delay_bound(
    sc: Scenario, rng: random.Random
) -> None:
    """spec/world.md section 4 (D21): no copy waits past d_max; every choice delivers or loses
    only copies aged d_min..d_max; losses never exceed the budget."""
    ch = sc.channel
    for before, choice, after, _ in walk(sc, rng):
        assert all(c.age <= ch.delay_max for c in after.channel)
        assert 0 <= after.losses_left <= ch.loss_budget
        all_choices = choices(sc, before) if len(before.channel) <= 5 else [choice]
        assert choice in all_choices
        for c in all_choices:
            moved = set(c.deliver) | set(c.lose)
            for idx, copy in enumerate(before.channel):
                if idx in moved:
                    assert ch.delay_min <= copy.age <= ch.delay_max
                else:
                    assert copy.age < ch.delay_max
            assert len(c.lose) <= before.losses_left


@RUNS
@given(scenarios(), st.randoms(use_true_random=False))
def test_same_choices_give_the_same_trace(sc: Scenario, rng: random.Random) -> None:
    """spec/model.md section 1: step is a pure function; an ITF state reads back to the very
    state it was written from (spec/trace-format.md).

    Purity is checked against history: the run is written as an ITF trace, taken through
    JSON text, read back, and replayed from its initial state once the whole walk is over, so
    a step that kept anything from the ticks it ran before (a cache, a counter) would reach
    other states. The explorer's path, ``successors`` with its memo shared across choices,
    must reach the same next state as the simulator's single ``step``."""
    run = list(walk(sc, rng))
    states = [initial(sc), *(after for _, _, after, _ in run)]
    steps = [choice for _, choice, _, _ in run]
    path = [(choice, after) for _, choice, after, _ in run]
    itf = json.loads("".join(trace_text(trace_to_itf(sc, states[0], path, "test"))))["states"]
    read = [state_from_itf(sc, x) for x in itf]
    assert read == states
    assert [choice_from_itf(x["#meta"]["choice"]) for x in itf[1:]] == steps
    state = read[0]
    for k, choice in enumerate(steps):
        state = step(sc, state, choice)
        assert state == read[k + 1], f"tick {k + 1}"
    for before, choice, after, _ in run[:8]:  # successors lists every choice: keep it small
        if len(before.channel) <= 5:
            assert dict(successors(sc, before))[choice] == after


def _pushers(sc: Scenario, state: State, box: int) -> list[int]:
    return [
        i
        for i, r in enumerate(state.robots)
        if r.behaviour != IDLE
        and slot_task(sc, r.behaviour)[0] == box
        and r.phase in PUSHING_PHASES
    ]


@RUNS
@given(scenarios(), st.randoms(use_true_random=False))
def test_a_heavy_box_never_moves_with_one_pusher(sc: Scenario, rng: random.Random) -> None:
    """spec/world.md section 2 (D2): a box that moved (and is not yet at the wall) was pushed
    by one robot strong enough alone, or by exactly a requester and its helper in joint."""
    for before, _, after, _ in walk(sc, rng):
        for j, box in enumerate(sc.boxes):
            if after.remaining[j] == before.remaining[j] or after.remaining[j] == 0:
                continue
            who = _pushers(sc, after, j)
            if len(who) == 1:
                assert after.strength[who[0]] >= box.weight
                assert after.robots[who[0]].phase == P_PUSH
            else:
                assert len(who) == 2
                assert {after.robots[i].phase for i in who} == {P_JOINT, P_H_JOINT}
                assert sum(after.strength[i] for i in who) >= box.weight


def odometer(sc: Scenario, state: State) -> list[Choice]:
    """spec/model.md section 4.2 read literally: the whole product of the items' options,
    first fault slowest and last copy fastest, over-budget combinations skipped."""
    if is_terminal(state):
        return []
    opts = options(sc, state)
    items: list[list[tuple[str, int]]] = []
    for f, forced in opts.faults:
        items.append([("fault", f)] if forced else [("", f), ("fault", f)])
    for i, forced in opts.found:
        items.append([("found", i)] if forced else [("found", i), ("", i)])
    for idx, can_hold, can_lose in opts.copies:
        items.append([("deliver", idx)] + [("", idx)] * can_hold + [("lose", idx)] * can_lose)
    listed = []
    for combo in itertools.product(*items):
        picked = [
            tuple(x for w, x in combo if w == what)
            for what in ("fault", "found", "deliver", "lose")
        ]
        if len(picked[3]) <= opts.losses_left:
            listed.append(Choice(*picked))
    return listed


@RUNS
@given(st.data())
def test_choices_are_the_odometer_of_section_4_2(data: st.DataObject) -> None:
    """spec/model.md 4.2: ``choices`` (which never generates an over-budget combination)
    lists exactly the filtered product, in its order, along drawn runs."""
    sc = data.draw(scenarios())
    state = initial(sc)
    for _ in range(data.draw(st.integers(0, 25))):
        listed = choices(sc, state)
        assert listed == odometer(sc, state)
        if is_terminal(state):
            break
        state = step(sc, state, data.draw(st.sampled_from(listed)))
