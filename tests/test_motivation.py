"""Hand-computed steps of equation (1), one or more per factor (spec/motivation.md).

Here the numbers are the point: each test sets up what a robot hears, and checks the factors
and the motivation that spec/motivation.md section 3 says it must compute, and the reason the
model gives for each factor (``Factors.reasons``).
"""

from __future__ import annotations

import dataclasses

from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.strategies import runs, scenarios
from reference.model import (
    ACCEPT,
    DECLARE,
    DONE,
    IDLE,
    NONE,
    P_PUSH,
    P_SEARCH,
    P_WAIT,
    REQUEST,
    VARIANTS,
    Acquiescence,
    ActivitySuppression,
    Choice,
    Copy,
    Factors,
    HelpRequest,
    Impatience,
    ImpatienceReset,
    Message,
    Reasons,
    SensoryFeedback,
    State,
    help_slot,
    initial,
    slot_task,
    step,
)
from reference.model.robot import activation_key
from reference.scenario import FAULT, HEAVY, Box, Fault, Params, Scenario

from .conftest import make


def hear(
    sc: Scenario, state: State, receiver: int, *msgs: Message
) -> tuple[State, dict[int, Factors]]:
    """One tick in which ``receiver`` is delivered ``msgs``; its recorded factors by slot."""
    channel = tuple(sorted(Copy(receiver, msg, 0) for msg in msgs))
    record: list[tuple[int, Factors]] = []
    after = step(
        sc, state._replace(channel=channel), Choice(deliver=tuple(range(len(msgs)))), record
    )
    return after, {f.slot: f for i, f in record if i == receiver}


def test_motivation_starts_at_zero_and_grows_at_delta_fast() -> None:
    """Sections 3 and 3.1: m(0) = 0; nobody on the task, so impatience = delta_fast."""
    sc = make()
    s0 = initial(sc)
    assert all(m == 0 for r in s0.robots for m in r.m)
    record: list[tuple[int, Factors]] = []
    s1 = step(sc, s0, Choice(), record)
    assert [r.m[0] for r in s1.robots] == [2, 2]
    f = next(f for i, f in record if i == 0)
    why = Reasons(
        Impatience.FAST_NOBODY,
        SensoryFeedback.REQUIRED,
        ActivitySuppression.IDLE,
        ImpatienceReset.NO_NEW_EPISODE,
        HelpRequest.OWN_TASK,
        Acquiescence.INACTIVE,
    )
    assert f == Factors(0, 0, 2, 1, 1, 1, 0, 1, 2, why)


def test_help_impatience_multiplies_criticality_efficiency_and_request_type() -> None:
    """Sections 3.1 and 3.5: 2 (delta_fast) x 2 (criticality) x 3 (efficiency) x 2 (fault
    weight) = 24; m = (0 + 24) x (1 + help_value 1) = 48."""
    sc = make(
        strengths=(2, 2, 2),
        boxes=(Box("b0", 3, 4, criticality=2),),
        params=Params(theta=100),
        efficiency=(1, 3, 1),
    )
    _, f = hear(sc, initial(sc), 1, Message(REQUEST, 0, 0, FAULT, NONE))
    why = Reasons(
        Impatience.FAST_NOBODY,
        SensoryFeedback.REQUESTED,
        ActivitySuppression.IDLE,
        ImpatienceReset.OVER,
        HelpRequest.RECENT,
        Acquiescence.INACTIVE,
    )
    assert f[help_slot(sc, 0, 0)] == Factors(help_slot(sc, 0, 0), 0, 24, 1, 1, 1, 1, 1, 48, why)


def test_acceptance_heard_resets_for_reset_period_and_slows_impatience() -> None:
    """Section 3.4 (D9) and 3.1 (D8): r1 hears r0's request and r2's acceptance: impatience
    is delta_slow = 1 (another helper is on the task) and the reset holds m at 0 for
    reset_period = 6 ticks; at the 7th tick, r2's tenure (6) still within phi = 12,
    m = (0 + 1) x (1 + 1) = 2."""
    sc = make(strengths=(2, 2, 2), params=Params(phi=12))
    request = Message(REQUEST, 0, 0, HEAVY, NONE)
    state, f = hear(sc, initial(sc), 1, request, Message(ACCEPT, 2, 0, 0))
    slot = help_slot(sc, 0, 0)
    assert (f[slot].impatience, f[slot].impatience_reset, f[slot].motivation) == (1, 0, 0)
    assert f[slot].reasons.impatience == Impatience.SLOW
    assert f[slot].reasons.impatience_reset == ImpatienceReset.IN_FORCE
    for _ in range(5):  # the acceptance is 1..5 ticks old: the reset is still in force
        state, f = hear(sc, state, 1, request)
        assert (f[slot].impatience_reset, state.robots[1].m[slot]) == (0, 0)
    state, f = hear(sc, state, 1, request)  # 6 ticks old: the reset is over
    assert (f[slot].impatience_reset, f[slot].help_request, f[slot].motivation) == (1, 1, 2)


