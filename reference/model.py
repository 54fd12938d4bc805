"""The transition function of help-supporting ALLIANCE (spec/model.md).

One tick is one transition. ``step(scenario, state, choice)`` is the whole semantics: the
environment's ``choice`` (faults, search outcomes, message deliveries and losses) is applied,
then every live robot updates deterministically from its own state and the messages it received
(equation (1) and the handshake automaton), then the world moves the boxes and the robots sense
the outcome. ``choices`` lists every choice the environment has in a state, in a fixed order;
``successors`` pairs each with its next state. The simulator, the explorer and the oracle all
drive these three functions; nothing else in the project knows a rule of the model.

States are nested NamedTuples of ints: immutable, hashable, comparable, and cheap to copy.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator, Sequence
from typing import NamedTuple

from reference.scenario import FAULT, HEAVY, Params, Scenario

# --- messages: Asama's seven procedures (spec/handshake.md section 1) -------------------------
READY, DECLARE, REQUEST, ACCEPT, PREPARED, START, DONE = range(7)
MESSAGE_KINDS = ("ready", "declare", "request", "accept", "prepared", "start", "done")
MUTANTS = {
    "no-impatience-reset": "the impatience reset never zeroes motivation (D9 dropped)",
    "no-arbitration": "the requester does not choose: every acceptor is started and keeps helping",
    "parker-suppression": "Parker's suppression: an active behaviour suppresses every other",
    "no-help-boost": "the (1 + Help_Request) factor of equation (1) is removed",
    "single-help-request": "the help request is sent once, never re-broadcast",
    "no-help": "plain ALLIANCE: no help requests, no help behaviours; replacement only",
    "no-give-up": "acquiescence never gives up after lambda",
    "no-saturation": "motivation is not capped at theta (D15 dropped)",
    "no-inhibition": "an activation does not suppress the other candidates at once (D18 dropped)",
    "solo-heavy": "one robot moves any box alone, whatever its weight (D2 dropped)",
    "late-delivery": "a copy may be held one tick past d_max (the channel bound broken)",
}
"""Named variants of the rules, each breaking one (spec/checking.md section 4). The model
itself is ``scenario.mutant == ""``; every mutant is a test of the properties, never a model."""

NONE = -1
"""The empty value of a robot-valued field (no partner, no requester, nobody heard)."""
JOINTLY = 1
"""``declare.b`` of a helper that pushes jointly: its requester must be in joint too (D28)."""


class Message(NamedTuple):
    """A broadcast. ``a`` and ``b`` depend on ``kind`` (spec/handshake.md section 1):

    ready(sender); declare(sender, box, a=requester helped or NONE, b=JOINTLY while the helper
    pushes in help-joint, else NONE);
    request(sender, box, a=request type, b=partner or NONE); accept(sender, box, a=requester);
    prepared(sender, box, a=requester); start(sender, box, a=helper); done(sender, box).
    """

    kind: int
    sender: int
    box: int = NONE
    a: int = NONE
    b: int = NONE


class Copy(NamedTuple):
    """One receiver's copy of a broadcast, in flight for ``age`` ticks past the earliest."""

    receiver: int
    msg: Message
    age: int


# --- robot state (spec/model.md section 2) ----------------------------------------------------
IDLE = -1
(
    P_IDLE,
    P_SEARCH,
    P_TRY,
    P_PUSH,
    P_WAIT,
    P_PAIRED,
    P_JOINT,
    P_H_SEARCH,
    P_H_READY,
    P_H_JOINT,
) = range(10)
PHASES = (
    "idle",
    "search",
    "try",
    "push",
    "wait",
    "paired",
    "joint",
    "help-search",
    "help-ready",
    "help-joint",
)
SOLO_PHASES = (P_SEARCH, P_TRY, P_PUSH)
REQUESTER_PHASES = (P_WAIT, P_PAIRED, P_JOINT)
SEARCH_PHASES = (P_SEARCH, P_H_SEARCH)


