"""Worst- and best-case times over every run that mission-completes is about, computed on the
explored graph (spec/checking.md section 9): what no number of simulations can give.

When mission-completes holds, the runs its verdict is about (those that end where ``able``
holds) are exactly the runs that reach a state with every box at the wall, a *goal*: any
other would be a counterexample. A run's mission time is its number of steps, one tick each
(spec/model.md section 1), so the worst and the best case are the longest and the shortest
path from the initial state to a goal. The graph of the states that reach a goal is acyclic
unless a cycle where ``able`` fails can still be left by a fault toward a goal; a run may then
go round it any number of times, and the worst case has no bound.

The time from a help request to the joint push is measured per *episode* of a robot ``k`` on
a box ``j`` (spec/checking.md section 9): from the tick ``k`` enters ``wait`` from outside the
requester phases, while it stays there on ``push(j)``, to the first tick ``k`` and a partner
push ``j`` together. While exploring, :class:`Recorder` keeps per state one small code per
robot, read off the state alone; an episode is then a path in the subgraph of the states
whose code says "asking, not yet pushed jointly", and its longest and shortest times are
found on the strongly connected components of that subgraph, in one pass each.
"""

from __future__ import annotations

from array import array
from collections import deque
from collections.abc import Collection, Sequence

from model_check.bfs.explore import Graph
from model_check.bfs.liveness import components
from model_check.engine import Span, Status, Times, Verdict
from model_check.properties import sent, shared
from reference.model import DONE, P_JOINT, REQUESTER_PHASES, Message, State
from reference.scenario import Scenario

MISSION = "mission-completes"

# A robot's code in a state is 4 * box + one of these, or OUTSIDE (spec/checking.md 9).
ASKING = 0  # in a requester phase on push(box), the box not at the wall, no joint push now
SHARED = 1  # in joint on push(box), pushing it with its partner: shared(S, box)
WALL = 2  # just pushed box to the wall, it and one partner the only pushers
STALE = 3  # in a requester phase on push(box), which another robot got to the wall
OUTSIDE = -1  # none of these: not in a requester phase, and no joint push to the wall now


def code(scenario: Scenario, s: State, k: int, dones: Collection[Message]) -> int:
    """Robot ``k``'s code in ``s``, whose tick sent ``dones``: what an episode of it needs
    to know of the state."""
    r = s.robots[k]
    if s.alive[k] and r.phase in REQUESTER_PHASES:
        j = r.behaviour  # a requester phase runs a push slot, whose number is its box
        if not s.remaining[j]:
            return 4 * j + STALE
        return 4 * j + (SHARED if r.phase == P_JOINT and shared(scenario, s, j) else ASKING)
    # In the tick a box reaches the wall its pushers, and only they, know it done, and its
    # owner says so (spec/properties.md section 1, P_j): k and one partner pushed it there.
    for msg in dones:
        j = msg.box
        if msg.sender == k and sum(x.done[j] for x in s.robots) == 2:
            return 4 * j + WALL
    return OUTSIDE


