"""Lassos on small hand-made graphs (spec/checking.md section 3.1)."""

from __future__ import annotations

from array import array

from model_check.explore import Graph
from model_check.liveness import cyclic_nodes, find_lasso

from .conftest import make


def graph(edges: dict[int, list[int]], terminal: frozenset[int] = frozenset()) -> Graph:
    """A BFS-shaped graph: node ids in discovery order, parents from the first edge in."""
    n = len(edges)
    parent, choice, depth = array("q", [-1] * n), array("l", [-1] * n), array("l", [0] * n)
    for u in range(n):
        for k, v in enumerate(edges[u]):
            if parent[v] < 0 and v != 0:
                parent[v], choice[v], depth[v] = u, k, depth[u] + 1
    start, succ = array("q", [0]), array("q")
    for u in range(n):
        succ.extend(edges[u])
        start.append(len(succ))
    return Graph(
        make(),
        parent,
        choice,
        depth,
        start,
        succ,
        bytearray(int(u in terminal) for u in range(n)),
    )


def test_cycles_are_found_and_a_dag_has_none() -> None:
    """0 -> 1 -> 2 -> 1, 2 -> 3, 3 -> 3: nodes 1, 2 and the self-loop 3 are on cycles."""
    g = graph({0: [1], 1: [2], 2: [1, 3], 3: [3]})
    assert list(cyclic_nodes(g, array("b", [0] * 4))) == [0, 1, 1, 1]
    dag = graph({0: [1, 2], 1: [2], 2: []}, terminal=frozenset({2}))
    assert list(cyclic_nodes(dag, array("b", [0] * 3))) == [0, 0, 0]


def test_eventually_fails_on_a_cycle_outside_the_goal() -> None:
    """Goal = node 3; the run 0 -> 1 -> 2 -> 1 ... avoids it forever: the stem [0] reaches
    node 1, the first node on a cycle, and the cycle 1 -> 2 -> 1 closes the lasso."""
    g = graph({0: [1], 1: [2], 2: [1, 3], 3: [3]})
    label = array("b", [0, 0, 0, -1])
    lasso = find_lasso(g, label, [0])
    assert lasso is not None
    assert lasso.stem == [0]
    assert lasso.cycle == [0, 0]
    assert lasso.loop == 1


def test_eventually_fails_on_a_terminal_state_outside_the_goal() -> None:
    """Goal = node 2; node 1 is terminal: the run 0 -> 1 ends without the goal."""
    g = graph({0: [1, 2], 1: [], 2: []}, terminal=frozenset({1, 2}))
    lasso = find_lasso(g, array("b", [0, 0, -1]), [0])
    assert lasso is not None
    assert (lasso.stem, lasso.cycle, lasso.loop) == ([0], [], None)


def test_eventually_holds_when_every_run_reaches_the_goal() -> None:
    g = graph({0: [1, 2], 1: [2], 2: [2]})
    assert find_lasso(g, array("b", [0, 0, -1]), [0]) is None


def test_leads_to_starts_where_the_trigger_holds() -> None:
    """The cycle 1 <-> 2 avoids the goal, but only node 3 triggers, and from 3 every run
    reaches the goal 4: leads-to holds. With node 1 triggering, it fails."""
    g = graph({0: [1, 3], 1: [2], 2: [1], 3: [4], 4: [4]})
    label = array("b", [0, 0, 0, 0, -1])
    assert find_lasso(g, label, [3]) is None
    lasso = find_lasso(g, label, [1])
    assert lasso is not None
    assert lasso.cycle