def test_impatience_turns_fast_once_the_allowance_phi_has_run_out() -> None:
    """Section 3.1 (D8): the same, with phi = 6: at the 7th tick r2's tenure is 6 = phi, so
    the rate is delta_fast again: m = (0 + 2) x (1 + 1) = 4."""
    sc = make(strengths=(2, 2, 2), params=Params(phi=6))
    request = Message(REQUEST, 0, 0, HEAVY, NONE)
    state, _ = hear(sc, initial(sc), 1, request, Message(ACCEPT, 2, 0, 0))
    for _ in range(6):
        state, f = hear(sc, state, 1, request)
    slot = help_slot(sc, 0, 0)
    assert (f[slot].impatience, f[slot].motivation) == (2, 4)
    assert f[slot].reasons.impatience == Impatience.FAST_PAST_ALLOWANCE


def test_parker_reset_on_first_hearing_then_slow_growth() -> None:
    """Section 3.4 (Parker's reset, D9) and 3.1: r1's push(b0) is 2 after one tick; hearing
    r0's declaration for b0 for the first time zeroes it; hearing it again does not, and it
    grows at delta_slow = 1."""
    sc = make(boxes=(Box("b0", 2, 4), Box("b1", 2, 4)))
    s1 = step(sc, initial(sc), Choice())
    assert s1.robots[1].m[0] == 2
    declare = Message(DECLARE, 0, 0, NONE)
    s2, f = hear(sc, s1, 1, declare)
    assert (f[0].impatience, f[0].impatience_reset, f[0].motivation) == (1, 0, 0)
    assert f[0].reasons.impatience_reset == ImpatienceReset.NEW_EPISODE
    s3, f = hear(sc, s2, 1, declare)
    assert (f[0].impatience_reset, s3.robots[1].m[0]) == (1, 1)


def test_sensory_feedback_is_zero_once_the_box_is_done() -> None:
    """Section 3.2 (D4): a completion report makes push(b0) inapplicable: m = 0."""
    sc = make(boxes=(Box("b0", 2, 4), Box("b1", 2, 4)))
    s1 = step(sc, initial(sc), Choice())
    _, f = hear(sc, s1, 1, Message(DONE, 0, 0))
    assert (f[0].sensory_feedback, f[0].motivation) == (0, 0)
    assert f[0].reasons.sensory_feedback == SensoryFeedback.DONE
    assert f[1].motivation == 4


def _pushing(sc: Scenario, state: State, robot: int, box: int) -> State:
    """``state`` with ``robot`` active on push(box), pushing alone."""
    r = state.robots[robot]
    m = list(r.m)
    m[box] = sc.robots[robot].params.theta
    robots = list(state.robots)
    robots[robot] = r._replace(behaviour=box, phase=P_PUSH, m=tuple(m))
    return state._replace(robots=tuple(robots))


def test_priority_based_suppression() -> None:
    """Section 3.3 (D6): r1 pushes b0 (priority 0). A request for b1 of priority 1 is not
    suppressed (m grows); a request for b2 of the same priority 0 is (m = 0). Parker would
    suppress both."""
    sc = make(
        strengths=(2, 2, 2),
        boxes=(Box("b0", 2, 6), Box("b1", 3, 4, priority=1), Box("b2", 3, 4)),
    )
    state = _pushing(sc, initial(sc), 1, 0)
    _, f = hear(
        sc,
        state,
        1,
        Message(REQUEST, 2, 1, HEAVY, NONE),
        Message(REQUEST, 0, 2, HEAVY, NONE),
    )
    assert (f[help_slot(sc, 1, 2)].activity_suppression, f[help_slot(sc, 1, 2)].motivation) == (
        1,
        4,
    )
    assert f[help_slot(sc, 1, 2)].reasons.activity_suppression == (
        ActivitySuppression.HIGHER_PRIORITY
    )
    assert f[help_slot(sc, 2, 0)].activity_suppression == 0
    assert f[help_slot(sc, 2, 0)].reasons.activity_suppression == (
        ActivitySuppression.NO_LOWER_PRIORITY
    )
    assert f[help_slot(sc, 2, 0)].motivation == 0


