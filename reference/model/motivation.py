"""Equation (1) in discrete time: step 3d of a robot's update (spec/motivation.md section 3).

    m_s(t) = min(theta, [m_s(t-1) + impatience_s] * sf_s * supp_s * reset_s * (1 + HR_s) * acq_s)

One function per factor, each returning the factor's value and why it has that value: a
reason code of the factor's own namespace below (``SensoryFeedback.DONE``, ...). The codes are
recorded in :class:`Factors` when a caller asks for the factors (the simulator's timeline, the
oracle's explanations), so an explanation reads the model's reasons instead of deriving them
again. Every factor reads the robot's record as it stands after hearing and the partner check
(steps 3a to 3c), and none reads another slot's new value.
"""

from __future__ import annotations

from typing import Final, NamedTuple

from .state import IDLE, NONE, P_WAIT, Update, slot_task


# --- why each factor is what it is ---------------------------------------------------------------
# Namespaces of small ints rather than enums: compiled, a Final class attribute is a constant,
# where an enum member is a Python attribute lookup on each use.
class Impatience:
    """Why impatience has its rate (spec/motivation.md section 3.1, D7, D8)."""

    SLOW: Final = 0  # another robot is on the task, heard within tau and within its allowance phi
    FAST_NOBODY: Final = 1  # no other robot was heard on the task within tau
    FAST_PAST_ALLOWANCE: Final = 2  # the robot on the task has used up its allowance phi


class SensoryFeedback:
    """Why sensory feedback is 1 or 0 (spec/motivation.md section 3.2, D4, D5, D11, D26)."""

    REQUIRED: Final = 0  # 1: push(j) that nobody else asked help for within tau (D4)
    ACTIVE: Final = 1  # 1: push(j) is the robot's active behaviour
    REQUESTED: Final = 2  # 1: help(j, k), k's request heard within tau names no other partner
    DONE: Final = 3  # 0: the robot knows the box is at the wall
    NO_STRENGTH: Final = 4  # 0: the robot has no strength left
    NO_HELP: Final = 5  # 0: help(j, k) under rules without help behaviours
    HELP_ASKED: Final = 6  # 0: push(j), another robot's request for j heard within tau (D4)
    NOT_REQUESTED: Final = 7  # 0: help(j, k), no request of k for j heard within tau (D5)
    OTHER_PARTNER: Final = 8  # 0: help(j, k), k's latest request names another partner (D11)
    LOWER_ID_ASKS: Final = 9  # 0: help(j, k), a lower id than k asks for help with j (D26)
    CLAIMED: Final = 10  # 0: push(j), another robot was heard on j once, without reallocation (D38)


class ActivitySuppression:
    """Why activity suppression is 1 or 0 (spec/motivation.md section 3.3, D6, D29)."""

    IDLE: Final = 0  # 1: the robot is idle
    ACTIVE: Final = 1  # 1: the slot is the active behaviour
    HIGHER_PRIORITY: Final = 2  # 1: the slot's box has a higher priority than the active one
    WAITING_HELPS_LOWER: Final = 3  # 1: a waiting requester may help a lower id (D29)
    NO_LOWER_PRIORITY: Final = 4  # 0: a behaviour of no lower priority is active (D6)
    ANY_ACTIVE: Final = 5  # 0: Parker's rule, under rules without priority suppression


class ImpatienceReset:
    """Why the impatience reset is 1 or 0 (spec/motivation.md section 3.4, D9)."""

    ACTIVE: Final = 0  # 1: the active slot is never reset
    SWITCHED_OFF: Final = 1  # 1: under rules without the reset
    NO_NEW_EPISODE: Final = 2  # 1: push(j), no new episode of another robot heard in this tick
    OVER: Final = 3  # 1: help(j, k), no acceptance for (j, k) within reset_period
    NEW_EPISODE: Final = 4  # 0: push(j), a new episode of another robot heard in this tick
    IN_FORCE: Final = 5  # 0: help(j, k), an acceptance for (j, k) within reset_period
    NOT_FIRST_HEARING: Final = 6  # 1: push(j), one-shot: no teammate heard on j for the first time
    FIRST_HEARING: Final = 7  # 0: push(j), one-shot: a teammate heard on j for the first time (D36)


