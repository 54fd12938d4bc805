"""One robot's update in one tick: step 3 of spec/model.md section 3, rule by rule.

:func:`update` runs the rules in the spec's order: 3a ageing, 3b hearing (one handler per
message kind, :data:`HEARING`), 3c partner liveness, 3d equation (1) (``motivation.py``), 3e
release and activation, 3f handshake progress, 3g write-back. An update reads only the robot's
own record, inbox, strength and search outcome (spec/model.md section 1, "Purity").
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final

from reference.scenario import HEAVY, Scenario

from .motivation import Factors, equation_1, requested
from .rules import Rules
from .state import (
    ACCEPT,
    DECLARE,
    IDLE,
    JOINTLY,
    NONE,
    P_H_JOINT,
    P_H_READY,
    P_H_SEARCH,
    P_IDLE,
    P_JOINT,
    P_PAIRED,
    P_SEARCH,
    P_TRY,
    P_WAIT,
    PREPARED,
    READY,
    REQUEST,
    REQUESTER_PHASES,
    SEARCH_PHASES,
    START,
    Message,
    RobotState,
    Update,
    help_slot,
    slot_task,
)


def update(
    scenario: Scenario,
    rules: Rules,
    i: int,
    r: RobotState,
    inbox: list[Message],
    strength: int,
    found: bool,
    outbox: list[Message],
    record: list[tuple[int, Factors]] | None,
) -> RobotState:
    """Robot i's next record from ``r`` and its sorted ``inbox`` (spec/model.md section 3,
    step 3); what it sends goes to ``outbox``, its factors of equation (1) to ``record``."""
    u = Update(scenario, rules, i, r, strength, found)
    ageing(u)
    for msg in inbox:
        HEARING[msg.kind](u, msg)
    partner_liveness(u)
    equation_1(u, record)
    release(u)
    if not activation(u):
        handshake_progress(u)
    return write_back(u, outbox)


# --- 3a. Ageing ----------------------------------------------------------------------------------
def ageing(u: Update) -> None:
    """3a (spec/model.md section 2.3, D7): every age grows by one, saturating at the largest
    value a rule compares it with; a robot not heard for tau is forgotten, and so is a request
    not heard for R, so that states alike are equal."""
    tau, phi, cap = u.tau, u.phi, u.request_cap
    for s in range(len(u.age)):
        u.age[s] = min(u.age[s] + 1, tau)
        u.tenure[s] = min(u.tenure[s] + 1, phi)
        if u.age[s] >= tau:
            u.by[s], u.tenure[s] = NONE, phi
    for pair in range(len(u.req_age)):
        u.req_age[pair] = min(u.req_age[pair] + 1, cap)
        u.reset_age[pair] = min(u.reset_age[pair] + 1, u.reset_period)
        if u.req_age[pair] >= cap:
            u.req_partner[pair], u.req_type[pair] = NONE, HEAVY
    u.active_age = min(u.active_age + 1, u.lam + 1)
    u.partner_age = min(u.partner_age + 1, tau)
    u.elapsed = u.elapsed + 1 if u.phase in SEARCH_PHASES else 0


# --- 3b. Hearing ---------------------------------------------------------------------------------
def hear(u: Update, slot: int, x: int) -> None:
    """3b ``hear(s, x)`` (D7): keep the lowest-id robot heard on the task; a new one starts an
    episode. (A robot silent for tau was forgotten in 3a, so ``by == NONE`` covers it.) Under
    rules that remember, x's first hearing on a push task ever is marked (D36, D38)."""
    if u.heard and slot < u.scenario.m and not u.heard[slot * u.n + x]:
        u.heard[slot * u.n + x] = 1
        u.first_heard[slot] = True
    if u.by[slot] == NONE or x < u.by[slot]:
        u.by[slot], u.age[slot], u.tenure[slot] = x, 0, 0
        u.new_episode[slot] = True
    elif u.by[slot] == x:
        u.age[slot] = 0


def offer(u: Update, x: int, box: int) -> None:
    """3b ``offer(x, j)`` (D11, D26): a helper presents itself to this robot as requester of
    ``box``; the first one heard becomes its partner, unless a lower id asks for the same box."""
    if u.phase not in REQUESTER_PHASES or box != u.own_box:
        return
    if u.partner == NONE and requested(u, box, u.i):
        return  # a lower id asks for help with my box too: it takes the helper (D26)
    if u.partner == NONE:
        u.partner, u.partner_age, u.phase = x, 0, P_PAIRED
        if u.rules.request_rebroadcast:
            u.sent.append(Message(REQUEST, u.i, box, u.record.rtype, x))
    elif u.partner == x:
        u.partner_age = 0