def test_a_search_that_ends_as_its_robot_preempts_ends_nothing() -> None:
    """spec/model.md 3f and handshake.md section 2 ("any active phase"): r0 searches for b0
    when push(b1), of higher priority, reaches theta in the tick its search ends. r0 takes b1
    and starts searching for it: the search that ended was for b0 (3f moves on only a robot
    that did not activate)."""
    sc = make(strengths=(2, 2), boxes=(Box("b0", 2, 6, search=(1, 3)), Box("b1", 2, 4, priority=1)))
    r = initial(sc).robots[0]
    searching = r._replace(behaviour=0, phase=P_SEARCH, elapsed=1, m=(6, 6))
    state = initial(sc)._replace(robots=(searching, *initial(sc).robots[1:]))
    after = step(sc, state, Choice(found=(0,)))
    assert (after.robots[0].behaviour, after.robots[0].phase) == (1, P_SEARCH)
    assert after.robots[0].elapsed == 0


def test_acquiescence_gives_up_after_lambda() -> None:
    """Section 3.6 (D10): r0 waits for help that never comes (r1 crashed at tick 1); it
    activated push(b0) at tick 3, so at tick 3 + lambda + 1 = 14 active_age > lambda = 10."""
    sc = make(
        params=Params(lam=10),
        boxes=(Box("b0", 3, 4, search=(1, 1)),),
        faults=(Fault(1, "crash", 0, (1, 1), True),),
    )
    state = initial(sc)
    behaviours = []
    record: list[tuple[int, Factors]] = []
    for t in range(1, 15):
        state = step(sc, state, Choice(faults=(0,) if t == 1 else ()), record)
        behaviours.append(state.robots[0].behaviour)
    assert behaviours[2:13] == [0] * 11  # ticks 3..13 active
    assert behaviours[13] == IDLE  # tick 14
    last = [f for i, f in record if i == 0 and f.slot == 0][-1]
    assert (last.acquiescence, last.reasons.acquiescence) == (0, Acquiescence.GIVES_UP)


def test_acquiescence_yields_to_a_lower_id_after_psi() -> None:
    """Section 3.6 (D10): both robots take b0 at tick 3 and search it for 8 ticks; r1 (higher
    id) yields at tick 8, when active_age = 5 > psi = 4 and r0 is heard on b0; r0 stays."""
    sc = make(boxes=(Box("b0", 3, 4, search=(8, 8)),))
    state = initial(sc)
    for _ in range(7):
        state = step(sc, state, Choice(deliver=tuple(range(len(state.channel)))))
    assert [r.behaviour for r in state.robots] == [0, 0]
    record: list[tuple[int, Factors]] = []
    state = step(sc, state, Choice(deliver=tuple(range(len(state.channel)))), record)
    assert [r.behaviour for r in state.robots] == [0, IDLE]
    f = {(i, f.slot): f for i, f in record}
    assert f[1, 0].reasons.acquiescence == Acquiescence.YIELDS
    assert f[0, 0].reasons.acquiescence == Acquiescence.STAYS


