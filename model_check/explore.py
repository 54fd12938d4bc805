"""Breadth-first exploration of the model's state graph (spec/checking.md section 1).

The explorer knows no rule of the model: it steps every ``reference.model.choices`` of a
state with ``step`` (handing it the decisions each robot made before from the same record,
spec/checking.md section 1) and stores what it finds. States get ids in the order BFS
discovers them; for each id it keeps the parent id and the index of the choice that led to it
(so a shortest path is rebuilt by replaying choice indices, never stored), and the successor
ids of every expanded state (so liveness can be judged on the whole graph afterwards).

A state is stored as its key (:class:`Parts`): each distinct robot state and each distinct
channel is kept once and named by its index, so a state is a short tuple of ints (SPIN's
collapse compression). The visited set maps the ``hash()`` of each key to the state's id
(:class:`Visited`); a key holds only ints, whose tuple hash does not depend on
PYTHONHASHSEED, and parts are indexed in the order BFS meets them, so ids and traces are the
same in every run. Two different states with one 64-bit hash would be merged;
:attr:`Graph.collision_odds` reports the chance of that, as TLC does for its fingerprints.
States live only in the BFS queue, as keys packed into bytes while they wait.

Memory is flat arrays throughout (spec/checking.md section 1): per state its hash (8 bytes),
a visited slot (4 bytes, a table at most half full), parent (4), choice index (4), terminal
flag (1) and successor offset (8), plus 4 bytes per transition; waiting keys sit packed and
compressed in the queue (:class:`Waiting`). No Python object is kept per state.
"""

from __future__ import annotations

import os
import struct
import time
import zlib
from array import array
from bisect import bisect_right
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from model_check.engine import Bounds
from reference.model import (
    MESSAGE_KINDS,
    Choice,
    Copy,
    Memo,
    Message,
    RobotState,
    State,
    choices,
    initial,
    is_terminal,
    iter_choices,
    step,
)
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


class Visited:
    """A set of state hashes, each with the id it was added as: open addressing over two
    arrays, so a state costs 8 bytes of hash and 8 or fewer of table where a dict of int
    objects costs about 95. Linear probing; the table doubles when half full."""

    def __init__(self) -> None:
        self.hashes = array("q")  # by id
        self.slots = array("i", bytes(4 * 1024))  # id + 1, or 0 for empty
        self.mask = 1023

    def __len__(self) -> int:
        return len(self.hashes)

    def add(self, key: int) -> tuple[int, bool]:
        """(the id of ``key``, whether it is new); a new key gets the next id."""
        slots, hashes, mask = self.slots, self.hashes, self.mask
        i = key & mask
        while True:
            v = slots[i]
            if v == 0:
                break
            if hashes[v - 1] == key:
                return v - 1, False
            i = (i + 1) & mask
        new = len(hashes)
        hashes.append(key)
        slots[i] = new + 1
        if 2 * (new + 1) > mask:
            self._grow()
        return new, True

    def _grow(self) -> None:
        mask = 2 * self.mask + 1
        slots = array("i", bytes(4 * (mask + 1)))
        for v, key in enumerate(self.hashes, 1):
            i = key & mask
            while slots[i]:
                i = (i + 1) & mask
            slots[i] = v
        self.slots, self.mask = slots, mask


