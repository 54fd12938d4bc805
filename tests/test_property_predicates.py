"""The catalogue against spec/properties.md: its entries, and predicates that bite (each
clause rejects a transition that breaks it).

The model never breaks these clauses on the standard scenarios, so a clause that could never
return False would pass the whole matrix of tests/test_check.py unnoticed. Each test takes the
first real transition (in BFS order) of a standard scenario on which the clause has something
to judge, checks the predicate accepts it, then edits the next state with ``_replace`` so that
only that clause is broken, and checks the predicate rejects it.
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Callable

from model_check.properties import BY_NAME, CATALOGUE, Kind, delivered, pushers, sent, shared
from reference.model import (
    ACCEPT,
    IDLE,
    NONE,
    P_H_SEARCH,
    P_IDLE,
    P_JOINT,
    P_PAIRED,
    P_WAIT,
    Choice,
    State,
    help_slot,
    initial,
    successors,
)
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario

from .conftest import SCENARIO_DIR

Transition = tuple[State, Choice, State]


def test_the_catalogue_is_section_3() -> None:
    """spec/properties.md section 3 has one entry per property of the catalogue, numbered in
    order, and section 2 a row per kind."""
    spec = (SCENARIO_DIR.parent / "properties.md").read_text()
    entries = re.findall(r"^### 3\.(\d+) `([a-z-]+)`$", spec, re.MULTILINE)
    assert [int(n) for n, _ in entries] == list(range(1, len(CATALOGUE) + 1))
    assert sorted(name for _, name in entries) == sorted(p.name for p in CATALOGUE)
    kinds = spec[spec.index("## 2 Kinds") : spec.index("## 3 The properties")]
    rows = {"deadlock": "deadlock freedom", "step": "step property", "witness": "reachability"}
    for kind in Kind:
        assert f"\n| {rows.get(kind, kind)} |" in kinds, kind


def first(sc: Scenario, wanted: Callable[[Scenario, State, Choice, State], bool]) -> Transition:
    """The first reachable transition, in BFS order, that ``wanted`` picks."""
    start = initial(sc)
    seen, queue = {start}, deque([start])
    while queue:
        s = queue.popleft()
        for c, s2 in successors(sc, s):
            if wanted(sc, s, c, s2):
                return s, c, s2
            if s2 not in seen:
                seen.add(s2)
                queue.append(s2)
    raise AssertionError("no such transition is reachable")


def edit_robot(state: State, i: int, **fields: object) -> State:
    robots = list(state.robots)
    robots[i] = robots[i]._replace(**fields)
    return state._replace(robots=tuple(robots))


def set_at(values: tuple[int, ...], k: int, value: int) -> tuple[int, ...]:
    return (*values[:k], value, *values[k + 1 :])


def test_heavy_box_moved_by_two_robots_not_paired_is_rejected() -> None:
    """spec/properties.md section 3.5 (`heavy-box-never-moves-alone`): a box that moves under
    two pushers moves under a pair, requester in joint naming the helper in help-joint
    (shared). Edit: the requester no longer names its helper as partner; both still push."""
    sc = load_scenario(SCENARIO_DIR / "two-robots-one-heavy.yaml")
    prop = BY_NAME["heavy-box-never-moves-alone"].step
    assert prop is not None

    def joint_push(sc: Scenario, s: State, c: Choice, s2: State) -> bool:
        return 0 < s2.remaining[0] < s.remaining[0] and shared(sc, s2, 0)

    s, c, s2 = first(sc, joint_push)
    assert prop(sc, s, c, s2)
    who = pushers(sc, s2, 0)
    requester = next(i for i in who if s2.robots[i].phase == P_JOINT)
    broken = edit_robot(s2, requester, partner=NONE)
    # Only the two-pusher clause is at stake: still two pushers, strong enough together.
    assert pushers(sc, broken, 0) == who
    assert not shared(sc, broken, 0)
    assert sum(broken.strength[i] for i in who) >= sc.boxes[0].weight
    assert not prop(sc, s, c, broken)


def test_an_acceptance_heard_without_the_reset_in_force_is_rejected() -> None:
    """spec/properties.md section 3.6 (`help-answered-only-after-reset`), part 2: every
    acceptance heard by a live robot other than the requester puts its reset for (box,
    requester) in force (reset_age = 0). Edit: that receiver's reset_age is reset_period, as
    if it had not heard; part 1 is unaffected (reset_period is what part 1 asks for)."""
    sc = load_scenario(SCENARIO_DIR / "three-robots-one-heavy.yaml")
    prop = BY_NAME["help-answered-only-after-reset"].step
    assert prop is not None

    def accept_heard(sc: Scenario, s: State, c: Choice, s2: State) -> bool:
        return any(r != m.a and s2.alive[r] for r, m in delivered(s, c, ACCEPT))

    s, c, s2 = first(sc, accept_heard)
    assert prop(sc, s, c, s2)
    receiver, msg = next((r, m) for r, m in delivered(s, c, ACCEPT) if r != m.a)
    pair = msg.box * sc.n + msg.a
    assert s2.robots[receiver].reset_age[pair] == 0
    period = sc.robots[receiver].params.reset_period
    reset_age = set_at(s2.robots[receiver].reset_age, pair, period)
    broken = edit_robot(s2, receiver, reset_age=reset_age)
    assert not prop(sc, s, c, broken)


def test_a_crashed_robot_with_a_behaviour_is_rejected() -> None:
    """spec/properties.md section 3.1 (`one-active-behaviour`): a crashed robot has no
    behaviour (S.alive[i] = 0 => r = blank_robot). Edit: r1 crashes while active, but keeps
    its record from before the crash, whose motivations agree with its behaviour, so only the
    crash clause is broken."""
    sc = load_scenario(SCENARIO_DIR / "two-robots-one-heavy-crash.yaml")
    prop = BY_NAME["one-active-behaviour"].state
    assert prop is not None

    def crash_while_active(sc: Scenario, s: State, c: Choice, s2: State) -> bool:
        return bool(c.faults) and s.robots[1].behaviour != IDLE and not s2.alive[1]

    s, _, s2 = first(sc, crash_while_active)
    assert prop(sc, s2)
    robots = list(s2.robots)
    robots[1] = s.robots[1]
    broken = s2._replace(robots=tuple(robots))
    assert prop(sc, broken._replace(alive=(1,) * sc.n))  # alive, the same record is fine
    assert not prop(sc, broken)


def test_each_line_of_one_active_behaviour_bites() -> None:
    """spec/properties.md section 3.1 (`one-active-behaviour`), the lines on phase, partner
    and crash: a state breaking exactly one of them is rejected. The state is a requester
    in `paired` with its helper in `help-search` (two-robots-one-heavy)."""
    sc = load_scenario(SCENARIO_DIR / "two-robots-one-heavy.yaml")
    prop = BY_NAME["one-active-behaviour"].state
    assert prop is not None

    def paired(sc: Scenario, s: State, c: Choice, s2: State) -> bool:
        return any(r.phase == P_PAIRED for r in s2.robots)

    _, _, s2 = first(sc, paired)
    assert prop(sc, s2)
    req = next(i for i, r in enumerate(s2.robots) if r.phase == P_PAIRED)
    helper = s2.robots[req].partner
    own = s2.robots[req].behaviour
    itself = help_slot(sc, own, req)
    m = set_at(set_at(s2.robots[req].m, own, 0), itself, sc.robots[req].params.theta)
    broken = [
        edit_robot(s2, req, phase=P_IDLE),  # idle iff no behaviour
        edit_robot(s2, req, phase=P_H_SEARCH),  # a push slot in a helper phase
        edit_robot(s2, helper, phase=P_WAIT),  # a help slot in a requester phase
        edit_robot(s2, req, partner=NONE),  # paired without a partner
        edit_robot(s2, helper, partner=req),  # a partner outside paired and joint
        edit_robot(s2, req, behaviour=itself, phase=P_H_SEARCH, partner=NONE, m=m),  # k = i
    ]
    for state in broken:
        assert not prop(sc, state)
    crashed = initial(sc)._replace(alive=(0, 1))
    assert prop(sc, crashed)  # a blank record
    assert not prop(sc, edit_robot(crashed, 0, elapsed=1))  # crashed, not blank


def test_an_acceptance_of_a_request_not_heard_is_rejected() -> None:
    """spec/properties.md section 3.7 (`handshake-in-order`), H1: an accept(h, j, k) answers
    a request heard within tau (t.robots[h].req_age[j*n + k] < tau_h). Edit: the acceptor's
    req_age for the pair is tau; its new help behaviour, the first half of H1, is unchanged."""
    sc = load_scenario(SCENARIO_DIR / "two-robots-one-heavy.yaml")
    prop = BY_NAME["handshake-in-order"].step
    assert prop is not None

    def accept_sent(sc: Scenario, s: State, c: Choice, s2: State) -> bool:
        return bool(sent(s2, ACCEPT))

    s, c, s2 = first(sc, accept_sent)
    assert prop(sc, s, c, s2)
    msg = next(iter(sent(s2, ACCEPT)))
    h, pair = msg.sender, msg.box * sc.n + msg.a
    assert s2.robots[h].behaviour == help_slot(sc, msg.box, msg.a) != s.robots[h].behaviour
    tau = sc.robots[h].params.tau
    broken = edit_robot(s2, h, req_age=set_at(s2.robots[h].req_age, pair, tau))
    assert not prop(sc, s, c, broken)