def test_a_push_slot_yields_whatever_the_requests_say_of_partners() -> None:
    """Section 3.6 (D10, D26): the exception for a helper named as partner reads the pair of
    its own help slot; a push slot yields after psi to a lower id whatever any request names.
    r1 searches b1 with r0 heard on it, and still holds r2's request for b0 naming r1 (its
    ready lost, say): r1 yields."""
    sc = make(strengths=(2, 2, 2), boxes=(Box("b0", 2, 4), Box("b1", 2, 4, search=(9, 9))))
    psi, theta = sc.robots[1].params.psi, sc.robots[1].params.theta
    state = initial(sc)
    r0, r1, r2 = state.robots
    on_b1 = {"behaviour": 1, "phase": P_SEARCH, "m": (0, theta, 0, 0, 0, 0, 0, 0)}
    r0 = r0._replace(**on_b1, active_age=psi + 1)
    pair = 0 * sc.n + 2  # r2's request for b0
    r1 = r1._replace(
        **on_b1,
        active_age=psi,
        by=(NONE, 0, NONE, NONE, NONE, NONE, NONE, NONE),
        age=(r1.age[0], 0, *r1.age[2:]),
        tenure=(r1.tenure[0], 0, *r1.tenure[2:]),
        req_age=tuple(0 if p == pair else a for p, a in enumerate(r1.req_age)),
        req_partner=tuple(1 if p == pair else q for p, q in enumerate(r1.req_partner)),
    )
    record: list[tuple[int, Factors]] = []
    after = step(sc, state._replace(robots=(r0, r1, r2)), Choice(), record)
    f = {(i, f.slot): f for i, f in record}
    assert f[1, 1].reasons.acquiescence == Acquiescence.YIELDS
    assert after.robots[1].behaviour == IDLE


def _waiting(sc: Scenario, state: State, robot: int, box: int) -> State:
    """``state`` with ``robot`` waiting for help with ``box`` for ``age`` ticks."""
    state = _pushing(sc, state, robot, box)
    robots = list(state.robots)
    robots[robot] = robots[robot]._replace(phase=P_WAIT)
    return state._replace(robots=tuple(robots))


def test_a_waiting_requester_helps_a_lower_id_on_its_own_box_at_once() -> None:
    """Section 3.3 (D29): r0 and r1 both wait for help with b0; r1 hears r0's request and
    its help(b0, r0) is not suppressed: (0 + 2) x (1 + 1) = 4. r0's help(b0, r1) is."""
    sc = make(boxes=(Box("b0", 3, 4),))
    state = _waiting(sc, _waiting(sc, initial(sc), 0, 0), 1, 0)
    _, f = hear(sc, state, 1, Message(REQUEST, 0, 0, HEAVY, NONE))
    assert (f[help_slot(sc, 0, 0)].activity_suppression, f[help_slot(sc, 0, 0)].motivation) == (
        1,
        4,
    )
    assert f[help_slot(sc, 0, 0)].reasons.activity_suppression == (
        ActivitySuppression.WAITING_HELPS_LOWER
    )
    _, f = hear(sc, state, 0, Message(REQUEST, 1, 0, HEAVY, NONE))
    assert f[help_slot(sc, 0, 1)].activity_suppression == 0


def test_a_waiting_requester_helps_a_lower_id_on_another_box_after_psi() -> None:
    """Section 3.3 (D29): r1 waits with b1, r0 with b1's twin b0. r1 may help r0 only once it
    has waited for more than psi = 4 ticks."""
    sc = make(boxes=(Box("b0", 3, 4), Box("b1", 3, 4)))
    state = _waiting(sc, _waiting(sc, initial(sc), 0, 0), 1, 1)
    request = Message(REQUEST, 0, 0, HEAVY, NONE)
    slot = help_slot(sc, 0, 0)
    for age in range(1, 6):
        state, f = hear(sc, state, 1, request)
        assert f[slot].activity_suppression == int(age > 4), age


def test_tie_break_rotates_boxes_by_robot_index() -> None:
    """Section 4 (D3): three equal robots cross theta for three equal boxes at tick 3; robot
    i takes box i, and every other slot is suppressed at once (D18)."""
    sc = make(strengths=(2, 2, 2), boxes=tuple(Box(f"b{j}", 2, 3) for j in range(3)))
    state = initial(sc)
    for _ in range(3):
        state = step(sc, state, Choice(deliver=tuple(range(len(state.channel)))))
    assert [r.behaviour for r in state.robots] == [0, 1, 2]
    for i, r in enumerate(state.robots):
        assert r.m[i] == 6
        assert sum(r.m) == 6


@given(scenarios(max_boxes=3))
@settings(max_examples=60, deadline=None)
def test_tie_break_puts_higher_priority_first_then_help_before_own_tasks(sc: Scenario) -> None:
    """Section 4 (D3): of two slots at theta in one tick, a robot takes the one whose box has
    the higher priority and, at equal priority, a help slot before a push slot, whatever the
    boxes and the robot's index."""
    slots = range(sc.m + sc.m * sc.n)
    for i in range(sc.n):
        for a in slots:
            for b in slots:
                (box_a, k_a), (box_b, k_b) = slot_task(sc, a), slot_task(sc, b)
                pa, pb = sc.boxes[box_a].priority, sc.boxes[box_b].priority
                earlier = activation_key(sc, i, a) < activation_key(sc, i, b)
                if pa != pb:
                    assert earlier == (pa > pb)
                elif k_a != NONE and k_b == NONE:
                    assert earlier