class Parts:
    """States as keys: short tuples of ints, from which the state is rebuilt.

    A key is the number of each robot's record in :attr:`robots`, the number of the channel
    in :attr:`channels`, then the world's ints (``remaining``, ``strength``, ``alive``,
    ``fired``, ``losses_left``, ``clock``). Records and channels are few beside the states
    they make up (ladder-r3-b3-d2-l0: 253 records and 1,345 channels in its first 650,000
    states), so each is kept once and a state costs a key of ``3n + m + faults + 3`` ints.

    Records are kept as objects. Channels are kept packed, a byte per value: four robots on
    a lossy channel make tens of thousands of them, at a kilobyte each as objects. A channel
    is known by its ``hash()``, as a state is in the visited set, so two channels with one
    64-bit hash would be taken for one (:attr:`Graph.collision_odds` counts them too).
    """

    def __init__(self, scenario: Scenario) -> None:
        self.robots: list[RobotState] = []
        self.channels: list[bytes] = []  # packed: receiver, age, then the message, per copy
        self._robot_index: dict[RobotState, int] = {}
        self._channel_index: dict[int, int] = {}  # by hash
        self._seen: dict[int, tuple[RobotState, int]] = {}
        n, m = scenario.n, scenario.m
        self._n = n
        # Where each world field ends in a key, after the n robot indices and the channel's.
        self._ends = tuple(
            n + 1 + k for k in (m, m + n, m + 2 * n, m + 2 * n + len(scenario.faults))
        )
        self._codec = struct.Struct(f"<{self._ends[-1] + 2}q")
        # Every value of a copy is an age up to d_max + 1, a robot, a box, a message kind or
        # a request type, or NONE.
        small = max(n, m, scenario.channel.delay_max + 2, len(MESSAGE_KINDS)) < 127
        self._copy_code = "b" if small else "i"

    def forget(self) -> None:
        """Drop the cache of robot-state objects seen since the last call (see :meth:`key`)."""
        self._seen.clear()

    SEEN = 4096
    """At most this many objects in the cache: a state with a hundred thousand successors
    makes a fresh record for each pusher in each, and the cache would hold them all."""

    def key(self, state: State) -> tuple[int, ...]:
        robot_index, channel_index, seen = self._robot_index, self._channel_index, self._seen
        key: list[int] = []
        for r in state.robots:
            # The successors of one state share most robot-state objects (the decision memo
            # hands out one per distinct input), and a look-up by identity costs a small part
            # of one that hashes and compares a record of a hundred ints. The cache holds
            # each object it names, so no id is reused while it stands.
            hit = seen.get(id(r))
            if hit is not None:
                key.append(hit[1])
                continue
            k = robot_index.get(r)
            if k is None:
                k = robot_index[r] = len(self.robots)
                self.robots.append(r)
            if len(seen) >= self.SEEN:
                seen.clear()
            seen[id(r)] = (r, k)
            key.append(k)
        h = hash(state.channel)
        k = channel_index.get(h)
        if k is None:
            k = channel_index[h] = len(self.channels)
            flat: list[int] = []
            for receiver, msg, age in state.channel:
                flat += (receiver, age, *msg)
            self.channels.append(struct.pack(f"<{len(flat)}{self._copy_code}", *flat))
        key.append(k)
        for part in state[1:5]:
            key += part
        key.append(state.losses_left)
        key.append(state.clock)
        return tuple(key)

    def state(self, key: tuple[int, ...]) -> State:
        """The state of a key that :meth:`key` gave."""
        n = self._n
        r, s, a, f = self._ends
        packed = self.channels[key[n]]
        flat = struct.unpack(
            f"<{len(packed) // struct.calcsize(self._copy_code)}{self._copy_code}", packed
        )
        channel = tuple(
            [
                Copy(flat[at], Message(*flat[at + 2 : at + 7]), flat[at + 1])
                for at in range(0, len(flat), 7)
            ]
        )
        return State(
            tuple([self.robots[k] for k in key[:n]]),
            key[n + 1 : r],
            key[r:s],
            key[s:a],
            key[a:f],
            channel,
            key[f],
            key[f + 1],
        )

    def pack(self, key: tuple[int, ...]) -> bytes:
        return self._codec.pack(*key)

    def unpack(self, data: bytes) -> tuple[int, ...]:
        return self._codec.unpack(data)


DECISIONS = 1024
"""The explorer keeps the decisions of this many (robot, record) pairs, those used last: a
decision holds a record of about a kilobyte, and BFS meets a record in states it found close
together, so few are needed for most hits."""


class Waiting:
    """The BFS queue of packed keys (:class:`Parts`), first in first out.

    States are discovered in id order and expanded in the same order, so the queue holds no
    ids: the state popped is the one after the last popped. Packed keys, each after its
    length, go into a tail buffer, and every full 64 KiB of it is compressed (zlib, level 1:
    keys found together share most of their bytes, so the 120-byte key of a three-robot,
    three-box state waits in about 6).
    """

    BLOCK = 1 << 16

    def __init__(self) -> None:
        self.blocks: deque[bytes] = deque()  # compressed, oldest first
        self.tail = bytearray()  # the newest states, not compressed yet
        self.head = b""  # the oldest states, decompressed, being popped from ``at``
        self.at = 0
        self.count = 0

    def __len__(self) -> int:
        return self.count

    def push(self, packed: bytes) -> None:
        self.tail += len(packed).to_bytes(4, "little")
        self.tail += packed
        self.count += 1
        if len(self.tail) >= self.BLOCK:
            self.blocks.append(zlib.compress(self.tail, 1))
            self.tail = bytearray()

    def pop(self) -> bytes:
        if not self.count:
            raise IndexError("pop from an empty queue")
        if self.at >= len(self.head):
            if self.blocks:
                self.head = zlib.decompress(self.blocks.popleft())
            else:
                self.head, self.tail = bytes(self.tail), bytearray()
            self.at = 0
        begin = self.at + 4
        self.at = begin + int.from_bytes(self.head[self.at : begin], "little")
        self.count -= 1
        return self.head[begin : self.at]


def rss_mib() -> float:
    """The resident size of this process now, in MiB (0 where /proc is not there)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            pages = int(f.read().split()[1])
    except (OSError, ValueError, IndexError):
        return 0.0
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def default_memory_mib() -> int | None:
    """A resident-size bound for runs given none: this process's size now plus 80% of the
    memory the system has available, so a run too large for the machine ends as
    ``max-memory`` instead of being killed (None where /proc/meminfo is not there)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            fields = dict(line.split(":", 1) for line in f)
        available_kib = int(fields["MemAvailable"].split()[0])
    except (OSError, ValueError, KeyError, IndexError):
        return None
    return int(rss_mib() + 0.8 * available_kib / 1024)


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
    next_report = started + 2.0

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
            next_report = time.monotonic() + 2.0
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