class RobotState(NamedTuple):
    """What robot i is doing and what it has heard.

    Slots index behaviours: slot j < m is push(j), robot i's own task on box j (Parker's
    m_ij); slot m + j*n + k is help(j, k), helping robot k with box j (equation (1)'s m_ijk).
    ``by``, ``age`` and ``tenure`` are per slot; the ``req_*`` and ``reset_age`` fields are per
    help pair (j, k), index j*n + k. Every age saturates at the largest value a rule compares
    it with, so the state space stays finite (spec/model.md section 2.3).
    """

    behaviour: int  # active slot, or IDLE
    phase: int
    elapsed: int  # ticks spent searching in the current search phase
    active_age: int  # ticks since activation, saturating at lambda + 1
    send_age: int  # ticks since the last periodic broadcast, saturating at its period
    partner: int  # a requester's chosen helper, or NONE
    partner_age: int  # ticks since the partner was heard, saturating at tau
    rtype: int  # the type of the robot's own help request
    m: tuple[int, ...]  # motivation per slot
    done: tuple[int, ...]  # per box: 1 once the robot knows the box is at the wall
    by: tuple[int, ...]  # per slot: lowest-id other robot heard on that task, or NONE
    age: tuple[int, ...]  # per slot: ticks since ``by`` was heard, saturating at tau
    tenure: tuple[int, ...]  # per slot: ticks since ``by``'s episode began, saturating at phi
    req_age: tuple[int, ...]  # per pair: ticks since request(j) of k was heard
    req_partner: tuple[int, ...]  # per pair: the partner named by k's latest request
    req_type: tuple[int, ...]  # per pair: the type of k's latest request
    reset_age: tuple[int, ...]  # per pair: ticks since an acceptance for (j, k) was heard


class State(NamedTuple):
    robots: tuple[RobotState, ...]
    remaining: tuple[int, ...]  # per box: pushes left to the wall
    strength: tuple[int, ...]  # per robot: current strength (faults lower it)
    alive: tuple[int, ...]  # per robot: 0 once crashed
    fired: tuple[int, ...]  # per fault: 1 once injected
    channel: tuple[Copy, ...]  # sorted
    losses_left: int
    clock: int  # ticks taken, saturating past the last finite fault-window bound


class Choice(NamedTuple):
    """The environment's resolution of one tick (spec/model.md section 4).

    ``faults``: indices of scenario faults injected now; ``found``: robots whose search ends
    now; ``deliver`` and ``lose``: indices into ``state.channel``. Copies in neither are held.
    """

    faults: tuple[int, ...] = ()
    found: tuple[int, ...] = ()
    deliver: tuple[int, ...] = ()
    lose: tuple[int, ...] = ()


class Options(NamedTuple):
    """What the environment may do in a state, item by item; ``choices`` is their product.

    ``faults``: (fault, forced); ``found``: (robot, forced); ``copies``: (index, can_hold,
    can_lose). A forced fault or search must happen; a copy that cannot be held must be
    delivered or lost.
    """

    faults: tuple[tuple[int, bool], ...]
    found: tuple[tuple[int, bool], ...]
    copies: tuple[tuple[int, bool, bool], ...]
    losses_left: int


class Factors(NamedTuple):
    """The factors of equation (1) for one slot at one tick (spec/motivation.md section 3)."""

    slot: int
    previous: int
    impatience: int
    sensory_feedback: int
    activity_suppression: int
    impatience_reset: int
    help_request: int
    acquiescence: int
    motivation: int


# --- small helpers ------------------------------------------------------------------------------
def help_slot(scenario: Scenario, box: int, requester: int) -> int:
    return scenario.m + box * scenario.n + requester


def slot_task(scenario: Scenario, slot: int) -> tuple[int, int]:
    """(box, requester) of a slot; requester is NONE for push slots."""
    if slot < scenario.m:
        return slot, NONE
    box, requester = divmod(slot - scenario.m, scenario.n)
    return box, requester


def slot_name(scenario: Scenario, slot: int) -> str:
    if slot == IDLE:
        return "idle"
    box, requester = slot_task(scenario, slot)
    if requester == NONE:
        return f"push {scenario.boxes[box].name}"
    return f"help {scenario.boxes[box].name} of {scenario.robots[requester].name}"