def test_help_request_boosts_for_exactly_help_interval_ticks() -> None:
    """Section 3.5 (D17): a request heard in tick t gives HR = help_value in ticks
    t .. t + help_interval - 1 and 0 from t + help_interval on (HR needs req_age <
    help_interval). r1 hears r0's request once; help_interval = 3, tau = 8, so sensory
    feedback stays 1 throughout and only the boost ends: m = (m + 2) x 2 while it lasts, then
    m + 2 (theta = 1000 keeps the slot from activating)."""
    sc = make(strengths=(2, 2, 2), params=Params(theta=1000, help_interval=3))
    slot = help_slot(sc, 0, 0)
    state, f = hear(sc, initial(sc), 1, Message(REQUEST, 0, 0, HEAVY, NONE))
    seen = [f[slot]]
    for _ in range(3):  # ticks t+1 .. t+3: nothing more is heard
        state, f = hear(sc, state, 1)
        seen.append(f[slot])
    assert [x.help_request for x in seen] == [1, 1, 1, 0]
    assert seen[-1].reasons.help_request == HelpRequest.STALE
    assert [x.sensory_feedback for x in seen] == [1, 1, 1, 1]
    assert [x.motivation for x in seen] == [4, 12, 28, 30]


def test_sensory_feedback_says_why_it_is_zero() -> None:
    """Section 3.2 (D4, D5, D11, D26): each case of sf = 0 is its own reason. r2 hears r1's
    request for b0 naming r0 (help(b0, r1): another partner), r0's request for b0 (its push
    slot: a help request heard; help(b0, r1): also a lower id asks), nothing of b1's requester
    (help(b1, r0): not requested); with no strength, every slot has no strength."""
    sc = make(strengths=(2, 2, 2), boxes=(Box("b0", 3, 4), Box("b1", 3, 4)))
    _, f = hear(sc, initial(sc), 2, Message(REQUEST, 1, 0, HEAVY, 0))
    assert f[help_slot(sc, 0, 1)].reasons.sensory_feedback == SensoryFeedback.OTHER_PARTNER
    assert f[help_slot(sc, 1, 0)].reasons.sensory_feedback == SensoryFeedback.NOT_REQUESTED
    both = Message(REQUEST, 1, 0, HEAVY, NONE), Message(REQUEST, 0, 0, HEAVY, NONE)
    _, f = hear(sc, initial(sc), 2, *both)
    assert f[0].reasons.sensory_feedback == SensoryFeedback.HELP_ASKED
    assert f[help_slot(sc, 0, 1)].reasons.sensory_feedback == SensoryFeedback.LOWER_ID_ASKS
    assert f[help_slot(sc, 0, 0)].reasons.sensory_feedback == SensoryFeedback.REQUESTED
    weak = make(strengths=(2, 2, 0), boxes=sc.boxes)
    _, f = hear(weak, initial(weak), 2)
    assert {x.reasons.sensory_feedback for x in f.values()} == {SensoryFeedback.NO_STRENGTH}
    assert all(x.sensory_feedback == 0 for x in f.values())


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_a_slot_is_aged_out_exactly_when_nobody_is_on_it(data: st.DataObject) -> None:
    """spec/motivation.md section 3.1: slow_s's conjunct age_s < tau is implied by
    by_s != none, because a slot's age reaches tau exactly when nobody is on it (3a forgets
    the robot, 3b sets the age with the robot). So the reference tests by_s alone; this holds
    the invariant, on every robot's record of every state of random runs, under every
    variant."""
    sc = data.draw(scenarios())
    sc = dataclasses.replace(sc, variant=data.draw(st.sampled_from(sorted(VARIANTS))))
    for _, state in data.draw(runs(sc)):
        for i, r in enumerate(state.robots):
            tau = sc.robots[i].params.tau
            for by, age in zip(r.by, r.age, strict=True):
                assert (by == NONE) == (age == tau), (i, by, age, tau)
                assert age <= tau
