"""The handshake automaton (spec/handshake.md): arbitration, release, and loss recovery.

Each test puts robots in a phase of the automaton, delivers messages, and checks the phase
and the messages sent one tick later.
"""

from __future__ import annotations

from reference.model import (
    ACCEPT,
    DECLARE,
    IDLE,
    JOINTLY,
    NONE,
    P_H_READY,
    P_H_SEARCH,
    P_JOINT,
    P_PAIRED,
    P_SEARCH,
    P_WAIT,
    PREPARED,
    READY,
    REQUEST,
    START,
    Choice,
    Copy,
    Message,
    State,
    help_slot,
    initial,
    slot_task,
    step,
)
from reference.scenario import HEAVY, Box, Params, Scenario

from .conftest import fixture, make, transitions

SC = make(strengths=(2, 2, 2), boxes=(Box("b0", 3, 4, search=(1, 3)),))


def put(sc: Scenario, state: State, i: int, slot: int, phase: int, **fields: int) -> State:
    """``state`` with robot i active on ``slot`` in ``phase``."""
    r = state.robots[i]
    m = list(r.m)
    m[slot] = sc.robots[i].params.theta
    robots = list(state.robots)
    robots[i] = r._replace(behaviour=slot, phase=phase, m=tuple(m), **fields)
    return state._replace(robots=tuple(robots))


def tick(state: State, *copies: tuple[int, Message]) -> tuple[State, set[Message]]:
    """One tick delivering ``copies`` (receiver, message); the messages sent in it."""
    channel = tuple(sorted(Copy(k, msg, 0) for k, msg in copies))
    after = step(SC, state._replace(channel=channel), Choice(deliver=tuple(range(len(channel)))))
    return after, {c.msg for c in after.channel}


def requester() -> State:
    """r0 waits for help with b0 (its request was heard by r1 and r2 one tick ago)."""
    return put(SC, initial(SC), 0, 0, P_WAIT)


def test_the_requester_takes_the_first_acceptor_and_names_it() -> None:
    """Section 2, D11: two acceptances in one tick; the lower id becomes the partner, and the
    request is re-broadcast at once naming it."""
    after, sent = tick(requester(), (0, Message(ACCEPT, 2, 0, 0)), (0, Message(ACCEPT, 1, 0, 0)))
    assert (after.robots[0].phase, after.robots[0].partner) == (P_PAIRED, 1)
    assert Message(REQUEST, 0, 0, HEAVY, 1) in sent


def test_an_acceptor_that_is_not_named_releases_and_reports_ready() -> None:
    """Section 5, D5 and D11: r2 accepted too, but r0's request names r1: r2's sensory
    feedback is 0, it releases and sends ready."""
    state = put(SC, requester(), 2, help_slot(SC, 0, 0), P_H_SEARCH)
    after, sent = tick(state, (2, Message(REQUEST, 0, 0, HEAVY, 1)))
    assert after.robots[2].behaviour == IDLE
    assert Message(READY, 2) in sent


def test_a_searching_helper_declares_whom_it_helps_every_period() -> None:
    """Section 2, "help-search, period due" (D13): a helper still looking for the box
    re-broadcasts ``declare(i, j, k)``, naming the requester it helps, not a declaration of
    its own task."""
    state, _ = tick(initial(SC), (1, Message(REQUEST, 0, 0, HEAVY, NONE)))
    state = put(SC, state, 1, help_slot(SC, 0, 0), P_H_SEARCH)
    declared = []
    for _ in range(4):
        state, sent = tick(state)
        assert state.robots[1].phase == P_H_SEARCH
        declared += [msg for msg in sent if msg.kind == DECLARE and msg.sender == 1]
    assert declared == [Message(DECLARE, 1, 0, 0)] * 2  # broadcast_period = 2


def test_requests_repeat_every_request_period_declarations_every_broadcast_period() -> None:
    """Section 2 and D13: a requester in wait re-broadcasts its request every request_period
    ticks, a robot searching for its own box its declaration every broadcast_period ticks;
    here 3 and 2, over twelve ticks in which nothing is delivered."""
    sc = make(
        strengths=(2, 2),
        boxes=(Box("b0", 3, 6), Box("b1", 2, 6, search=(13, 13))),
        params=Params(broadcast_period=2, request_period=3),
    )
    state = put(sc, put(sc, initial(sc), 0, 0, P_WAIT), 1, 1, P_SEARCH)
    sent_in: dict[int, list[int]] = {REQUEST: [], DECLARE: []}
    for t in range(1, 13):
        state = step(sc, state._replace(channel=()), Choice())
        assert (state.robots[0].phase, state.robots[1].phase) == (P_WAIT, P_SEARCH)
        for c in state.channel:
            if c.msg.kind in sent_in:
                sent_in[c.msg.kind].append(t)
    assert sent_in[REQUEST] == [3, 6, 9, 12]
    assert sent_in[DECLARE] == [2, 4, 6, 8, 10, 12]


