"""Breadth-first exploration of the model's state graph (spec/checking.md section 1).

The explorer knows no rule of the model: it steps every ``reference.model.choices`` of a
state with ``step`` (sharing one memo of robot decisions, as ``successors`` does) and stores
what it finds. States get ids in the order BFS discovers them; for each id it keeps the parent
id and the index of the choice that led to it (so a shortest path is rebuilt by replaying
choice indices, never stored), and the successor ids of every expanded state (so liveness can
be judged on the whole graph afterwards). States live only in the BFS queue, packed into
bytes while they wait (``reference.model.pack``).

The visited set maps each state's ``hash()`` to its id. A state holds only ints, whose tuple
hash does not depend on PYTHONHASHSEED, so ids and traces are the same in every run. Two
different states with one 64-bit hash would be merged; :attr:`Graph.collision_odds` reports
the chance of that, as TLC does for its fingerprints.
"""

from __future__ import annotations

import os
import time
from array import array
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from reference.model import (
    Choice,
    Memo,
    State,
    choices,
    initial,
    is_terminal,
    pack,
    step,
    unpack,
)
from reference.scenario import Scenario

Successor = tuple[int, Choice, State, int, bool]
"""(choice index, choice, next state, its id, whether this step found it first)."""
Visit = Callable[["Graph", int, State, Iterator[Successor]], None]
"""Called once per expanded state: (graph, its id, the state, its successors). The
successors come one by one, in choice order, each stepped as it is asked for, so a state
with thousands of them never holds them all; what the visit leaves unread the explorer
steps through after it."""


@dataclass(frozen=True)
class Bounds:
    """Where exploration stops (``None``: no bound). Hitting one makes a verdict unknown."""

    max_states: int | None = None
    max_depth: int | None = None
    max_seconds: float | None = None
    max_memory_mib: int | None = None


@dataclass
class Graph:
    """The explored part of the state graph.

    ``succ_start[u]:succ_start[u+1]`` indexes ``succ`` for the successors of an expanded state
    ``u`` (ids in choice order); states never expanded (the run stopped first) have no entry.
    """

    scenario: Scenario
    parent: array  # type: ignore[type-arg]
    parent_choice: array  # type: ignore[type-arg]
    depth: array  # type: ignore[type-arg]
    succ_start: array  # type: ignore[type-arg]
    succ: array  # type: ignore[type-arg]
    terminal: bytearray
    transitions: int = 0
    stopped: str | None = None  # the bound hit, or "interrupted"; None when exhaustive
    seconds: float = 0.0
    peak_rss_mib: float = 0.0
    index: dict[int, int] = field(default_factory=dict)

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
        return max(self.depth, default=0)

    @property
    def collision_odds(self) -> float:
        """Probability that two of the states share a 64-bit hash (birthday bound)."""
        n = self.states
        return min(1.0, n * (n - 1) / 2 / 2.0**64)

    def successors(self, u: int) -> array:  # type: ignore[type-arg]
        return self.succ[self.succ_start[u] : self.succ_start[u + 1]]

    def path(self, u: int) -> list[int]:
        """The choice indices of the shortest path from the initial state to ``u``."""
        indices = []
        while self.parent[u] >= 0:
            indices.append(self.parent_choice[u])
            u = self.parent[u]
        return indices[::-1]


def rss_mib() -> float:
    """The resident size of this process now, in MiB (0 where /proc is not there)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            pages = int(f.read().split()[1])
    except (OSError, ValueError, IndexError):
        return 0.0
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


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
        parent=array("q"),
        parent_choice=array("l"),
        depth=array("l"),
        succ_start=array("q", [0]),
        succ=array("q"),
        terminal=bytearray(),
    )
    index = graph.index

    def add(state: State, parent: int, choice_index: int, depth: int) -> tuple[int, bool]:
        key = hash(state)
        known = index.get(key)
        if known is not None:
            return known, False
        new = len(graph.parent)
        index[key] = new
        graph.parent.append(parent)
        graph.parent_choice.append(choice_index)
        graph.depth.append(depth)
        graph.terminal.append(is_terminal(state))
        return new, True

    def enqueue(v: int, state: State) -> None:
        # Packed, a waiting state costs a tenth of its tuples; a state whose values do not
        # fit 16 bits (the no-saturation mutant) waits as it is.
        try:
            queue.append((v, pack(state)))
        except OverflowError:
            queue.append((v, state))

    s0 = initial(scenario)
    add(s0, -1, -1, 0)
    queue: deque[tuple[int, State | bytes]] = deque()
    enqueue(0, s0)
    next_check = 0
    next_report = started + 2.0
    try:
        while queue:
            if bounds.max_states is not None and graph.states >= bounds.max_states:
                graph.stopped = "max-states"  # and states are left to expand
                break
            # Every 1024 steps, not expansions: one state may have thousands of successors.
            if graph.transitions >= next_check:
                next_check = graph.transitions + 1024
                reason = _bound_hit(graph, bounds, started)
                if reason is not None:
                    graph.stopped = reason
                    break
                if progress is not None and time.monotonic() >= next_report:
                    next_report = time.monotonic() + 2.0
                    graph.seconds = time.monotonic() - started
                    graph.peak_rss_mib = max(graph.peak_rss_mib, rss_mib())
                    progress(graph, len(queue))
            if stop is not None and stop():
                graph.stopped = "decided"
                break
            u, waiting = queue.popleft()
            state = unpack(scenario, waiting) if isinstance(waiting, bytes) else waiting
            depth = graph.depth[u]
            if (
                bounds.max_depth is not None
                and depth >= bounds.max_depth
                and not is_terminal(state)
            ):
                graph.stopped = "max-depth"  # BFS: every shallower state is expanded
                break

            def expand(state: State = state, u: int = u, depth: int = depth) -> Iterator[Successor]:
                memo: Memo = {}
                for k, choice in enumerate(choices(scenario, state)):
                    nxt = step(scenario, state, choice, memo=memo)
                    v, is_new = add(nxt, u, k, depth + 1)
                    if is_new:
                        enqueue(v, nxt)
                    graph.succ.append(v)
                    graph.transitions += 1
                    yield k, choice, nxt, v, is_new

            successors = expand()
            if visit is not None:
                visit(graph, u, state, successors)
            for _ in successors:
                pass
            graph.succ_start.append(len(graph.succ))
    except KeyboardInterrupt:
        graph.stopped = "interrupted"
    graph.seconds = time.monotonic() - started
    graph.peak_rss_mib = max(graph.peak_rss_mib, rss_mib())
    return graph


def _bound_hit(graph: Graph, bounds: Bounds, started: float) -> str | None:
    if bounds.max_seconds is not None and time.monotonic() - started >= bounds.max_seconds:
        return "max-seconds"
    if bounds.max_memory_mib is not None:
        rss = rss_mib()
        graph.peak_rss_mib = max(graph.peak_rss_mib, rss)
        if rss >= bounds.max_memory_mib:
            return "max-memory"
    return None


def replay(scenario: Scenario, indices: list[int]) -> list[tuple[Choice, State]]:
    """The states along a path given as choice indices, from the initial state."""
    state = initial(scenario)
    path = []
    for k in indices:
        options = choices(scenario, state)
        if not 0 <= k < len(options):
            raise ValueError(f"choice index {k} out of range: {len(options)} choices")
        choice = options[k]
        state = step(scenario, state, choice)
        path.append((choice, state))
    return path