def hear_ready(u: Update, msg: Message) -> None:
    """3b, ``ready(x)`` (D19): x has left whatever it did; its requests end; a partner is lost."""
    x = msg.sender
    for s in range(len(u.by)):
        if u.by[s] == x:
            u.by[s], u.age[s], u.tenure[s] = NONE, u.tau, u.phi
    for j in range(u.scenario.m):
        u.req_age[j * u.n + x], u.req_partner[j * u.n + x] = u.request_cap, NONE
    if u.partner == x:
        u.partner, u.phase = NONE, P_WAIT


def hear_declare(u: Update, msg: Message) -> None:
    """3b, ``declare(x, j, a, b)`` (D13, D28): x is on push(j), or helps a with j; a declaration
    to me is an offer, and a helper pushing jointly puts its paired requester in joint."""
    x, box = msg.sender, msg.box
    if msg.a == NONE:
        hear(u, box, x)
    elif msg.a == u.i:
        offer(u, x, box)
        if msg.b == JOINTLY and u.partner == x and u.phase == P_PAIRED:
            u.phase = P_JOINT  # my partner pushes already: my start was heard (D28)
    else:
        hear(u, help_slot(u.scenario, box, msg.a), x)


def hear_request(u: Update, msg: Message) -> None:
    """3b, ``request(x, j, type, b)`` (D14, D25): x is on push(j) and asks for help, naming its
    partner b."""
    x, box = msg.sender, msg.box
    hear(u, box, x)
    pair = box * u.n + x
    u.req_age[pair], u.req_type[pair], u.req_partner[pair] = 0, msg.a, msg.b


def hear_accept(u: Update, msg: Message) -> None:
    """3b, ``accept(x, j, a)`` (D9, D11): an offer to me; to anyone else, x is on help(j, a) and
    the impatience reset for (j, a) is in force."""
    x, box = msg.sender, msg.box
    if msg.a == u.i:
        offer(u, x, box)
    else:
        hear(u, help_slot(u.scenario, box, msg.a), x)
        u.reset_age[box * u.n + msg.a] = 0


def hear_prepared(u: Update, msg: Message) -> None:
    """3b, ``prepared(x, j, a)`` (D27): a helper at the box; the requester answers its partner's
    with ``start`` and enters joint."""
    x, box = msg.sender, msg.box
    if msg.a != u.i:
        hear(u, help_slot(u.scenario, box, msg.a), x)
        return
    offer(u, x, box)
    chosen = u.partner == x or not u.rules.arbitration
    if chosen and u.phase in (P_PAIRED, P_JOINT) and box == u.own_box:
        u.sent.append(Message(START, u.i, box, x))
        u.phase = P_JOINT


def hear_start(u: Update, msg: Message) -> None:
    """3b, ``start(x, j, a)`` (D27): x is on push(j) with partner a; it starts me if I am a."""
    x, box = msg.sender, msg.box
    hear(u, box, x)
    if u.req_age[box * u.n + x] < u.request_cap:  # the start names the partner of a live request
        u.req_partner[box * u.n + x] = msg.a
    if msg.a == u.i and u.phase == P_H_READY and u.behaviour == help_slot(u.scenario, box, x):
        u.phase = P_H_JOINT


def hear_done(u: Update, msg: Message) -> None:
    """3b, ``done(x, j)`` (D20): box j is at the wall."""
    u.done[msg.box] = 1


HEARING: Final[tuple[Callable[[Update, Message], None], ...]] = (
    hear_ready,
    hear_declare,
    hear_request,
    hear_accept,
    hear_prepared,
    hear_start,
    hear_done,
)
"""3b (spec/model.md section 3, spec/handshake.md section 3): what hearing each of the seven
messages does, indexed by its kind. The inbox is sorted by (kind, sender, ...)."""


# --- 3c. Partner liveness ------------------------------------------------------------------------
def partner_liveness(u: Update) -> None:
    """3c (D12): a partner silent for tau is presumed stopped; the requester asks again."""
    if u.phase in (P_PAIRED, P_JOINT) and u.partner_age >= u.tau:
        u.partner, u.phase = NONE, P_WAIT
        if u.rules.request_rebroadcast:
            u.sent.append(Message(REQUEST, u.i, u.own_box, u.record.rtype, NONE))


# --- 3e. Release and activation ------------------------------------------------------------------
def release(u: Update) -> None:
    """3e, release (spec/motivation.md section 4, D19): an active slot that fell to 0 is left.
    A behaviour released in this tick says only ready: what hearing produced for it (a start,
    a request) is withdrawn, so no robot acts on a task its sender has left."""
    if u.behaviour != IDLE and u.motivation[u.behaviour] == 0:
        u.behaviour, u.phase, u.partner = IDLE, P_IDLE, NONE
        u.sent = [Message(READY, u.i)]


