"""One tick, one transition: ``step`` and ``successors`` (spec/model.md section 3).

``step`` runs the seven steps in order: faults, the channel, every live robot's update
(``robot.py``), the world push, sensing, new copies, bookkeeping. The decision memo
(:data:`Memo`) is the one piece of machinery here that is not a rule: it caches robot
updates, a pure function, and changes no result.
"""

from __future__ import annotations

from collections.abc import Sequence

from reference.scenario import Scenario

from .environment import choices
from .motivation import Factors
from .robot import update
from .rules import rules_of
from .state import PUSHING_PHASES, Choice, Message, RobotState, State, clock_cap, new_state
from .world import broadcast, channel, faults, push, sense

Memo = dict[tuple[tuple[Message, ...], int, bool], tuple[RobotState, tuple[Message, ...]]]
"""The decisions of one robot from one record: (inbox, strength, whether its search ended)
to (its next record, the messages it sent)."""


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
    rules = rules_of(scenario)
    alive = list(state.alive)
    strength = list(state.strength)
    fired = list(state.fired)
    robots = list(state.robots)
    # 1. Faults
    faults(scenario, choice, robots, alive, strength, fired)
    # 2. Channel
    inbox, held, lost = channel(state, choice, alive)
    # 3. Robots decide
    # Each inbox is sorted already: the channel is sorted by receiver, then message (step 7),
    # and step 2 appends in channel order (spec/model.md section 3, step 3).
    found = set(choice.found)
    outbox: list[Message] = []
    for i in range(len(robots)):
        if not alive[i]:
            continue
        if memo is None or record is not None:
            robots[i] = update(
                scenario, rules, i, robots[i], inbox[i], strength[i], i in found, outbox, record
            )
            continue
        # The memo: an update is a function of (record, inbox, strength, found), and the
        # record is the memo's own. A hit costs a tuple of the inbox and a lookup; a miss, the
        # update and a copy of what it sent.
        mine = memo[i]
        key = (tuple(inbox[i]), strength[i], i in found)
        if key not in mine:
            said: list[Message] = []
            decided = update(scenario, rules, i, robots[i], inbox[i], key[1], key[2], said, None)
            mine[key] = (decided, tuple(said))
        robots[i], sent_now = mine[key]
        outbox.extend(sent_now)
    # 4. World push
    remaining = list(state.remaining)
    moved = push(scenario, rules, robots, alive, strength, remaining)
    # 5. Sensing
    for i in range(len(robots)):
        if alive[i] and robots[i].phase in PUSHING_PHASES:
            robots[i] = sense(scenario, rules, i, robots[i], moved, remaining, outbox)
    if sent is not None:
        sent.extend(outbox)
    # 6. New copies
    broadcast(outbox, alive, held)
    # 7. Bookkeeping
    held.sort()
    return new_state(
        tuple(robots),
        tuple(remaining),
        tuple(strength),
        tuple(alive),
        tuple(fired),
        tuple(held),
        state.losses_left - lost,
        min(state.clock + 1, clock_cap(scenario)) if scenario.faults else 0,
    )


def successors(scenario: Scenario, state: State) -> list[tuple[Choice, State]]:
    """``[(choice, step(scenario, state, choice)) for choice in choices(...)]``.

    The choices of one state mostly differ in a few copies, so most robots see the same
    inbox under many of them; a memo per robot shared across the choices lets each robot
    decide once per distinct input instead of once per choice. It changes no result.
    """
    memo: list[Memo] = [{} for _ in state.robots]
    return [(c, step(scenario, state, c, memo=memo)) for c in choices(scenario, state)]
