"""Rules of the world that no standard scenario exercises (spec/world.md sections 4 and 5,
D23), and the oracle's pruning of the environment's choices (spec/conformance.md section 2):
each test explores a fixture of ``tests/scenarios/`` whole, where the rule decides what
happens, and checks the rule on every reachable transition. A mutation campaign changed each
of these rules without any other test noticing (docs/mutation.md)."""

from __future__ import annotations

import dataclasses

from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.strategies import runs, scenarios
from reference.model import (
    DONE,
    P_SEARCH,
    Copy,
    choices,
    initial,
    is_terminal,
    iter_choices,
    options,
    search_window,
    slot_task,
)
from reference.scenario import Box, Fault

from .conftest import fixture, make, transitions


def test_a_search_ends_within_its_window_divided_by_speed() -> None:
    """Section 3 (D22): a robot of speed s searching for a box of window (lo, hi) may find
    it in its ceil(lo / s)-th tick of searching, must by its ceil(hi / s)-th, never before:
    (3, 5) is (3, 5) at speed 1, (2, 3) at speed 2 and (1, 2) at speed 3."""
    sc = make(strengths=(2, 2), boxes=(Box("b0", 2, 4, search=(3, 5)),))
    for speed, (lo, hi) in ((1, (3, 5)), (2, (2, 3)), (3, (1, 2))):
        fast = dataclasses.replace(
            sc, robots=(dataclasses.replace(sc.robots[0], speed=speed), sc.robots[1])
        )
        offered = []
        for e in range(1, 6):
            r = initial(fast).robots[0]._replace(behaviour=0, phase=P_SEARCH, elapsed=e - 1)
            state = initial(fast)._replace(robots=(r, initial(fast).robots[1]))
            offered.append(options(fast, state).found)
        assert offered == [()] * (lo - 1) + [((0, e >= hi),) for e in range(lo, 6)], speed
        assert search_window(fast, 0, 0) == (lo, hi)  # whole ticks, as the twin renders them


@settings(max_examples=80, deadline=None)
@given(st.data())
def test_the_faults_offered_are_exactly_those_due(
    data: st.DataObject,
) -> None:
    """Section 5 (D23), "When": each fault happens at most once, and is offered only while
    its robot is alive: the faults the choices of a state inject are exactly those that have
    not fired, whose robot is alive and whose window holds the tick being taken (clock + 1,
    exact for windows by D24), on every state of a random run. Robot 0 gets two more faults,
    so that a robot may have several and a fault past its window comes before others: a
    partial fault that may happen only in tick 1, first, and a crash, last."""
    sc = data.draw(scenarios())
    early = Fault(0, "partial", sc.robots[0].strength - 1, (1, 1), forced=False)
    crash = Fault(0, "crash", 0, (data.draw(st.integers(1, 6)), None), forced=False)
    sc = dataclasses.replace(sc, faults=(early, *sc.faults, crash))
    state = initial(sc)
    for _, after in [(None, state), *data.draw(runs(sc, max_ticks=40))]:
        if is_terminal(after):
            continue
        tick = after.clock + 1
        due = {
            f
            for f, fault in enumerate(sc.faults)
            if not after.fired[f]
            and after.alive[fault.robot]
            and fault.window[0] <= tick
            and (fault.window[1] is None or tick <= fault.window[1])
        }
        assert {f for choice in choices(sc, after) for f in choice.faults} == due


def test_a_second_partial_fault_never_raises_strength() -> None:
    """spec/world.md section 5, D23: a partial fault sets ``min(strength, fault.strength)``.
    r0 falls to 1, then a second fault to 2 leaves it at 1: on no transition does a strength
    rise, and the second fault does happen."""
    sc = fixture("two-partial-faults-one-robot")
    second_fired = False
    for before, choice, after in transitions(sc):
        assert all(a <= b for a, b in zip(after.strength, before.strength, strict=True))
        if 1 in choice.faults:
            second_fired = True
            assert after.strength[0] == 1
    assert second_fired