class Recorder:
    """What the times need of each expanded state, in BFS id order: whether it is a goal,
    and each robot's :func:`code` (a byte per robot while the codes fit in one)."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.goal = bytearray()
        self.codes = array("b" if 4 * scenario.m + STALE <= 127 else "h")

    def add(self, state: State) -> None:
        self.goal.append(not any(state.remaining))
        dones = sent(state, DONE)
        self.codes.extend(code(self.scenario, state, k, dones) for k in range(self.scenario.n))


def guarantees(graph: Graph, recorder: Recorder | None, verdicts: Sequence[Verdict]) -> Times:
    """The times, where mission-completes holds; else why they are not reported."""
    verdict = next((v for v in verdicts if v.prop.name == MISSION), None)
    if verdict is None or recorder is None:
        return Times(reason=f"{MISSION} not checked")
    if verdict.status != Status.HOLDS:
        word = "VIOLATED" if verdict.status == Status.VIOLATED else verdict.status
        return Times(reason=f"{MISSION} {word}")
    assert graph.complete
    assert len(recorder.goal) == graph.states
    longest, good = _to_goal(graph, recorder.goal)
    best = graph.depth(recorder.goal.index(1))  # BFS: the shallowest goal is the nearest
    infinite = graph.states + 1
    if longest[0] >= infinite:
        return Times(Span(None, best), _episodes(graph, recorder, good))
    return Times(
        Span(longest[0], best),
        _episodes(graph, recorder, good),
        _longest_run(graph, longest, good),
    )


def _to_goal(graph: Graph, goal: bytearray) -> tuple[array, bytearray]:  # type: ignore[type-arg]
    """Per state: the most steps to a goal (``graph.states + 1``: no bound) and whether it
    reaches one. Components come after every component they reach, so one pass decides."""
    n = graph.states
    infinite = n + 1
    on_cycle, order, ends_at = components(graph, array("b", bytes(n)))
    longest = array("i", [-1]) * n
    good = bytearray(n)
    begin = 0
    for end in ends_at:
        members = order[begin:end]
        begin = end
        if on_cycle[members[0]]:
            # Every member reaches every other: one that reaches a goal lets a run loop first.
            if any(good[v] for u in members for v in graph.successors(u)):
                for u in members:
                    good[u], longest[u] = 1, infinite
            continue
        u = members[0]
        if goal[u]:
            good[u], longest[u] = 1, 0
            continue
        after = [longest[v] for v in graph.successors(u) if good[v]]
        if after:
            good[u], longest[u] = 1, min(infinite, max(after) + 1)
    return longest, good


def _longest_run(graph: Graph, longest: array, good: bytearray) -> list[int]:  # type: ignore[type-arg]
    """The choice indices of a longest run to a goal: each step the first choice that keeps
    the most steps ahead."""
    path, u = [], 0
    while longest[u]:
        k, u = next(
            (k, v)
            for k, v in enumerate(graph.successors(u))
            if good[v] and longest[v] == longest[u] - 1
        )
        path.append(k)
    return path


def _episodes(graph: Graph, recorder: Recorder, good: bytearray) -> Span | None:
    """The longest and shortest episode time over every robot (None: no episode on these
    runs reaches a joint push)."""
    n, robots, codes = graph.states, recorder.scenario.n, recorder.codes
    infinite = n + 1
    worst: int | None = -1
    best: int | None = None
    for k in range(robots):
        mine = codes[k::robots]
        # The subgraph of an episode: the states that reach a goal where k asks for box j.
        label = array(
            "i",
            [c // 4 if c >= 0 and c % 4 == ASKING and good[u] else -1 for u, c in enumerate(mine)],
        )
        starts = [
            v
            for u in range(n)
            if mine[u] < 0 or mine[u] % 4 == WALL
            for v in graph.successors(u)
            if label[v] >= 0
        ]
        if not starts:
            continue
        after = _after(graph, label, mine, good)
        longest = max(after[v] for v in starts)
        if longest < 0:
            continue
        if worst is not None:
            worst = None if longest >= infinite else max(worst, longest)
        shortest = _shortest(graph, label, mine, good, starts)
        best = shortest if best is None else min(best, shortest)
    if best is None:
        return None
    return Span(worst, best)


def _ends(mine: array, good: bytearray, label: array, u: int, v: int) -> bool:  # type: ignore[type-arg]
    """The step u -> v is the joint push that ends the episode k is in at u."""
    return bool(good[v]) and mine[v] in (4 * label[u] + SHARED, 4 * label[u] + WALL)


def _after(graph: Graph, label: array, mine: array, good: bytearray) -> array:  # type: ignore[type-arg]
    """Per state of the subgraph: the most steps from it to the joint push (-1: none;
    ``graph.states + 1``: no bound, a cycle of the subgraph comes first)."""
    n = graph.states
    infinite = n + 1
    on_cycle, order, ends_at = components(graph, label)
    after = array("i", [-1]) * n
    begin = 0
    for end in ends_at:
        members = order[begin:end]
        begin = end
        best = -1
        for u in members:
            for v in graph.successors(u):
                if _ends(mine, good, label, u, v):
                    best = max(best, 1)
                elif label[v] == label[u] and after[v] >= 0:
                    best = max(best, min(infinite, after[v] + 1))
        if on_cycle[members[0]] and best >= 0:
            best = infinite
        for u in members:
            after[u] = best
    return after


def _shortest(
    graph: Graph,
    label: array,  # type: ignore[type-arg]
    mine: array,  # type: ignore[type-arg]
    good: bytearray,
    starts: list[int],
) -> int:
    """The fewest steps from any start to a joint push, breadth-first inside the subgraph."""
    seen = dict.fromkeys(starts, 0)
    queue = deque(seen)
    while queue:
        u = queue.popleft()
        for v in graph.successors(u):
            if _ends(mine, good, label, u, v):
                return seen[u] + 1
            if label[v] == label[u] and v not in seen:
                seen[v] = seen[u] + 1
                queue.append(v)
    raise AssertionError("a start reaches a joint push: its longest time is not -1")