def activation(u: Update) -> bool:
    """3e, activation (spec/motivation.md section 4, D3, D18, D19): the slot of smallest key
    among those at theta activates, preempting the active one; the others are inhibited.
    Whether one activated."""
    u.send_age = min(u.record.send_age + 1, max(u.broadcast_period, u.request_period))
    m = u.motivation
    candidates = [s for s in range(len(m)) if s != u.behaviour and m[s] >= u.theta]
    if not candidates:
        return False
    best = min(candidates, key=lambda s: activation_key(u.scenario, u.i, s))
    if u.behaviour != IDLE:  # preemption
        m[u.behaviour] = 0
        u.sent = [Message(READY, u.i)]
    if u.rules.inhibition:
        for s in candidates:  # none has a higher priority than best (D3)
            if s != best:
                m[s] = 0
    u.behaviour, u.partner, u.active_age, u.send_age, u.elapsed = best, NONE, 0, 0, 0
    box, k = slot_task(u.scenario, best)
    if k == NONE:
        u.phase = P_SEARCH
        u.sent.append(Message(DECLARE, u.i, box, NONE))
    else:
        u.phase = P_H_SEARCH
        u.sent.append(Message(ACCEPT, u.i, box, k))
    return True


def activation_key(scenario: Scenario, i: int, slot: int) -> tuple[int, int, int, int]:
    """Tie-break among behaviours crossing theta in one tick (D3): higher priority first, help
    before own tasks, then boxes in an order rotated by the robot's index, then requester."""
    box, k = slot_task(scenario, slot)
    return (-scenario.boxes[box].priority, int(k == NONE), (box - i) % scenario.m, k)


# --- 3f. Handshake progress and periodic sends ---------------------------------------------------
def handshake_progress(u: Update) -> None:
    """3f (spec/handshake.md section 2, D13, D22, D27): an active robot that did not activate
    moves on when its search ends, and re-broadcasts its phase's message every period."""
    if u.behaviour == IDLE:
        return
    box, k = slot_task(u.scenario, u.behaviour)
    if u.found and u.phase == P_SEARCH:
        u.phase = P_TRY
    elif u.found and u.phase == P_H_SEARCH:
        u.phase, u.send_age = P_H_READY, 0
        u.sent.append(Message(PREPARED, u.i, box, k))
    period = u.request_period if requesting(u.rules, u.phase) else u.broadcast_period
    periodic = periodic_message(u.rules, u.i, u.phase, box, k, u.record.rtype, u.partner)
    if any(msg.kind == periodic.kind for msg in u.sent):
        u.send_age = 0
    elif u.send_age >= period:
        u.send_age = 0
        if periodic.kind != REQUEST or (u.rules.help and u.rules.request_rebroadcast):
            u.sent.append(periodic)


def requesting(rules: Rules, phase: int) -> bool:
    """Whether a robot in ``phase`` re-broadcasts a help request: in the requester phases,
    unless the rules have it declare its task there instead (D13, D35)."""
    return phase in REQUESTER_PHASES and rules.wait_requests


def periodic_message(
    rules: Rules, i: int, phase: int, box: int, k: int, rtype: int, partner: int
) -> Message:
    """The message an active robot re-broadcasts every period in each phase (D13, D28); a
    robot in a requester phase that does not request declares its task (D35)."""
    if requesting(rules, phase):
        return Message(REQUEST, i, box, rtype, partner)
    if phase == P_H_READY:
        return Message(PREPARED, i, box, k)
    if phase == P_H_JOINT:
        return Message(DECLARE, i, box, k, JOINTLY)
    return Message(DECLARE, i, box, k)


# --- 3g. Write-back ------------------------------------------------------------------------------
def write_back(u: Update, outbox: list[Message]) -> RobotState:
    """3g (spec/model.md section 2.3, "Normalisation"): the new record, with the fields that
    carry no information set to fixed values; what the update sent goes to the outbox."""
    outbox.extend(u.sent)
    active = u.behaviour != IDLE
    return RobotState(
        behaviour=u.behaviour,
        phase=u.phase,
        elapsed=u.elapsed if u.phase in SEARCH_PHASES else 0,
        active_age=u.active_age if active else 0,
        send_age=u.send_age if active else 0,
        partner=u.partner,
        partner_age=u.partner_age if u.partner != NONE else u.tau,
        rtype=u.record.rtype if u.phase in REQUESTER_PHASES else HEAVY,
        m=tuple(u.motivation),
        done=tuple(u.done),
        by=tuple(u.by),
        age=tuple(u.age),
        tenure=tuple(u.tenure),
        req_age=tuple(u.req_age),
        req_partner=tuple(u.req_partner),
        req_type=tuple(u.req_type),
        reset_age=tuple(u.reset_age),
        heard=tuple(u.heard),
    )