def test_preparation_is_answered_with_start_and_again_when_start_is_lost() -> None:
    """Section 5, D27: every preparation report of the partner gets a start naming it."""
    state = put(SC, requester(), 0, 0, P_PAIRED, partner=1, partner_age=0)
    state = put(SC, state, 1, help_slot(SC, 0, 0), P_H_READY)
    after, sent = tick(state, (0, Message(PREPARED, 1, 0, 0)))
    assert after.robots[0].phase == P_JOINT
    assert Message(START, 0, 0, 1) in sent
    _, sent = tick(after, (0, Message(PREPARED, 1, 0, 0)))  # the start was lost
    assert Message(START, 0, 0, 1) in sent


def test_a_requester_that_timed_out_its_pushing_partner_rejoins() -> None:
    """Section 5, D28: back in paired with r1, r0 hears r1 declare that it pushes jointly and
    enters joint without another preparation report."""
    state = put(SC, requester(), 0, 0, P_PAIRED, partner=1, partner_age=0)
    after, _ = tick(state, (0, Message(DECLARE, 1, 0, 0, JOINTLY)))
    assert after.robots[0].phase == P_JOINT
    plain, _ = tick(state, (0, Message(DECLARE, 1, 0, 0)))
    assert plain.robots[0].phase == P_PAIRED


def test_a_silent_partner_is_presumed_stopped_after_tau() -> None:
    """Section 5, D12: r0 hears nothing from its partner for tau = 8 ticks: it waits again and
    re-broadcasts its request naming no partner."""
    state = put(SC, requester(), 0, 0, P_PAIRED, partner=1, partner_age=0)
    for _ in range(7):
        state, _ = tick(state)
        assert state.robots[0].phase == P_PAIRED
    state, sent = tick(state)
    assert (state.robots[0].phase, state.robots[0].partner) == (P_WAIT, NONE)
    assert Message(REQUEST, 0, 0, HEAVY, NONE) in sent


def test_a_helper_whose_requester_falls_silent_releases_after_tau() -> None:
    """Section 5, D5: r1 helps r0; without r0's requests for tau = 8 ticks its sensory
    feedback drops and it releases."""
    state = initial(SC)
    state, _ = tick(state, (1, Message(REQUEST, 0, 0, HEAVY, NONE)))
    state = put(SC, state, 1, help_slot(SC, 0, 0), P_H_SEARCH)
    released = []
    for _ in range(8):
        state, _ = tick(state)
        released.append(state.robots[1].behaviour == IDLE)
    assert released == [False] * 7 + [True]  # req_age reaches tau = 8 in the 8th tick


def test_a_start_names_the_partner_only_of_a_request_still_live() -> None:
    """spec/model.md section 3b (``start``) and 2.3, normalisation: a bystander that hears
    ``start`` records the helper as the requester's partner only while it still holds that
    request (``req_age < R``); a forgotten request stays forgotten, ``req_partner = none``."""
    pair = 0 * SC.n + 0  # r0's request for b0
    live = initial(SC)
    r2 = live.robots[2]._replace(req_age=(0,) * len(live.robots[2].req_age))
    live = live._replace(robots=(*live.robots[:2], r2))
    start = Message(START, 0, 0, 1)
    heard, _ = tick(live, (2, start))
    assert heard.robots[2].req_partner[pair] == 1
    forgotten, _ = tick(initial(SC), (2, start))  # every request at its cap R: none held
    assert forgotten.robots[2].req_partner[pair] == NONE


def test_a_requester_that_hears_a_lower_id_ask_for_its_box_takes_no_partner() -> None:
    """D26, spec/model.md 3b ``offer``: in the fixture ``late-lower-requester`` r1 asks first
    and r2 accepts it, then r0 asks for the same box. On every reachable transition in which a
    waiting requester hears an acceptance or a preparation report naming it while a lower id's
    request for its box is fresh (held from before, or heard earlier in the same sorted inbox),
    it stays without a partner: the lower id takes the helper. And such a transition exists."""
    sc = fixture("late-lower-requester")
    guarded = 0
    for before, choice, after in transitions(sc):
        for i, r in enumerate(before.robots):
            if r.phase != P_WAIT:
                continue
            box, tau = slot_task(sc, r.behaviour)[0], sc.robots[i].params.tau
            inbox = [before.channel[k].msg for k in choice.deliver]
            inbox = [
                msg
                for k, msg in zip(choice.deliver, inbox, strict=True)
                if before.channel[k].receiver == i
            ]
            offers = [m for m in inbox if m.a == i and m.box == box]
            lower = range(i)
            fresh = any(r.req_age[box * sc.n + k] + 1 < tau for k in lower) or any(
                m.kind == REQUEST and m.box == box and m.sender in lower for m in inbox
            )
            if (
                fresh
                and offers
                and all(m.kind in (ACCEPT, PREPARED) for m in offers)
                and not any(m.kind == READY and m.sender in lower for m in inbox)
            ):
                guarded += 1
                assert after.robots[i].partner == NONE
    assert guarded
