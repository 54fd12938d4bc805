"""The explorer's storage (spec/checking.md section 1): the visited table and the queue are
plain containers with flat-array insides; these tests hold them to the containers they
replace, and the explorer to BFS."""

from __future__ import annotations

import dataclasses
import os
from collections import deque
from collections.abc import Iterator

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.bfs.check import check
from model_check.bfs.explore import Graph, Successor, explore
from model_check.bfs.storage import Parts, Visited, Waiting
from model_check.counterexample import replay
from model_check.engine import Bounds, default_memory_mib, rss_mib
from model_check.properties import BY_NAME
from model_check.strategies import runs, scenarios
from reference.model import MUTANTS, State, initial, successors
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario

from .conftest import SCENARIO_DIR, make

# Keys that share their low bits collide in the table and must probe past each other.
keys = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.integers(0, 7).map(lambda k: k << 40),
    st.integers(-3, 3),
)


@settings(max_examples=200, deadline=None)
@given(st.lists(keys, max_size=3000))
def test_visited_is_a_dict_from_hash_to_first_id(added: list[int]) -> None:
    table, model = Visited(), {}
    for key in added:
        is_new = key not in model
        assert table.add(key) == (model.setdefault(key, len(model)), is_new)
    assert len(table) == len(model)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.one_of(st.binary(max_size=600), st.none()), max_size=2000))
def test_waiting_is_first_in_first_out(ops: list[bytes | None]) -> None:
    """Pushes (bytes) and pops (None) in any order, across compressed blocks."""
    queue, model = Waiting(), deque[bytes]()
    for op in ops:
        if op is None:
            if model:
                assert queue.pop() == model.popleft()
        else:
            queue.push(op)
            model.append(op)
        assert len(queue) == len(model)
    while model:
        assert queue.pop() == model.popleft()
    with pytest.raises(IndexError):
        queue.pop()


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_a_key_gives_back_its_state(data: st.DataObject) -> None:
    """spec/checking.md section 1: the key of a state (parts by index, world by value)
    rebuilds an equal state, and equal keys are equal states, along drawn runs of drawn
    scenarios (faults and mutants included)."""
    sc: Scenario = data.draw(scenarios())
    sc = dataclasses.replace(sc, mutant=data.draw(st.sampled_from(["", *MUTANTS])))
    parts = Parts(sc)
    states = [initial(sc)] + [s for _, s in data.draw(runs(sc, max_ticks=25))]
    keys = [parts.key(s) for s in states]
    for s, key in zip(states, keys, strict=True):
        assert parts.state(key) == s
        assert parts.unpack(parts.pack(key)) == key
    assert len(set(keys)) == len(set(states))


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_the_explorer_steps_as_successors_does(data: st.DataObject) -> None:
    """spec/checking.md section 1: the keys and the decisions shared across states change
    nothing. Every expanded state's successors are ``successors``' (fresh caches), and
    an id always names one and the same state, a different one for each id."""
    sc: Scenario = data.draw(scenarios())
    sc = dataclasses.replace(sc, mutant=data.draw(st.sampled_from(["", *MUTANTS])))
    named: dict[int, State] = {0: initial(sc)}

    def visit(graph: Graph, u: int, state: State, found: Iterator[Successor]) -> None:
        assert named[u] == state
        listed = []
        for _, c, nxt, v, is_new in found:  # one by one: the bound may cut the expansion
            listed.append((c, nxt))
            if is_new:
                assert v == len(named)  # the next id
                named[v] = nxt
            else:
                assert named[v] == nxt
        assert listed == successors(sc, state)

    graph = explore(sc, Bounds(max_states=400), visit=visit)
    assert len(set(named.values())) == len(named) == graph.states


@pytest.mark.parametrize("limit", [2, 30, 300])
def test_a_bound_cuts_an_expansion_cleanly(limit: int) -> None:
    """spec/checking.md section 1, bounds: a bound is looked at inside an expansion too, so
    a state with hundreds of successors does not carry the run past it. The state being
    expanded stays unexpanded, with no successor listed, and no verdict takes it for a
    state without successors (no deadlock is made up)."""
    sc = load_scenario(SCENARIO_DIR / "four-robots-two-heavy-lossy.yaml")
    graph = explore(sc, Bounds(max_states=limit))
    assert graph.stopped == "max-states"
    assert graph.states == limit
    assert len(graph.succ) == graph.succ_start[-1]
    for u in range(graph.expanded):
        state = replay(sc, graph.path(u))[-1][1] if u else initial(sc)
        assert len(graph.successors(u)) == len(successors(sc, state))
    _, verdicts = check(sc, [BY_NAME["no-deadlock"]], Bounds(max_states=limit))
    assert [v.status for v in verdicts] == ["unknown"]


def test_a_long_queue_is_compressed() -> None:
    """States found together share most bytes: the keys of the first 20,000 states of a
    lossy scenario, packed, wait in a small fraction of their size and come out as they
    went in."""
    sc = load_scenario(SCENARIO_DIR / "two-robots-one-heavy-lossy.yaml")
    parts = Parts(sc)
    packed: list[bytes] = []

    def collect(graph: Graph, u: int, state: State, successors: Iterator[Successor]) -> None:
        packed.extend(parts.pack(parts.key(nxt)) for _, _, nxt, _, is_new in successors if is_new)

    explore(sc, Bounds(max_states=20_000), visit=collect)
    queue = Waiting()
    for p in packed:
        queue.push(p)
    stored = sum(len(b) for b in queue.blocks) + len(queue.tail)
    assert stored < sum(len(p) for p in packed) / 5
    assert [queue.pop() for _ in packed] == packed


def test_ids_follow_bfs_depth() -> None:
    """spec/checking.md section 1: breadth-first, so ids grow with depth and depth(u) is the
    length of the shortest path to u (shortest counterexamples)."""
    graph = explore(make())
    assert graph.complete
    for u in range(graph.states):
        assert graph.depth(u) == len(graph.path(u))
    assert graph.max_depth == graph.depth(graph.states - 1)


def test_the_default_memory_bound_leaves_room_and_is_below_the_machine() -> None:
    """spec/checking.md section 1: without --max-memory, runs stop at the size at start plus
    80% of what the system has available."""
    bound = default_memory_mib()
    assert bound is not None  # Linux: /proc/meminfo is there
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
    assert rss_mib() < bound < total