class HelpRequest:
    """Why Help_Request is what it is (spec/motivation.md section 3.5, D17)."""

    OWN_TASK: Final = 0  # 0: push slots have none
    STALE: Final = 1  # 0: no request of k for j within help_interval
    RECENT: Final = 2  # help_value: k's request for j heard within help_interval


class Acquiescence:
    """Why acquiescence is 1 or 0 (spec/motivation.md section 3.6, D10, D26)."""

    INACTIVE: Final = 0  # 1: only the active slot acquiesces
    STAYS: Final = 1  # 1: active, neither past lambda nor yielding
    GIVES_UP: Final = 2  # 0: active for more than lambda
    YIELDS: Final = 3  # 0: active for more than psi while a lower id (any id, D37) is on the task


class Reasons(NamedTuple):
    """One reason code per factor, each of the namespace of the same name."""

    impatience: int
    sensory_feedback: int
    activity_suppression: int
    impatience_reset: int
    help_request: int
    acquiescence: int


class Factors(NamedTuple):
    """The factors of equation (1) for one slot at one tick (spec/motivation.md section 3),
    and why each is what it is."""

    slot: int
    previous: int
    impatience: int
    sensory_feedback: int
    activity_suppression: int
    impatience_reset: int
    help_request: int
    acquiescence: int
    motivation: int
    reasons: Reasons


# --- the six factors (each returns (value, reason)) -----------------------------------------------
def impatience(u: Update, s: int, box: int, k: int, pair: int) -> tuple[int, int]:
    """Section 3.1 (D7, D8): slow while another robot is on the task within its allowance phi;
    a help slot weighs it by criticality, efficiency and the request's type."""
    # slow_s's "age_s < tau" is in "by_s != none" here: 3a forgets a robot at tau (spec 3.1)
    if u.by[s] == NONE:
        rate, why = u.delta_fast, Impatience.FAST_NOBODY
    elif u.tenure[s] >= u.phi:
        rate, why = u.delta_fast, Impatience.FAST_PAST_ALLOWANCE
    else:
        rate, why = u.delta_slow, Impatience.SLOW
    if k != NONE:
        criticality = u.scenario.boxes[box].criticality
        rate *= criticality * u.efficiency * u.type_weight[u.req_type[pair]]
    return rate, why


def sensory_feedback(u: Update, box: int, k: int, pair: int, active: bool) -> tuple[int, int]:
    """Section 3.2 (D4, D5, D11, D26): push(j) is required while nobody else asked help for
    it; help(j, k) while k's request is fresh, names no other partner and no lower id asks."""
    if u.done[box]:
        return 0, SensoryFeedback.DONE
    if u.strength <= 0:
        return 0, SensoryFeedback.NO_STRENGTH
    if k == NONE:
        if active:
            return 1, SensoryFeedback.ACTIVE
        if requested(u, box, u.n):
            return 0, SensoryFeedback.HELP_ASKED
        if not u.rules.reallocation and claimed(u, box):
            return 0, SensoryFeedback.CLAIMED
        return 1, SensoryFeedback.REQUIRED
    if not u.rules.help:
        return 0, SensoryFeedback.NO_HELP
    if u.req_age[pair] >= u.tau:
        return 0, SensoryFeedback.NOT_REQUESTED
    if u.req_partner[pair] not in (NONE, u.i) and u.rules.arbitration:
        return 0, SensoryFeedback.OTHER_PARTNER
    if requested(u, box, k):
        return 0, SensoryFeedback.LOWER_ID_ASKS
    return 1, SensoryFeedback.REQUESTED


def activity_suppression(u: Update, box: int, k: int, active: bool) -> tuple[int, int]:
    """Section 3.3 (D6, D29): an active behaviour suppresses the slots of no higher priority,
    but a requester left waiting may help a lower id with a task of equal priority: at once on
    its own box, after psi on another."""
    if u.behaviour == IDLE:
        return 1, ActivitySuppression.IDLE
    if active:
        return 1, ActivitySuppression.ACTIVE
    if not u.rules.priority_suppression:
        return 0, ActivitySuppression.ANY_ACTIVE
    priority = u.scenario.boxes[box].priority
    if priority > u.own_priority:
        return 1, ActivitySuppression.HIGHER_PRIORITY
    if (
        priority == u.own_priority
        and u.phase == P_WAIT
        and NONE != k < u.i
        and (box == u.own_box or u.active_age > u.psi)
    ):
        return 1, ActivitySuppression.WAITING_HELPS_LOWER
    return 0, ActivitySuppression.NO_LOWER_PRIORITY


