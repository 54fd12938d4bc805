"""How the explorer stores states (spec/checking.md section 1): as short keys of ints, in a
visited set of their hashes, and packed in a compressed queue while they wait.

A state is stored as its key (:class:`Parts`): each distinct robot state and each distinct
channel is kept once and named by its index, so a state is a short tuple of ints (SPIN's
collapse compression). The visited set maps the ``hash()`` of each key to the state's id
(:class:`Visited`); a key holds only ints, whose tuple hash does not depend on
PYTHONHASHSEED, and parts are indexed in the order BFS meets them, so ids and traces are the
same in every run. Two different states with one 64-bit hash would be merged;
``Graph.collision_odds`` reports the chance of that, as TLC does for its fingerprints.
States live only in the BFS queue, as keys packed into bytes while they wait
(:class:`Waiting`).
"""

from __future__ import annotations

import struct
import zlib
from array import array
from collections import deque

from reference.model import MESSAGE_KINDS, Copy, Message, RobotState, State
from reference.scenario import Scenario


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
    64-bit hash would be taken for one (``Graph.collision_odds`` counts them too).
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
