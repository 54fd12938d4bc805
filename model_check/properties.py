"""The property catalogue of spec/properties.md, as data.

A property has a name, a kind, the spec section it formalises, a one-line summary, the
assumption under which it must hold, and its predicate. Its kind says which predicate it has
and how it is judged (spec/properties.md section 2):

- ``invariant``: ``state(scenario, s)`` holds in every reachable state;
- ``step``: ``step(scenario, s, choice, s2)`` holds on every transition;
- ``deadlock``: no reachable state that is not terminal lacks a successor (no predicate);
- ``eventually``, ``leads-to``: for every instance ``x``, whenever ``trigger(scenario, s)[x]``
  holds, ``goal(scenario, s)[x]`` holds then or later on every run whose cycle (or terminal
  state) satisfies ``assumed`` (``eventually`` is leads-to from the initial state:
  ``trigger`` is ``None``);
- ``recurrence``: for every instance ``x``, no infinite run keeps one class forever: from no
  state on is ``persists(scenario, s)[x]`` one and the same ``c >= 0`` in every state (-1 is
  no class);
- ``witness``: some transition satisfies ``step(scenario, s, choice, s2)``: a behaviour the
  rules make possible (it holds once one is found; an exhaustive graph without one is
  ``no witness``, not a violation: the scenario may give the behaviour no occasion, D33).

Predicates read states only; they never call ``step`` or re-derive a rule.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import StrEnum

from reference.model import (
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
    P_PUSH,
    P_SEARCH,
    P_WAIT,
    PREPARED,
    PUSHING_PHASES,
    REQUEST,
    START,
    Choice,
    Message,
    State,
    blank_robot,
    help_slot,
    slot_task,
)
from reference.scenario import Scenario

Pred = Callable[[Scenario, State], bool]
Instances = Callable[[Scenario, State], tuple[bool, ...]]
StepPred = Callable[[Scenario, State, Choice, State], bool]
Classes = Callable[[Scenario, State], tuple[int, ...]]


@dataclass(frozen=True)
class Trigger:
    """What a property's ``holds`` is about (spec/properties.md section 2, "Vacuity"): the
    scenario can have it at all (``scenario``), and some reachable state (``state``) or step
    (``step``) has it. When it never happens, the property holds vacuously, and ``never``
    says what never happened. Without ``state`` and ``step`` the scenario alone decides."""

    never: str
    scenario: Callable[[Scenario], bool] = lambda sc: True
    state: Pred | None = None
    step: StepPred | None = None


class Kind(StrEnum):
    """How a property is judged (the module's docstring); the values are the words of the
    table, of ``--list-properties`` and of ``--json``."""

    INVARIANT = "invariant"
    STEP = "step"
    DEADLOCK = "deadlock"
    EVENTUALLY = "eventually"
    LEADS_TO = "leads-to"
    RECURRENCE = "recurrence"
    WITNESS = "witness"


@dataclass(frozen=True)
class Property:
    name: str
    kind: Kind
    section: str
    summary: str
    assumption: str = "none"
    applies: Callable[[Scenario], bool] = lambda sc: True
    state: Pred | None = None
    step: StepPred | None = None
    trigger: Instances | None = None
    goal: Instances | None = None
    persists: Classes | None = None
    instances: Callable[[Scenario], tuple[str, ...]] = lambda sc: ()
    """What each instance of a liveness property is about, in words ("box b1"), in the order
    of ``goal``, ``trigger`` and ``persists``: a verdict names the instance that fails."""
    unmet: Callable[[Scenario], str | None] = lambda sc: None
    """Why a scenario breaks the assumption, in words, where ``applies`` is false: what an
    ``n/a`` says (None: the assumption is quoted)."""
    vacuity: Trigger | None = None
    """What ``holds`` is about; None: the property is never vacuous (its kind's rule)."""

    assumed: Pred | None = None
    """A liveness property's assumption on runs, judged on a run's cycle or on its terminal
    state: only a run whose end satisfies it counts against the property, and where no run's
    end does, the property is n/a (spec/properties.md section 2)."""

    def not_applicable(self, scenario: Scenario) -> str:
        """The reason of an ``n/a`` on ``scenario`` (whose ``applies`` is false)."""
        return self.unmet(scenario) or f"assumption: {self.assumption}"

    def no_run_assumed(self, scenario: Scenario, states: int) -> str:
        """The reason of an ``n/a`` of a property whose assumption on runs (``assumed``) no run
        of the exhaustive graph satisfies, in every engine; the scenario-wide reason where
        there is one names the robots and the box (spec/checking.md 2.2)."""
        hint = team_unable(scenario)
        because = f": {hint}" if hint else ""
        return f"no run ends where the survivors can move every box left{because} ({states} states)"

    def lasso_detail(self, scenario: Scenario, instance: int, loops: bool) -> str:
        """A liveness verdict's words for a run that breaks ``instance``, in every engine."""
        about = self.instances(scenario)[instance]
        if self.kind == Kind.RECURRENCE:
            return f"a run keeps {about} the same forever"
        return f"a run {'loops forever' if loops else 'ends'} without the goal ({about})"


# --- helpers over states -----------------------------------------------------------------------
def heavy_boxes(sc: Scenario) -> list[int]:
    """Boxes no single robot of the team can push at the start."""
    strongest = max(r.strength for r in sc.robots)
    return [j for j, b in enumerate(sc.boxes) if b.weight > strongest]


def can_move(sc: Scenario, strengths: Iterable[int], left: Iterable[int]) -> bool:
    """Robots of these strengths (0: cannot push) can move every box in ``left``: one robot
    alone if it is the only one, else every pair of them (the requester is whoever found the
    box too heavy, and nothing re-forms a pair that is too weak: spec/properties.md 6.1)."""
    usable = sorted(x for x in strengths if x > 0)
    return bool(usable) and all(sc.boxes[j].weight <= sum(usable[:2]) for j in left)


def able(sc: Scenario, s: State) -> bool:
    """The survivors can do the work (spec/properties.md section 1). It reads alive, strength
    and remaining only, none of which ever grows, so it is the same on every state of a
    cycle (section 2)."""
    alive = (x for i, x in enumerate(s.strength) if s.alive[i])
    return can_move(sc, alive, (j for j, left in enumerate(s.remaining) if left))


def team_able(sc: Scenario) -> bool:
    """No robot can crash, and the team can move every box once every partial fault has
    fired: a scenario-wide assumption, for a property judged on steps (joint-push-held), where
    the liveness properties judge ``able`` per run."""
    return team_unable(sc) is None


def team_unable(sc: Scenario) -> str | None:
    """Why ``team_able`` fails, naming the robot and the box (None where it holds)."""
    crash = next((f for f in sc.faults if f.kind == "crash"), None)
    if crash is not None:
        return f"robot {sc.robots[crash.robot].name} may crash"
    strength = [r.strength for r in sc.robots]
    for f in sc.faults:
        strength[f.robot] = min(strength[f.robot], f.strength)
    usable = sorted((x, i) for i, x in enumerate(strength) if x > 0)
    if not usable:
        return "no robot can push (after the partial faults that may happen)"
    pair = usable[:2]
    too_heavy = next((b for b in sc.boxes if b.weight > sum(x for x, _ in pair)), None)
    if too_heavy is None:
        return None
    box = f"box {too_heavy.name} (weight {too_heavy.weight})"
    if len(pair) == 1:
        x, i = pair[0]
        return (
            f"only robot {sc.robots[i].name} can still push once faults happen (strength {x}),"
            f" and {box} needs two"
        )
    names = " and ".join(f"robot {sc.robots[i].name} ({x})" for x, i in pair)
    return f"{names}, the weakest pair once faults happen, cannot push {box} together"


def never_silent(sc: Scenario) -> bool:
    """team_able, and no loss pattern within the budget makes a live robot look silent for
    tau: (loss_budget + 1) * period + d_max - d_min <= tau for every robot."""
    return silent_reason(sc) is None


def silent_reason(sc: Scenario) -> str | None:
    """Why ``never_silent`` fails, naming the robot (None where it holds)."""
    unable = team_unable(sc)
    if unable is not None:
        return unable
    ch = sc.channel
    for r in sc.robots:
        period = max(r.params.broadcast_period, r.params.request_period)
        gap = (ch.loss_budget + 1) * period + ch.delay_max - ch.delay_min
        if gap > r.params.tau:
            return (
                f"robot {r.name} may look silent: (loss_budget {ch.loss_budget} + 1) * period"
                f" {period} + d_max - d_min {ch.delay_max - ch.delay_min} = {gap} > tau"
                f" {r.params.tau}"
            )
    return None


def pushers(sc: Scenario, s: State, box: int) -> list[int]:
    return [
        i
        for i, r in enumerate(s.robots)
        if s.alive[i]
        and r.behaviour != IDLE
        and r.phase in PUSHING_PHASES
        and slot_task(sc, r.behaviour)[0] == box
    ]


def shared(sc: Scenario, s: State, box: int) -> bool:
    """Box pushed by exactly a requester in joint and its partner in help-joint."""
    who = pushers(sc, s, box)
    if len(who) != 2:
        return False
    a, b = who if s.robots[who[0]].phase == P_JOINT else who[::-1]
    ra, rb = s.robots[a], s.robots[b]
    return (
        ra.phase == P_JOINT
        and ra.partner == b
        and rb.phase == P_H_JOINT
        and rb.behaviour == help_slot(sc, box, a)
    )


def sent(s2: State, kind: int) -> set[Message]:
    """The messages of ``kind`` sent in the step that produced ``s2`` (copies of age 0)."""
    return {c.msg for c in s2.channel if c.age == 0 and c.msg.kind == kind}


def delivered(s: State, choice: Choice, kind: int) -> list[tuple[int, Message]]:
    """(receiver, message) of every copy of ``kind`` delivered by ``choice``."""
    return [
        (s.channel[k].receiver, s.channel[k].msg)
        for k in choice.deliver
        if s.channel[k].msg.kind == kind
    ]


# --- the predicates ----------------------------------------------------------------------------
def one_active_behaviour(sc: Scenario, s: State) -> bool:
    for i, r in enumerate(s.robots):
        theta = sc.robots[i].params.theta
        at_theta = {k for k, m in enumerate(r.m) if m >= theta}
        if at_theta != (set() if r.behaviour == IDLE else {r.behaviour}):
            return False
        if (r.phase == P_IDLE) != (r.behaviour == IDLE):
            return False
        if r.behaviour != IDLE:
            k = slot_task(sc, r.behaviour)[1]
            if r.phase not in (_PUSH_PHASES if k == NONE else _HELP_PHASES) or k == i:
                return False
        if (r.partner != NONE) != (r.phase in (P_PAIRED, P_JOINT)):
            return False
        if not s.alive[i] and r != blank_robot(sc, i):
            return False
    return True


_PUSH_PHASES = (P_SEARCH, P_PUSH, P_WAIT, P_PAIRED, P_JOINT)  # try never outlasts its tick
_HELP_PHASES = (P_H_SEARCH, P_H_READY, P_H_JOINT)


def motivation_bounded(sc: Scenario, s: State) -> bool:
    return all(0 <= m <= sc.robots[i].params.theta for i, r in enumerate(s.robots) for m in r.m)


def at_most_two_per_task(sc: Scenario, s: State) -> bool:
    if any(len(pushers(sc, s, j)) > 2 for j in range(sc.m)):
        return False
    helping = [r.behaviour for r in s.robots if r.phase == P_H_JOINT]
    return len(helping) == len(set(helping))


def delivery_within_bound(sc: Scenario, s: State) -> bool:
    return all(c.age <= sc.channel.delay_max for c in s.channel)


def heavy_box_never_moves_alone(sc: Scenario, s: State, choice: Choice, s2: State) -> bool:
    for j, box in enumerate(sc.boxes):
        if s2.remaining[j] == s.remaining[j] or s2.remaining[j] == 0:
            continue  # not moved, or at the wall (its pushers have released: not judged)
        who = pushers(sc, s2, j)
        if len(who) == 1 and s2.strength[who[0]] < box.weight:
            return False
        if len(who) == 2 and not shared(sc, s2, j):
            return False
        if len(who) not in (1, 2):
            return False
    return True


def help_answered_only_after_reset(sc: Scenario, s: State, choice: Choice, s2: State) -> bool:
    n = sc.n
    for msg in sent(s2, ACCEPT):
        p = sc.robots[msg.sender].params
        if s2.robots[msg.sender].reset_age[msg.box * n + msg.a] < p.reset_period:
            return False  # accepted while its own reset for (box, requester) was in force
    for receiver, msg in delivered(s, choice, ACCEPT):
        heard = receiver != msg.a and s2.alive[receiver]
        if heard and s2.robots[receiver].reset_age[msg.box * n + msg.a] != 0:
            return False  # an acceptance heard did not put the reset in force
    return True


def handshake_in_order(sc: Scenario, s: State, choice: Choice, s2: State) -> bool:
    n = sc.n
    for msg in sent(s2, ACCEPT):
        r, before = s2.robots[msg.sender], s.robots[msg.sender]
        slot = help_slot(sc, msg.box, msg.a)
        tau = sc.robots[msg.sender].params.tau
        if r.behaviour != slot or before.behaviour == slot:
            return False  # an acceptance is the first message of a new help behaviour
        if r.req_age[msg.box * n + msg.a] >= tau:
            return False  # ... and answers a request that was heard
    for msg in sent(s2, PREPARED):
        r = s2.robots[msg.sender]
        if r.behaviour != help_slot(sc, msg.box, msg.a) or r.phase != P_H_READY:
            return False
    prepared = delivered(s, choice, PREPARED)
    for msg in sent(s2, START):
        r = s2.robots[msg.sender]
        if r.behaviour != msg.box or r.phase != P_JOINT or r.partner != msg.a:
            return False
        if (msg.sender, msg.a) not in {(k, m.sender) for k, m in prepared if m.a == k}:
            return False  # a start answers the partner's preparation report
    starts = delivered(s, choice, START)
    joint = {(k, m.sender) for k, m in prepared if m.a == k} | {
        (k, m.sender) for k, m in delivered(s, choice, DECLARE) if m.a == k and m.b == JOINTLY
    }
    for i, (before, after) in enumerate(zip(s.robots, s2.robots, strict=True)):
        if after.phase == P_H_JOINT and before.phase != P_H_JOINT:
            box, k = slot_task(sc, after.behaviour)
            if (i, Message(START, k, box, i)) not in starts:
                return False  # a helper pushes only after the start command naming it
        joins = after.phase == P_JOINT and before.phase != P_JOINT
        if joins and (i, after.partner) not in joint:
            return False  # a requester pushes only once its partner is prepared
    return True


def joint_push_held(sc: Scenario, s: State, choice: Choice, s2: State) -> bool:
    """A pair pushing a box jointly is still that pair one tick later, or the box is done, or
    one of the two gave up (lambda) or left for a box of higher priority."""
    for j in range(sc.m):
        if not shared(sc, s, j) or not s2.remaining[j] or choice.faults:
            continue
        pair = pushers(sc, s, j)
        if shared(sc, s2, j) and sorted(pushers(sc, s2, j)) == sorted(pair):
            continue
        excused = False
        for i in pair:
            gave_up = s.robots[i].active_age >= sc.robots[i].params.lam
            after = s2.robots[i].behaviour
            left = (
                after != IDLE and sc.boxes[slot_task(sc, after)[0]].priority > sc.boxes[j].priority
            )
            excused = excused or gave_up or left
        if not excused:
            return False
    return True


def mission_done(sc: Scenario, s: State) -> tuple[bool, ...]:
    return (not any(s.remaining),)


def boxes_shared(sc: Scenario, s: State) -> tuple[bool, ...]:
    return tuple(shared(sc, s, j) or not s.remaining[j] for j in heavy_boxes(sc))


def waiting_for_help(sc: Scenario, s: State) -> tuple[bool, ...]:
    """Per (robot, box): the robot waits for help with the box and has just asked for it, a
    request naming no partner (spec/properties.md 3.12: the trigger is an open request, not
    the wait alone, which plain ALLIANCE has too, with nobody asked)."""
    asked = {(m.sender, m.box) for m in sent(s, REQUEST) if m.b == NONE}
    return tuple(
        r.behaviour == j and r.phase == P_WAIT and (i, j) in asked
        for i, r in enumerate(s.robots)
        for j in range(sc.m)
    )


def answered(sc: Scenario, s: State) -> tuple[bool, ...]:
    """Per (robot, box): it has a partner for the box, or the box is at the wall."""
    return tuple(
        (r.behaviour == j and r.partner != NONE) or not s.remaining[j]
        for r in s.robots
        for j in range(sc.m)
    )


def each_heavy_box(sc: Scenario) -> tuple[str, ...]:
    return tuple(f"box {sc.boxes[j].name}" for j in heavy_boxes(sc))


def each_robot_and_box(sc: Scenario) -> tuple[str, ...]:
    return tuple(f"robot {r.name}, box {b.name}" for r in sc.robots for b in sc.boxes)


def each_behaviour(sc: Scenario) -> tuple[str, ...]:
    return tuple(f"robot {r.name}'s active behaviour" for r in sc.robots)


def behaviours(sc: Scenario, s: State) -> tuple[int, ...]:
    """Per robot: its active behaviour, which no run may keep forever (-1 when idle)."""
    return tuple(-1 if r.behaviour == IDLE else r.behaviour for r in s.robots)


def distinct_priorities(sc: Scenario) -> bool:
    return len({b.priority for b in sc.boxes}) > 1


def one_priority(sc: Scenario) -> str:
    return f"every box has priority {sc.boxes[0].priority}"


def preempts(sc: Scenario, s: State, c: Choice, t: State) -> bool:
    """A robot leaves an active behaviour for one of a strictly higher box priority."""
    for a, b in zip(s.robots, t.robots, strict=True):
        if a.behaviour != IDLE and b.behaviour not in (IDLE, a.behaviour):
            old, new = slot_task(sc, a.behaviour)[0], slot_task(sc, b.behaviour)[0]
            if sc.boxes[new].priority > sc.boxes[old].priority:
                return True
    return False


# --- what a holds is about (Trigger): each the antecedent of its property's predicate --------
def copy_in_flight(sc: Scenario, s: State) -> bool:
    return bool(s.channel)


def box_moves(sc: Scenario, s: State, choice: Choice, s2: State) -> bool:
    """A box moves and is not at the wall after it: what heavy-box-never-moves-alone judges."""
    return any(a != b and b != 0 for a, b in zip(s.remaining, s2.remaining, strict=True))


def acceptance_sent(sc: Scenario, s: State, choice: Choice, s2: State) -> bool:
    return bool(sent(s2, ACCEPT))  # a copy delivered was sent first, on the same run


def handshake_moves(sc: Scenario, s: State, choice: Choice, s2: State) -> bool:
    """An acceptance, a preparation report or a start is sent, or a robot begins a joint
    push: each step that handshake-in-order judges."""
    if any(sent(s2, kind) for kind in (ACCEPT, PREPARED, START)):
        return True
    return any(
        b.phase != a.phase and b.phase in (P_JOINT, P_H_JOINT)
        for a, b in zip(s.robots, s2.robots, strict=True)
    )


def joint_push_goes_on(sc: Scenario, s: State, choice: Choice, s2: State) -> bool:
    """A pair pushes a box jointly, the box is not at the wall after the step, and no fault
    fires in it: the steps joint-push-held judges."""
    return not choice.faults and any(shared(sc, s, j) and s2.remaining[j] for j in range(sc.m))


def someone_asks(sc: Scenario, s: State) -> bool:
    return any(waiting_for_help(sc, s))


def someone_active(sc: Scenario, s: State) -> bool:
    return any(r.behaviour != IDLE for r in s.robots)


ABLE = (
    "on the run's cycle (or at its end), the live robots with strength left, pairwise (alone if "
    "one is left), can move every box not at the wall"
)

CATALOGUE: tuple[Property, ...] = (
    Property(
        "one-active-behaviour",
        Kind.INVARIANT,
        "motivation.md 4",
        "the active slot is the only slot at theta; an idle or crashed robot has none",
        state=one_active_behaviour,
    ),
    Property(
        "motivation-bounded",
        Kind.INVARIANT,
        "motivation.md 3",
        "0 <= m <= theta for every slot of every robot (saturation, D15)",
        state=motivation_bounded,
    ),
    Property(
        "at-most-two-per-task",
        Kind.INVARIANT,
        "decisions.md D2, D11",
        "never more than two robots push one box, never two helpers in joint for one request",
        state=at_most_two_per_task,
    ),
    Property(
        "delivery-within-bound",
        Kind.INVARIANT,
        "world.md 4",
        "no message copy is in flight for longer than d_max ticks",
        state=delivery_within_bound,
        vacuity=Trigger("no message copy ever in flight", state=copy_in_flight),
    ),
    Property(
        "heavy-box-never-moves-alone",
        Kind.STEP,
        "world.md 2",
        "a box moves with one pusher strong enough, or with exactly a requester and its helper",
        step=heavy_box_never_moves_alone,
        vacuity=Trigger("no box ever moved short of the wall", step=box_moves),
    ),
    Property(
        "help-answered-only-after-reset",
        Kind.STEP,
        "motivation.md 3.4",
        "no acceptance is sent while the sender's reset for it is in force; every acceptance "
        "puts that reset in force in every robot that receives it",
        step=help_answered_only_after_reset,
        vacuity=Trigger("no acceptance ever sent", step=acceptance_sent),
    ),
    Property(
        "handshake-in-order",
        Kind.STEP,
        "handshake.md 2",
        "request, accept, prepared, start, joint push: each step only after the one before",
        step=handshake_in_order,
        vacuity=Trigger(
            "no acceptance, preparation report or start ever sent", step=handshake_moves
        ),
    ),
    Property(
        "joint-push-held",
        Kind.STEP,
        "handshake.md 2",
        "a pair that pushes a box jointly keeps pushing it until it is at the wall",
        "no crash; any two robots that can push at all can push every box together, after "
        "every partial fault; losses never make a live robot look silent for tau",
        applies=never_silent,
        step=joint_push_held,
        unmet=silent_reason,
        vacuity=Trigger("no pair ever pushed a box jointly", step=joint_push_goes_on),
    ),
    Property(
        "no-deadlock",
        Kind.DEADLOCK,
        "model.md 5",
        "every state that is not terminal has a successor",
    ),
    Property(
        "no-stuck-behaviour",
        Kind.RECURRENCE,
        "motivation.md 3.6",
        "no robot keeps one active behaviour forever",
        persists=behaviours,
        instances=each_behaviour,
        vacuity=Trigger("no robot ever had an active behaviour", state=someone_active),
    ),
    Property(
        "every-heavy-box-eventually-shared",
        Kind.EVENTUALLY,
        "decisions.md D2, D11",
        "every heavy box is eventually pushed by exactly two robots",
        ABLE,
        assumed=able,
        goal=boxes_shared,
        instances=each_heavy_box,
        vacuity=Trigger("no heavy box", scenario=lambda sc: bool(heavy_boxes(sc))),
    ),
    Property(
        "every-request-eventually-answered",
        Kind.LEADS_TO,
        "handshake.md 2",
        "a robot that asks for help with a box eventually has a partner, or the box is at the wall",
        ABLE,
        assumed=able,
        trigger=waiting_for_help,
        goal=answered,
        instances=each_robot_and_box,
        vacuity=Trigger("no robot ever asked for help", state=someone_asks),
    ),
    Property(
        "mission-completes",
        Kind.EVENTUALLY,
        "model.md 5",
        "every run ends with every box at the wall",
        ABLE,
        assumed=able,
        goal=mission_done,
        instances=lambda sc: ("the mission",),
    ),
    Property(
        "priority-preemption-possible",
        Kind.WITNESS,
        "motivation.md 3.3",
        "some run has a robot leave an active behaviour for one of higher priority (D6)",
        "boxes of different priorities",
        applies=distinct_priorities,
        step=preempts,
        unmet=one_priority,
    ),
)

BY_NAME = {p.name: p for p in CATALOGUE}
