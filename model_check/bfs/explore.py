"""Breadth-first exploration of the model's state graph (spec/checking.md section 1).

The explorer knows no rule of the model: it steps every ``reference.model.choices`` of a
state with ``step`` (handing it the decisions each robot made before from the same record,
spec/checking.md section 1) and stores what it finds (``model_check.bfs.storage``). States
get ids in the order BFS discovers them; for each id it keeps the parent id and the index of
the choice that led to it (so a shortest path is rebuilt by replaying choice indices, never
stored), and the successor ids of every expanded state (so liveness can be judged on the
whole graph afterwards).

Memory is flat arrays throughout (spec/checking.md section 1): per state its hash (8 bytes),
a visited slot (4 bytes, a table at most half full), parent (4), choice index (4), terminal
flag (1) and successor offset (8), plus 4 bytes per transition; waiting keys sit packed and
compressed in the queue (:class:`~model_check.bfs.storage.Waiting`). No Python object is
kept per state.
"""

from __future__ import annotations

import time
from array import array
from bisect import bisect_right
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from model_check.bfs.storage import Parts, Visited, Waiting
from model_check.engine import PROGRESS_SECONDS, Bounds, rss_mib
from reference.model import Choice, Memo, State, initial, is_terminal, iter_choices, step
from reference.scenario import Scenario

Successor = tuple[int, Choice, State, int, bool]
"""(choice index, choice, next state, its id, whether this step found it first)."""
Visit = Callable[["Graph", int, State, Iterator[Successor]], None]
"""Called once per expanded state: (graph, its id, the state, its successors). The
successors come one by one, in choice order, each stepped as it is asked for, so a state
with thousands of them never holds them all; what the visit leaves unread the explorer
steps through after it."""


@dataclass
class Graph:
    """The explored part of the state graph.

    ``succ_start[u]:succ_start[u+1]`` indexes ``succ`` for the successors of an expanded state
    ``u`` (ids in choice order); states never expanded (the run stopped first) have no entry.
    States at depth ``d`` have the ids ``level_start[d]`` up to ``level_start[d + 1]``.
    """

    scenario: Scenario
    parent: array  # type: ignore[type-arg]
    parent_choice: array  # type: ignore[type-arg]
    level_start: array  # type: ignore[type-arg]  # the first id of each BFS depth
    succ_start: array  # type: ignore[type-arg]
    succ: array  # type: ignore[type-arg]
    terminal: bytearray
    transitions: int = 0
    stopped: str | None = None  # the bound hit, or "interrupted"; None when exhaustive
    seconds: float = 0.0
    peak_rss_mib: float = 0.0
    visited: Visited = field(default_factory=lambda: Visited())
    channels: int = 0  # distinct channels met, each known by its hash too (:class:`Parts`)

    @property
    def states(self) -> int:
        return len(self.parent)

    @property
    def expanded(self) -> int:
        return len(self.succ_start) - 1

    @property
    def complete(self) -> bool:
        return self.stopped is None

    @property
    def max_depth(self) -> int:
        return len(self.level_start) - 1

    def depth(self, u: int) -> int:
        """The BFS depth of ``u``: ids grow with depth, so a search of the level starts."""
        return bisect_right(self.level_start, u) - 1

    @property
    def collision_odds(self) -> float:
        """Probability that two of the states, or two of the channels, share a 64-bit hash
        (birthday bound)."""
        n, c = self.states, self.channels
        return min(1.0, (n * (n - 1) + c * (c - 1)) / 2 / 2.0**64)

    def successors(self, u: int) -> array:  # type: ignore[type-arg]
        return self.succ[self.succ_start[u] : self.succ_start[u + 1]]

    def path(self, u: int) -> list[int]:
        """The choice indices of the shortest path from the initial state to ``u``."""
        indices = []
        while self.parent[u] >= 0:
            indices.append(self.parent_choice[u])
            u = self.parent[u]
        return indices[::-1]


DECISIONS = 1024
"""The explorer keeps the decisions of this many (robot, record) pairs, those used last: a
decision holds a record of about a kilobyte, and BFS meets a record in states it found close
together, so few are needed for most hits."""