def search_window(scenario: Scenario, robot: int, box: int) -> tuple[int, int]:
    """Ticks a search takes, scaled by speed (spec/world.md section 3)."""
    lo, hi = scenario.boxes[box].search
    speed = scenario.robots[robot].speed
    return max(1, -(-lo // speed)), max(1, -(-hi // speed))


def clock_cap(scenario: Scenario) -> int:
    bounds = [b for f in scenario.faults for b in f.window if b is not None]
    return max(bounds) + 1 if bounds else 0


def _request_cap(p: Params) -> int:
    return max(p.tau, p.help_interval)


# --- initial state ------------------------------------------------------------------------------
def blank_robot(scenario: Scenario, i: int) -> RobotState:
    """Robot i knowing nothing and doing nothing: at tick 0, and once it has crashed."""
    n, m = scenario.n, scenario.m
    slots, pairs = m + m * n, m * n
    p = scenario.robots[i].params
    return RobotState(
        behaviour=IDLE,
        phase=P_IDLE,
        elapsed=0,
        active_age=0,
        send_age=0,
        partner=NONE,
        partner_age=p.tau,
        rtype=HEAVY,
        m=(0,) * slots,
        done=(0,) * m,
        by=(NONE,) * slots,
        age=(p.tau,) * slots,
        tenure=(p.phi,) * slots,
        req_age=(_request_cap(p),) * pairs,
        req_partner=(NONE,) * pairs,
        req_type=(HEAVY,) * pairs,
        reset_age=(p.reset_period,) * pairs,
    )


def initial(scenario: Scenario) -> State:
    """The state at tick 0: every robot idle and ready, every motivation 0 (m(0) = 0)."""
    n = scenario.n
    return State(
        robots=tuple(blank_robot(scenario, i) for i in range(n)),
        remaining=tuple(b.distance for b in scenario.boxes),
        strength=tuple(r.strength for r in scenario.robots),
        alive=(1,) * n,
        fired=(0,) * len(scenario.faults),
        channel=(),
        losses_left=scenario.channel.loss_budget,
        clock=0,
    )


def is_terminal(state: State) -> bool:
    """The mission is over: every box is at the wall, or no robot is left (spec/model.md 5)."""
    return not any(state.remaining) or not any(state.alive)


# --- the environment ------------------------------------------------------------------------------
def options(scenario: Scenario, state: State) -> Options:
    """Every nondeterministic item of the next tick, in a fixed order (spec/model.md 4)."""
    if is_terminal(state):
        return Options((), (), (), 0)
    tick = state.clock + 1
    faults = []
    for f, fault in enumerate(scenario.faults):
        lo, hi = fault.window
        if state.fired[f] or not state.alive[fault.robot] or tick < lo:
            continue
        if hi is not None and tick > hi:
            continue
        faults.append((f, fault.forced))
    found = []
    for i, r in enumerate(state.robots):
        if state.alive[i] and r.phase in SEARCH_PHASES:
            lo, hi = search_window(scenario, i, slot_task(scenario, r.behaviour)[0])
            e = r.elapsed + 1
            if e >= lo:
                found.append((i, e >= hi))
    ch = scenario.channel
    can_lose = state.losses_left > 0
    copies = []
    hold_until = ch.delay_max + (scenario.mutant == "late-delivery")
    for idx, c in enumerate(state.channel):
        if c.age >= ch.delay_min:
            copies.append((idx, c.age < hold_until, can_lose))
    return Options(tuple(faults), tuple(found), tuple(copies), state.losses_left)


def choices(scenario: Scenario, state: State) -> list[Choice]:
    """All environment choices, in the documented order (spec/model.md section 4.2).

    Items vary like an odometer, the last copy fastest; each fault is first not injected, then
    injected; each search first ends, then goes on; each copy is first delivered, then held,
    then lost. Forced items have one option. At most ``losses_left`` copies are lost.
    """
    return list(iter_choices(scenario, state))


def iter_choices(
    scenario: Scenario,
    state: State,
    may_deliver: Callable[[Copy], bool] | None = None,
    lose_late: bool = False,
) -> Iterator[Choice]:
    """``choices`` one at a time, so a search that needs only the first few (the oracle's,
    depth first) never builds the whole product. With ``may_deliver``, only the choices that
    deliver no copy it refuses; with ``lose_late``, only those that lose no copy that could
    still be held; both in the same order. They are the oracle's ways to skip choices a log
    cannot tell apart from others or rules out, without generating them
    (spec/conformance.md section 2)."""
    if is_terminal(state):
        return
    opts = options(scenario, state)
    fault_opts = [((f,),) if forced else ((), (f,)) for f, forced in opts.faults]
    found_opts = [((i,),) if forced else ((i,), ()) for i, forced in opts.found]
    copy_opts = []
    for idx, can_hold, can_lose in opts.copies:
        o: list[tuple[int, int]] = []
        if may_deliver is None or may_deliver(state.channel[idx]):
            o.append((idx, 0))
        if can_hold:
            o.append((idx, 1))
        if can_lose and not (lose_late and can_hold):
            o.append((idx, 2))
        copy_opts.append(o)
    for fs in itertools.product(*fault_opts):
        faults = tuple(f for part in fs for f in part)
        for gs in itertools.product(*found_opts):
            found = tuple(i for part in gs for i in part)
            for deliver, lose in _copy_combinations(copy_opts, opts.losses_left):
                yield tuple.__new__(Choice, (faults, found, deliver, lose))  # fast: see _copy


def _copy_combinations(
    copy_opts: list[list[tuple[int, int]]], budget: int
) -> Iterator[tuple[tuple[int, ...], tuple[int, ...]]]:
    """(deliver, lose) of every combination of copy options with at most ``budget`` losses,
    in odometer order (the last copy fastest): the order of ``itertools.product`` with the
    over-budget combinations left out, but never generated, so a state with many copies in
    flight and a small budget costs what it has, not 3**copies."""
    # A copy's options end with its loss when it may be lost (an option list may be empty).
    if sum(1 for o in copy_opts if o and o[-1][1] == 2) <= budget:
        # No combination is over budget: the product itself, which halves what a choice
        # costs on the bench's rungs (every yield of the recursion climbs a generator per copy).
        for combo in itertools.product(*copy_opts):
            yield (
                tuple([idx for idx, what in combo if what == 0]),
                tuple([idx for idx, what in combo if what == 2]),
            )
        return
    picks: list[tuple[int, int]] = []

    def extend(k: int, losses: int) -> Iterator[tuple[tuple[int, ...], tuple[int, ...]]]:
        if k == len(copy_opts):
            yield (
                tuple(idx for idx, what in picks if what == 0),
                tuple(idx for idx, what in picks if what == 2),
            )
            return
        for idx, what in copy_opts[k]:
            if what == 2 and losses == budget:
                continue
            picks.append((idx, what))
            yield from extend(k + 1, losses + (what == 2))
            picks.pop()

    yield from extend(0, 0)


def successors(scenario: Scenario, state: State) -> list[tuple[Choice, State]]:
    """``[(choice, step(scenario, state, choice)) for choice in choices(...)]``.

    The choices of one state mostly differ in a few copies, so most robots see the same
    inbox under many of them; a memo per robot shared across the choices lets each robot
    decide once per distinct input instead of once per choice. It caches ``_decide``, a pure
    function, and changes no result.
    """
    memo: list[Memo] = [{} for _ in state.robots]
    return [(c, step(scenario, state, c, memo=memo)) for c in choices(scenario, state)]


Memo = dict[tuple[tuple[Message, ...], int, bool], tuple[RobotState, tuple[Message, ...]]]
"""The decisions of one robot from one record: (inbox, strength, whether its search ended)
to (its next record, the messages it sent)."""


def _copy(receiver: int, msg: Message, age: int) -> Copy:
    """``Copy(receiver, msg, age)``, made as a named tuple's own constructor makes it but
    without its Python-level call: compiled, that call was a third of a tick's time."""
    return tuple.__new__(Copy, (receiver, msg, age))


# --- one tick ------------------------------------------------------------------------------------
def step(
    scenario: Scenario,
    state: State,
    choice: Choice,
    record: list[tuple[int, Factors]] | None = None,
    memo: Sequence[Memo] | None = None,
    sent: list[Message] | None = None,
) -> State:
    """The state one tick later under ``choice`` (spec/model.md section 3).

    ``record``, when given, receives ``(robot, factors)`` for every slot of every live robot
    (but its help slots for itself); ``sent`` receives every message broadcast in the tick, in
    order (the channel shows no broadcast that nobody is alive to receive). Neither changes
    the result. ``memo[i]`` caches the decisions of robot ``i`` from its record in ``state``,
    so it serves every call in which that robot's record is equal: ``successors`` passes
    fresh ones per state, the explorer keeps one per distinct record. It is ignored with
    ``record``.
    """
    n = scenario.n
    alive = list(state.alive)
    strength = list(state.strength)
    fired = list(state.fired)
    robots = list(state.robots)
    # 1. faults (spec/world.md section 5)
    for f in choice.faults:
        fault = scenario.faults[f]
        fired[f] = 1
        if fault.kind == "crash":
            alive[fault.robot] = 0
            robots[fault.robot] = blank_robot(scenario, fault.robot)  # nothing of it matters
        else:
            strength[fault.robot] = min(strength[fault.robot], fault.strength)
    # 2. the channel (spec/world.md section 4)
    inbox: list[list[Message]] = [[] for _ in range(n)]
    deliver, lose = set(choice.deliver), set(choice.lose)
    channel: list[Copy] = []
    lost = 0
    for idx, c in enumerate(state.channel):
        if not alive[c.receiver]:
            continue  # a copy to a robot that crashed vanishes; it is not a loss
        if idx in deliver:
            inbox[c.receiver].append(c.msg)
        elif idx in lose:
            lost += 1
        else:
            channel.append(_copy(c.receiver, c.msg, c.age + 1))
    # 3. every live robot decides (spec/motivation.md, spec/handshake.md)
    found = set(choice.found)
    outbox: list[Message] = []
    for i in range(n):
        if not alive[i]:
            continue
        inbox[i].sort()
        if memo is None or record is not None:
            robots[i] = _decide(
                scenario, i, robots[i], inbox[i], strength[i], i in found, outbox, record
            )
            continue
        mine = memo[i]
        key = (tuple(inbox[i]), strength[i], i in found)
        if key not in mine:
            said: list[Message] = []
            decided = _decide(scenario, i, robots[i], inbox[i], strength[i], key[2], said, None)
            mine[key] = (decided, tuple(said))
        robots[i], sent_now = mine[key]
        outbox.extend(sent_now)
    # 4. the world moves the boxes (spec/world.md section 2)
    remaining = list(state.remaining)
    moved = _push(scenario, robots, alive, strength, remaining)
    # 5. pushers sense the outcome
    for i in range(n):
        if alive[i] and robots[i].phase in (P_TRY, P_PUSH, P_JOINT, P_H_JOINT):
            robots[i] = _sense(scenario, i, robots[i], moved, remaining, outbox)
    if sent is not None:
        sent.extend(outbox)
    for msg in outbox:
        for k in range(n):
            if k != msg.sender and alive[k]:
                channel.append(_copy(k, msg, 0))
    channel.sort()
    return tuple.__new__(  # State(robots=..., clock=...), without the Python-level call
        State,
        (
            tuple(robots),
            tuple(remaining),
            tuple(strength),
            tuple(alive),
            tuple(fired),
            tuple(channel),
            state.losses_left - lost,  # losses_left
            min(state.clock + 1, clock_cap(scenario)) if scenario.faults else 0,  # clock
        ),
    )


def _decide(
    scenario: Scenario,
    i: int,
    r: RobotState,
    inbox: list[Message],
    strength: int,
    found: bool,
    outbox: list[Message],
    record: list[tuple[int, Factors]] | None,
) -> RobotState:
    """Robot i's update for one tick: hear, evaluate equation (1), select, act."""
    n, m = scenario.n, scenario.m
    p = scenario.robots[i].params
    tau, phi = p.tau, p.phi
    req_cap = _request_cap(p)
    behaviour, phase = r.behaviour, r.phase
    partner = r.partner
    mutant = scenario.mutant
    # 3a. time passes: every age grows, saturating (spec/model.md section 2.3)
    by = list(r.by)
    age = [min(a + 1, tau) for a in r.age]
    tenure = [min(a + 1, phi) for a in r.tenure]
    req_age = [min(a + 1, req_cap) for a in r.req_age]
    req_partner = list(r.req_partner)
    req_type = list(r.req_type)
    reset_age = [min(a + 1, p.reset_period) for a in r.reset_age]
    done = list(r.done)
    active_age = min(r.active_age + 1, p.lam + 1)
    partner_age = min(r.partner_age + 1, tau)
    elapsed = r.elapsed + 1 if phase in SEARCH_PHASES else 0
    # A robot not heard for tau is nobody: forgetting it keeps equal states equal (D7).
    for s, a in enumerate(age):
        if a >= tau:
            by[s], tenure[s] = NONE, phi
    for pair, a in enumerate(req_age):
        if a >= req_cap:
            req_partner[pair], req_type[pair] = NONE, HEAVY
    new_episode = [False] * len(by)
    sent: list[Message] = []
    own_box = slot_task(scenario, behaviour)[0] if behaviour != IDLE else NONE

    def hear(slot: int, x: int) -> None:
        # Keep the lowest-id robot heard on the task; a new one starts an episode (D7).
        # (A robot silent for tau was forgotten above, so by == NONE covers that case.)
        if by[slot] == NONE or x < by[slot]:
            by[slot], age[slot], tenure[slot] = x, 0, 0
            new_episode[slot] = True
        elif by[slot] == x:
            age[slot] = 0

    def offer(x: int, box: int) -> None:
        # A helper for my request: the first one heard becomes my partner (D11).
        nonlocal partner, partner_age, phase
        if phase not in REQUESTER_PHASES or box != own_box:
            return
        if partner == NONE and _requested(req_age, box, i, n, tau, below=i):
            return  # a lower id asks for help with my box too: it takes the helper (D26)
        if partner == NONE:
            partner, partner_age, phase = x, 0, P_PAIRED
            if mutant != "single-help-request":
                sent.append(Message(REQUEST, i, box, r.rtype, x))
        elif partner == x:
            partner_age = 0

    # 3b. hear (spec/handshake.md section 3): inbox is sorted by (kind, sender, ...)
    for msg in inbox:
        kind, x, box = msg.kind, msg.sender, msg.box
        if kind == READY:
            for s in range(len(by)):
                if by[s] == x:
                    by[s], age[s], tenure[s] = NONE, tau, phi
            for j in range(m):
                req_age[j * n + x], req_partner[j * n + x] = req_cap, NONE
            if partner == x:
                partner, phase = NONE, P_WAIT
        elif kind == DECLARE:
            if msg.a == NONE:
                hear(box, x)
            elif msg.a == i:
                offer(x, box)
                if msg.b == JOINTLY and partner == x and phase == P_PAIRED:
                    phase = P_JOINT  # my partner pushes already: my start was heard (D28)
            else:
                hear(help_slot(scenario, box, msg.a), x)
        elif kind == REQUEST:
            hear(box, x)
            pair = box * n + x
            req_age[pair], req_type[pair], req_partner[pair] = 0, msg.a, msg.b
        elif kind == ACCEPT:
            if msg.a == i:
                offer(x, box)
            else:
                hear(help_slot(scenario, box, msg.a), x)
                reset_age[box * n + msg.a] = 0
        elif kind == PREPARED:
            if msg.a != i:
                hear(help_slot(scenario, box, msg.a), x)
            else:
                offer(x, box)
                chosen = partner == x or mutant == "no-arbitration"
                if chosen and phase in (P_PAIRED, P_JOINT) and box == own_box:
                    sent.append(Message(START, i, box, x))
                    phase = P_JOINT
        elif kind == START:
            hear(box, x)
            if req_age[box * n + x] < req_cap:  # the start names the partner of a live request
                req_partner[box * n + x] = msg.a
            if msg.a == i and phase == P_H_READY and behaviour == help_slot(scenario, box, x):
                phase = P_H_JOINT
        elif kind == DONE:
            done[box] = 1
    # 3c. a partner silent for tau is presumed stopped (D12)
    if phase in (P_PAIRED, P_JOINT) and partner_age >= tau:
        partner, phase = NONE, P_WAIT
        if mutant != "single-help-request":
            sent.append(Message(REQUEST, i, own_box, r.rtype, NONE))

    # 3d. equation (1) for every slot (spec/motivation.md section 3)
    active_priority = scenario.boxes[own_box].priority if behaviour != IDLE else -1
    motivation = list(r.m)
    for s in range(len(motivation)):
        box, k = slot_task(scenario, s)
        if k == i:
            continue  # nobody helps itself
        active = s == behaviour
        pair = box * n + k  # meaningful for help slots only
        # impatience: slow while another robot is on the task within its allowance (D8)
        slow = by[s] != NONE and age[s] < tau and tenure[s] < phi
        impatience = p.delta_slow if slow else p.delta_fast
        if k != NONE:
            impatience *= (
                scenario.boxes[box].criticality
                * scenario.robots[i].efficiency
                * p.type_weight[req_type[pair]]
            )
        # sensory feedback (D4, D5)
        if done[box] or strength <= 0 or (k != NONE and mutant == "no-help"):
            sf = 0
        elif k == NONE:
            sf = int(active or not _requested(req_age, box, i, n, tau))
        else:
            named = req_partner[pair] in (NONE, i) or mutant == "no-arbitration"
            lowest = not _requested(req_age, box, i, n, tau, below=k)  # D26
            sf = int(req_age[pair] < tau and named and lowest)
        # activity suppression, priority-based (D6); a requester left waiting may help a
        # lower id with a task of equal priority: at once on its own box, after psi on another
        # (D29)
        priority = scenario.boxes[box].priority
        supp = int(
            behaviour == IDLE
            or active
            or (
                mutant != "parker-suppression"
                and (
                    priority > active_priority
                    or (
                        priority == active_priority
                        and phase == P_WAIT
                        and NONE != k < i
                        and (box == own_box or active_age > p.psi)
                    )
                )
            )
        )
        # impatience reset: Parker's at a first hearing, help's for reset_period (D9)
        if active or mutant == "no-impatience-reset":
            reset = 1
        elif k == NONE:
            reset = int(not new_episode[s])
        else:
            reset = int(reset_age[pair] >= p.reset_period)
        help_request = p.help_value if k != NONE and req_age[pair] < p.help_interval else 0
        # acquiescence (D10)
        yields = (
            active_age > p.psi
            and by[s] != NONE
            and by[s] < i
            and age[s] < tau
            and (k == NONE or req_partner[pair] != i)
        )
        gives_up = active_age > p.lam and mutant != "no-give-up"
        acq = int(not (active and (gives_up or yields)))
        boost = 1 if mutant == "no-help-boost" else 1 + help_request
        value = (r.m[s] + impatience) * sf * supp * reset * boost * acq
        motivation[s] = value if mutant == "no-saturation" else min(p.theta, value)
        if record is not None:
            factors = Factors(
                s, r.m[s], impatience, sf, supp, reset, help_request, acq, motivation[s]
            )
            record.append((i, factors))

    # 3e. release and activation (spec/motivation.md section 4)
    # A behaviour released in this tick says only ready: what hearing produced for it (a
    # start, a request) is withdrawn, so no robot acts on a task its sender has left (D19).
    if behaviour != IDLE and motivation[behaviour] == 0:
        behaviour, phase, partner = IDLE, P_IDLE, NONE
        sent = [Message(READY, i)]
    candidates = [s for s in range(len(motivation)) if s != behaviour and motivation[s] >= p.theta]
    send_age = min(r.send_age + 1, max(p.broadcast_period, p.request_period))
    if candidates:
        best = min(candidates, key=lambda s: _activation_key(scenario, i, s))
        if behaviour != IDLE:
            motivation[behaviour] = 0
            sent = [Message(READY, i)]
        for s in candidates:  # none has a higher priority than best (D3)
            if s != best and mutant != "no-inhibition":
                motivation[s] = 0
        behaviour, partner, active_age, send_age, elapsed = best, NONE, 0, 0, 0
        box, k = slot_task(scenario, best)
        if k == NONE:
            phase = P_SEARCH
            sent.append(Message(DECLARE, i, box, NONE))
        else:
            phase = P_H_SEARCH
            sent.append(Message(ACCEPT, i, box, k))
    # 3f. the handshake moves on (spec/handshake.md section 2)
    elif behaviour != IDLE:
        box, k = slot_task(scenario, behaviour)
        if found and phase == P_SEARCH:
            phase = P_TRY
        elif found and phase == P_H_SEARCH:
            phase, send_age = P_H_READY, 0
            sent.append(Message(PREPARED, i, box, k))
        period = p.request_period if phase in REQUESTER_PHASES else p.broadcast_period
        periodic = _periodic(i, phase, box, k, r.rtype, partner)
        if any(msg.kind == periodic.kind for msg in sent):
            send_age = 0
        elif send_age >= period:
            send_age = 0
            if not (periodic.kind == REQUEST and mutant in ("single-help-request", "no-help")):
                sent.append(periodic)
    outbox.extend(sent)
    return RobotState(
        behaviour=behaviour,
        phase=phase,
        elapsed=elapsed if phase in SEARCH_PHASES else 0,
        active_age=active_age if behaviour != IDLE else 0,
        send_age=send_age if behaviour != IDLE else 0,
        partner=partner,
        partner_age=partner_age if partner != NONE else tau,
        rtype=r.rtype if phase in REQUESTER_PHASES else HEAVY,
        m=tuple(motivation),
        done=tuple(done),
        by=tuple(by),
        age=tuple(age),
        tenure=tuple(tenure),
        req_age=tuple(req_age),
        req_partner=tuple(req_partner),
        req_type=tuple(req_type),
        reset_age=tuple(reset_age),
    )


def _requested(
    req_age: list[int], box: int, i: int, n: int, tau: int, below: int | None = None
) -> bool:
    """Another robot's help request for ``box`` (from an id below ``below``, if given) was
    heard within tau."""
    return any(req_age[box * n + k] < tau for k in range(n if below is None else below) if k != i)


def _activation_key(scenario: Scenario, i: int, slot: int) -> tuple[int, int, int, int]:
    """Tie-break among behaviours crossing theta in one tick (D3): higher priority first, help
    before own tasks, then boxes in an order rotated by the robot's index, then requester."""
    box, k = slot_task(scenario, slot)
    return (-scenario.boxes[box].priority, int(k == NONE), (box - i) % scenario.m, k)


def _periodic(i: int, phase: int, box: int, k: int, rtype: int, partner: int) -> Message:
    """The message an active robot re-broadcasts every period in each phase (D13)."""
    if phase in REQUESTER_PHASES:
        return Message(REQUEST, i, box, rtype, partner)
    if phase == P_H_READY:
        return Message(PREPARED, i, box, k)
    if phase == P_H_JOINT:
        return Message(DECLARE, i, box, k, JOINTLY)
    return Message(DECLARE, i, box, k)


def _push(
    scenario: Scenario,
    robots: list[RobotState],
    alive: list[int],
    strength: list[int],
    remaining: list[int],
) -> list[bool]:
    """Move every box that is pushed validly this tick (spec/world.md section 2, D2)."""
    pushers: list[list[int]] = [[] for _ in scenario.boxes]
    for i, r in enumerate(robots):
        if alive[i] and r.phase in (P_TRY, P_PUSH, P_JOINT, P_H_JOINT):
            pushers[slot_task(scenario, r.behaviour)[0]].append(i)
    moved = [False] * scenario.m
    for j, who in enumerate(pushers):
        if remaining[j] == 0 or not who:
            continue
        weight = scenario.boxes[j].weight
        if len(who) == 1:
            (i,) = who
            strong = strength[i] >= weight or scenario.mutant == "solo-heavy"
            ok = robots[i].phase in (P_TRY, P_PUSH) and strong
        elif len(who) == 2:
            a, b = who
            if robots[b].phase == P_JOINT:
                a, b = b, a
            ok = (
                robots[a].phase == P_JOINT
                and robots[a].partner == b
                and robots[b].phase == P_H_JOINT
                and robots[b].behaviour == help_slot(scenario, j, a)
                and strength[a] + strength[b] >= weight
            )
        else:
            ok = False
        if ok:
            remaining[j] -= 1
            moved[j] = True
    return moved


def _sense(
    scenario: Scenario,
    i: int,
    r: RobotState,
    moved: list[bool],
    remaining: list[int],
    outbox: list[Message],
) -> RobotState:
    """A pusher sees whether its box moved and whether it reached the wall (D1, D14)."""
    box, k = slot_task(scenario, r.behaviour)
    if remaining[box] == 0:
        # The task is over: what this robot said for it in this tick is withdrawn (D19, D20).
        outbox[:] = [msg for msg in outbox if msg.sender != i]
        if k == NONE:
            outbox.append(Message(DONE, i, box))
        outbox.append(Message(READY, i))
        m = list(r.m)
        m[r.behaviour] = 0
        done = list(r.done)
        done[box] = 1
        return r._replace(
            behaviour=IDLE,
            phase=P_IDLE,
            partner=NONE,
            partner_age=scenario.robots[i].params.tau,
            active_age=0,
            send_age=0,
            rtype=HEAVY,
            m=tuple(m),
            done=tuple(done),
        )
    if moved[box]:
        return r._replace(phase=P_PUSH) if r.phase == P_TRY else r
    if r.phase in (P_TRY, P_PUSH):
        rtype = HEAVY if r.phase == P_TRY else FAULT
        if scenario.mutant != "no-help":
            outbox.append(Message(REQUEST, i, box, rtype, NONE))
        return r._replace(phase=P_WAIT, rtype=rtype, send_age=0)
    return r
