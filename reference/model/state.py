"""What a state is (spec/model.md section 2) and the state at tick 0 (section 6).

States are nested NamedTuples of ints: immutable, hashable, comparable, and cheap to copy.
The numbers below (message kinds, phases) fix the sort order of the channel and of an inbox,
so they are part of the model, not of its presentation.
"""

from __future__ import annotations

from typing import Final, NamedTuple, final

from reference.scenario import HEAVY, Params, Scenario

from .rules import Rules, remembers, rules_of

# --- messages: Asama's seven procedures (spec/handshake.md section 1) -------------------------
READY: Final = 0
DECLARE: Final = 1
REQUEST: Final = 2
ACCEPT: Final = 3
PREPARED: Final = 4
START: Final = 5
DONE: Final = 6
MESSAGE_KINDS: Final = ("ready", "declare", "request", "accept", "prepared", "start", "done")

NONE: Final = -1
"""The empty value of a robot-valued field (no partner, no requester, nobody heard)."""
JOINTLY: Final = 1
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


# --- robot state (spec/model.md section 2.2) --------------------------------------------------
IDLE: Final = -1
"""The ``behaviour`` of an idle robot."""
P_IDLE: Final = 0
P_SEARCH: Final = 1
P_TRY: Final = 2
P_PUSH: Final = 3
P_WAIT: Final = 4
P_PAIRED: Final = 5
P_JOINT: Final = 6
P_H_SEARCH: Final = 7
P_H_READY: Final = 8
P_H_JOINT: Final = 9
PHASES: Final = (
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
REQUESTER_PHASES: Final = (P_WAIT, P_PAIRED, P_JOINT)
SEARCH_PHASES: Final = (P_SEARCH, P_H_SEARCH)
PUSHING_PHASES: Final = (P_TRY, P_PUSH, P_JOINT, P_H_JOINT)
"""The phases in which a robot pushes its box (spec/model.md section 2.2, step 4)."""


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
    # per pair (j, k): 1 once k was heard on push(j); empty unless the rules read it
    # (rules.remembers: Parker's one-shot reset, static allocation; spec/variants.md 1)
    heard: tuple[int, ...] = ()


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


# --- fast constructors ---------------------------------------------------------------------------
# A named tuple's own constructor is a Python-level function (its __new__ takes defaults and
# keywords); compiled, calling it for each copy, choice and state was a third of a tick's time.
# tuple.__new__ with the fields in order builds the same value without that call. They serve
# the places that build one per copy, per choice or per state; elsewhere the classes are
# called by name, which reads better.
def new_copy(receiver: int, msg: Message, age: int) -> Copy:
    """``Copy(receiver, msg, age)``."""
    return tuple.__new__(Copy, (receiver, msg, age))


def new_choice(
    faults: tuple[int, ...], found: tuple[int, ...], deliver: tuple[int, ...], lose: tuple[int, ...]
) -> Choice:
    """``Choice(faults, found, deliver, lose)``."""
    return tuple.__new__(Choice, (faults, found, deliver, lose))


def new_state(
    robots: tuple[RobotState, ...],
    remaining: tuple[int, ...],
    strength: tuple[int, ...],
    alive: tuple[int, ...],
    fired: tuple[int, ...],
    channel: tuple[Copy, ...],
    losses_left: int,
    clock: int,
) -> State:
    """``State(robots, remaining, strength, alive, fired, channel, losses_left, clock)``."""
    return tuple.__new__(
        State, (robots, remaining, strength, alive, fired, channel, losses_left, clock)
    )


# --- slots and windows ---------------------------------------------------------------------------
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
    """``C`` of spec/model.md section 2.3 (D24): 1 + the largest finite fault-window bound."""
    bounds = [b for f in scenario.faults for b in f.window if b is not None]
    return max(bounds) + 1 if bounds else 0


def request_cap(p: Params) -> int:
    """``R`` of spec/model.md section 2.3: where ``req_age`` saturates."""
    return max(p.tau, p.help_interval)


# --- initial state (spec/model.md section 6) -----------------------------------------------------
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
        req_age=(request_cap(p),) * pairs,
        req_partner=(NONE,) * pairs,
        req_type=(HEAVY,) * pairs,
        reset_age=(p.reset_period,) * pairs,
        heard=(0,) * pairs if remembers(rules_of(scenario)) else (),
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


# --- a robot's record during its update (spec/model.md section 3, step 3) ------------------------
@final
class Update:
    """Robot i's record while it updates in one tick: 3a starts from a copy of ``record`` (the
    record at the start of the tick), 3b to 3f change it, 3g writes it back.

    Compiled, this is a native class: the rules read and write its fields as C struct fields.
    It also holds the robot's parameters, read from the scenario once per update rather than
    once per slot (a Python attribute read each, on the scenario's dataclasses).
    """

    def __init__(
        self,
        scenario: Scenario,
        rules: Rules,
        i: int,
        record: RobotState,
        strength: int,
        found: bool,
    ) -> None:
        p = scenario.robots[i].params
        self.scenario = scenario
        self.rules = rules
        self.i = i
        self.n = scenario.n
        self.record = record
        self.strength = strength  # after this tick's faults
        self.found = found  # whether this robot's search ends in this tick
        # parameters (spec/motivation.md section 2)
        self.theta = p.theta
        self.delta_fast = p.delta_fast
        self.delta_slow = p.delta_slow
        self.tau = p.tau
        self.phi = p.phi
        self.psi = p.psi
        self.lam = p.lam
        self.broadcast_period = p.broadcast_period
        self.request_period = p.request_period
        self.reset_period = p.reset_period
        self.help_interval = p.help_interval
        self.help_value = p.help_value
        self.type_weight = p.type_weight
        self.efficiency = scenario.robots[i].efficiency
        self.request_cap = request_cap(p)
        # the record's fields (spec/model.md section 2.2)
        self.behaviour = record.behaviour
        self.phase = record.phase
        self.elapsed = record.elapsed
        self.active_age = record.active_age
        self.send_age = record.send_age
        self.partner = record.partner
        self.partner_age = record.partner_age
        self.motivation = list(record.m)
        self.done = list(record.done)
        self.by = list(record.by)
        self.age = list(record.age)
        self.tenure = list(record.tenure)
        self.req_age = list(record.req_age)
        self.req_partner = list(record.req_partner)
        self.req_type = list(record.req_type)
        self.reset_age = list(record.reset_age)
        self.heard = list(record.heard)
        # the tick's own (spec/model.md section 3, step 3a)
        self.new_episode = [False] * len(record.by)
        self.first_heard = [False] * scenario.m  # per push slot: a teammate heard on it anew
        self.sent: list[Message] = []
        self.own_box = (
            slot_task(scenario, record.behaviour)[0] if record.behaviour != IDLE else NONE
        )
        self.own_priority = scenario.boxes[self.own_box].priority if self.own_box != NONE else -1