def test_copies_to_a_crashed_robot_vanish_over_a_delayed_channel() -> None:
    """spec/world.md section 4, "Crashed receivers": a copy whose receiver has crashed (in
    this tick or before) vanishes, is never held and costs no loss budget. Every copy waits
    one tick here, so r1 crashes with copies to it in flight. Each copy lost to a live robot
    costs one of the budget, two lost in one tick two (spec/world.md section 4, D21)."""
    sc = fixture("crash-over-delayed-channel")
    in_flight_at_crash, most_lost = False, 0
    for before, choice, after in transitions(sc):
        assert all(after.alive[c.receiver] for c in after.channel)
        if choice.faults and any(c.receiver == 1 for c in before.channel):
            in_flight_at_crash = True
        # Only the loss of a copy to a robot still alive spends the budget.
        lost = sum(1 for k in choice.lose if after.alive[before.channel[k].receiver])
        assert after.losses_left == before.losses_left - lost
        most_lost = max(most_lost, lost)
    assert in_flight_at_crash
    assert most_lost == 2


def test_a_box_at_the_wall_moves_no_further() -> None:
    """spec/world.md section 2 and spec/model.md step 4: a box at the wall is pushed no more,
    by anyone. In the fixture r1's search for b0 can end after r0 pushed b0 to the wall and
    before r1 heard the done: r1 is then a pusher of a box at distance 0, which stays 0."""
    sc = fixture("late-searcher-at-the-wall")
    late = False
    for before, choice, after in transitions(sc):
        assert all(d >= 0 for d in after.remaining)
        heard = {
            before.channel[k].msg.kind for k in choice.deliver if before.channel[k].receiver == 1
        }
        r1 = before.robots[1]
        late |= (
            1 in choice.found
            and r1.phase == P_SEARCH
            and before.remaining[slot_task(sc, r1.behaviour)[0]] == 0
            and DONE not in heard
        )
    assert late


def test_the_oracles_pruning_leaves_out_exactly_the_choices_it_rules_out() -> None:
    """spec/conformance.md section 2, the shortcuts ``may_deliver`` and ``lose_late``, and
    spec/model.md section 4.2: ``iter_choices`` with them lists the choices of ``choices``, in
    its order, less exactly those that deliver a copy ``may_deliver`` refuses and, with
    ``lose_late``, those that lose a copy that could still be held. Here every copy to r0 is
    refused, on every reachable state of a channel where a copy may be held and lost, may be
    past its delay, and (the loss spent) may have no option but delivery: refused, it leaves
    the tick no choice."""
    sc = fixture("lossy-delayed-channel")

    def may_deliver(c: Copy) -> bool:
        return c.receiver != 0

    late_pruned = stuck = False
    for state in {before for before, _, _ in transitions(sc)}:
        holdable = {k for k, hold, _ in options(sc, state).copies if hold}
        for lose_late in (False, True):
            kept = [
                c
                for c in choices(sc, state)
                if all(may_deliver(state.channel[k]) for k in c.deliver)
                and not (lose_late and holdable.intersection(c.lose))
            ]
            assert list(iter_choices(sc, state, may_deliver, lose_late)) == kept
            late_pruned |= lose_late and len(kept) < len(list(iter_choices(sc, state, may_deliver)))
            stuck |= not kept
    assert late_pruned
    assert stuck


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_the_channel_is_sorted_so_each_inbox_is_read_in_order(data: st.DataObject) -> None:
    """spec/world.md section 4, "Inbox order", and spec/model.md section 3, steps 2, 3 and 7:
    the channel of every state is sorted by ``(receiver, msg, age)``, so the copies a tick
    delivers to one robot, taken in channel order, are in ascending order of their messages
    (the order a robot reads its inbox in, handshake.md section 3)."""
    sc = data.draw(scenarios())
    before = initial(sc)
    for choice, after in data.draw(runs(sc)):
        assert list(after.channel) == sorted(after.channel)
        for i in range(sc.n):
            copies = [before.channel[k] for k in choice.deliver]
            inbox = [c.msg for c in copies if c.receiver == i]
            assert inbox == sorted(inbox)
        before = after