def explore(
    scenario: Scenario,
    bounds: Bounds = Bounds(),
    visit: Visit | None = None,
    progress: Callable[[Graph, int], None] | None = None,
    stop: Callable[[], bool] | None = None,
) -> Graph:
    """Explore breadth-first from the initial state until done or a bound is hit.

    ``visit`` sees every expanded state with its successors (the checker evaluates state and
    step properties there); ``stop`` is polled to end early (every property decided);
    ``progress(graph, queue length)`` is called about every two seconds. Ctrl-C ends the run
    like a bound, with ``stopped = "interrupted"``.
    """
    started = time.monotonic()
    graph = Graph(
        scenario,
        parent=array("i"),
        parent_choice=array("i"),
        level_start=array("i", [0]),
        succ_start=array("q", [0]),
        succ=array("i"),
        terminal=bytearray(),
    )
    visited = graph.visited
    parts = Parts(scenario)
    # Robot i's decisions from each distinct record (its number in parts): they serve every
    # state in which it has that record; the DECISIONS used last are kept.
    decisions: dict[tuple[int, int], Memo] = {}
    queue = Waiting()

    def add(state: State, parent: int, choice_index: int, depth: int) -> tuple[int, bool]:
        key = parts.key(state)
        v, is_new = visited.add(hash(key))
        if is_new:
            graph.parent.append(parent)
            graph.parent_choice.append(choice_index)
            if depth == len(graph.level_start):
                graph.level_start.append(v)
            graph.terminal.append(is_terminal(state))
            queue.push(parts.pack(key))
        return v, is_new

    add(initial(scenario), -1, -1, 0)
    next_check = 0
    next_report = started + PROGRESS_SECONDS

    def bound_hit() -> str | None:
        """The bound hit, looked at once 1024 steps have passed since the last look: steps,
        not expansions, since one state may have a hundred thousand successors."""
        nonlocal next_check, next_report
        if bounds.max_states is not None and graph.states >= bounds.max_states:
            return "max-states"  # and states are left to expand
        if graph.transitions < next_check:
            return None
        next_check = graph.transitions + 1024
        reason = _bound_hit(graph, bounds, started)
        if reason is None and progress is not None and time.monotonic() >= next_report:
            next_report = time.monotonic() + PROGRESS_SECONDS
            graph.seconds = time.monotonic() - started
            graph.peak_rss_mib = max(graph.peak_rss_mib, rss_mib())
            progress(graph, len(queue))
        return reason

    try:
        while queue:
            graph.stopped = bound_hit()
            if graph.stopped is not None:
                break
            if stop is not None and stop():
                graph.stopped = "decided"
                break
            u = graph.expanded  # the queue pops in id order
            key = parts.unpack(queue.pop())
            state = parts.state(key)
            memo = []
            for ik in enumerate(key[: scenario.n]):
                mine = decisions.pop(ik, None)  # and back in last: least recently used first
                if mine is None:
                    mine = {}
                    if len(decisions) >= DECISIONS:
                        del decisions[next(iter(decisions))]
                decisions[ik] = mine
                memo.append(mine)
            depth = graph.depth(u)
            if (
                bounds.max_depth is not None
                and depth >= bounds.max_depth
                and not is_terminal(state)
            ):
                graph.stopped = "max-depth"  # BFS: every shallower state is expanded
                break

            def expand(
                state: State = state, u: int = u, depth: int = depth, memo: list[Memo] = memo
            ) -> Iterator[Successor]:
                parts.forget()
                # One at a time: the choices of a state can outnumber the memory.
                for k, choice in enumerate(iter_choices(scenario, state)):
                    reason = bound_hit()
                    if reason is not None:
                        raise _Cut(reason)
                    nxt = step(scenario, state, choice, memo=memo)
                    v, is_new = add(nxt, u, k, depth + 1)
                    graph.succ.append(v)
                    graph.transitions += 1
                    yield k, choice, nxt, v, is_new

            successors = expand()
            try:
                if visit is not None:
                    visit(graph, u, state, successors)
                for _ in successors:
                    pass
            except _Cut as cut:
                # u stays unexpanded: the visit never saw its end, and its successors found
                # so far wait in the queue like any other state found.
                graph.stopped = cut.reason
                break
            graph.succ_start.append(len(graph.succ))
    except KeyboardInterrupt:
        graph.stopped = "interrupted"
    del graph.succ[graph.succ_start[-1] :]  # those of a state whose expansion was cut
    graph.channels = len(parts.channels)
    graph.seconds = time.monotonic() - started
    graph.peak_rss_mib = max(graph.peak_rss_mib, rss_mib())
    return graph


class _Cut(Exception):
    """A bound hit in the middle of an expansion."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _bound_hit(graph: Graph, bounds: Bounds, started: float) -> str | None:
    if bounds.max_seconds is not None and time.monotonic() - started >= bounds.max_seconds:
        return "max-seconds"
    rss = rss_mib()  # always: the peak is reported (a read of /proc, ~10 us per 1024 steps)
    graph.peak_rss_mib = max(graph.peak_rss_mib, rss)
    if bounds.max_memory_mib is not None and rss >= bounds.max_memory_mib:
        return "max-memory"
    return None