def impatience_reset(u: Update, s: int, k: int, pair: int, active: bool) -> tuple[int, int]:
    """Section 3.4 (D9): on push(j), a reset at the first hearing of each new episode (once
    per teammate and task, Parker's one-shot reset, under D36); for help(j, k),
    reset_period ticks after an acceptance for (j, k) is heard."""
    if active:
        return 1, ImpatienceReset.ACTIVE
    if not u.rules.impatience_reset:
        return 1, ImpatienceReset.SWITCHED_OFF
    if k == NONE and not u.rules.reset_every_episode:
        if u.first_heard[s]:
            return 0, ImpatienceReset.FIRST_HEARING
        return 1, ImpatienceReset.NOT_FIRST_HEARING
    if k == NONE:
        if u.new_episode[s]:
            return 0, ImpatienceReset.NEW_EPISODE
        return 1, ImpatienceReset.NO_NEW_EPISODE
    if u.reset_age[pair] < u.reset_period:
        return 0, ImpatienceReset.IN_FORCE
    return 1, ImpatienceReset.OVER


def help_request(u: Update, k: int, pair: int) -> tuple[int, int]:
    """Section 3.5 (D17): help_value for help_interval ticks after k's request is heard."""
    if k == NONE:
        return 0, HelpRequest.OWN_TASK
    if u.req_age[pair] < u.help_interval:
        return u.help_value, HelpRequest.RECENT
    return 0, HelpRequest.STALE


def acquiescence(u: Update, s: int, k: int, pair: int, active: bool) -> tuple[int, int]:
    """Section 3.6 (D10, D26): the active slot gives up after lambda, and yields after psi to
    a lower id heard on the task (any id under D37; a helper never while the request names
    it as partner). ``by != none`` implies ``age < tau`` (section 3.1), so age is not tested."""
    if not active:
        return 1, Acquiescence.INACTIVE
    if u.active_age > u.lam and u.rules.give_up:
        return 0, Acquiescence.GIVES_UP
    if (
        u.rules.yields
        and u.active_age > u.psi
        and u.by[s] != NONE
        and (u.by[s] < u.i or not u.rules.yield_to_lower_id)
        and (k == NONE or u.req_partner[pair] != u.i)
    ):
        return 0, Acquiescence.YIELDS
    return 1, Acquiescence.STAYS


def requested(u: Update, box: int, below: int) -> bool:
    """Another robot's help request for ``box`` from an id below ``below`` (``n``: any) was
    heard within tau (D4, D26)."""
    return any(u.req_age[box * u.n + k] < u.tau for k in range(below) if k != u.i)


def claimed(u: Update, box: int) -> bool:
    """Another robot was ever heard on push(``box``) (D38)."""
    return any(u.heard[box * u.n + k] for k in range(u.n) if k != u.i)


# --- 3d. Equation (1) ----------------------------------------------------------------------------
def equation_1(u: Update, record: list[tuple[int, Factors]] | None) -> None:
    """Step 3d (spec/model.md section 3, motivation.md section 3): every slot's motivation
    but the help-yourself slots', from ``m(t-1)`` and the six factors, capped at theta (D15).
    ``record`` receives each slot's factors."""
    previous = u.record.m
    boost_help = u.rules.help_boost
    for s in range(len(previous)):
        box, k = slot_task(u.scenario, s)
        if k == u.i:
            continue  # nobody helps itself
        active = s == u.behaviour
        pair = box * u.n + k  # meaningful for help slots only
        imp, imp_why = impatience(u, s, box, k, pair)
        sf, sf_why = sensory_feedback(u, box, k, pair, active)
        supp, supp_why = activity_suppression(u, box, k, active)
        reset, reset_why = impatience_reset(u, s, k, pair, active)
        hr, hr_why = help_request(u, k, pair)
        acq, acq_why = acquiescence(u, s, k, pair, active)
        boost = 1 + hr if boost_help else 1
        value = (previous[s] + imp) * sf * supp * reset * boost * acq
        u.motivation[s] = min(u.theta, value) if u.rules.saturation else value
        if record is not None:
            why = Reasons(imp_why, sf_why, supp_why, reset_why, hr_why, acq_why)
            f = Factors(s, previous[s], imp, sf, supp, reset, hr, acq, u.motivation[s], why)
            record.append((u.i, f))
