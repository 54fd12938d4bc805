"""Lassos on small hand-made graphs (spec/checking.md section 3.1)."""

from __future__ import annotations

from array import array

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.bfs.explore import Graph
from model_check.bfs.liveness import cyclic_nodes, find_lasso

from .conftest import make


def graph(edges: dict[int, list[int]], terminal: frozenset[int] = frozenset()) -> Graph:
    """A BFS-shaped graph: node ids in discovery order, parents from the first edge in."""
    n = len(edges)
    parent, choice, depth = array("i", [-1] * n), array("i", [-1] * n), [0] * n
    for u in range(n):
        for k, v in enumerate(edges[u]):
            if parent[v] < 0 and v != 0:
                parent[v], choice[v], depth[v] = u, k, depth[u] + 1
    assert depth == sorted(depth), "node ids in BFS order"
    levels = array("i", [depth.index(d) for d in range(max(depth) + 1)])
    start, succ = array("q", [0]), array("i")
    for u in range(n):
        succ.extend(edges[u])
        start.append(len(succ))
    return Graph(
        make(),
        parent,
        choice,
        levels,
        start,
        succ,
        bytearray(int(u in terminal) for u in range(n)),
    )


def test_cycles_are_found_and_a_dag_has_none() -> None:
    """spec/checking.md section 3.1 (Tarjan marks the states on cycles): 0 -> 1 -> 2 -> 1,
    2 -> 3, 3 -> 3: nodes 1, 2 and the self-loop 3 are on cycles."""
    g = graph({0: [1], 1: [2], 2: [1, 3], 3: [3]})
    assert list(cyclic_nodes(g, array("b", [0] * 4))) == [0, 1, 1, 1]
    dag = graph({0: [1, 2], 1: [2], 2: []}, terminal=frozenset({2}))
    assert list(cyclic_nodes(dag, array("b", [0] * 3))) == [0, 0, 0]


def test_eventually_fails_on_a_cycle_outside_the_goal() -> None:
    """spec/checking.md section 3.1 (a run that enters a cycle outside Q): goal = node 3; the
    run 0 -> 1 -> 2 -> 1 ... avoids it forever: the stem [0] reaches node 1, the first node
    on a cycle, and the cycle 1 -> 2 -> 1 closes the lasso."""
    g = graph({0: [1], 1: [2], 2: [1, 3], 3: [3]})
    label = array("b", [0, 0, 0, -1])
    lasso = find_lasso(g, label, [0])
    assert lasso is not None
    assert lasso.stem == [0]
    assert lasso.cycle == [0, 0]
    assert lasso.loop == 1


def test_eventually_fails_on_a_terminal_state_outside_the_goal() -> None:
    """spec/checking.md section 3.1 (a run that ends in a terminal state outside Q): goal =
    node 2; node 1 is terminal: the run 0 -> 1 ends without the goal."""
    g = graph({0: [1, 2], 1: [], 2: []}, terminal=frozenset({1, 2}))
    lasso = find_lasso(g, array("b", [0, 0, -1]), [0])
    assert lasso is not None
    assert (lasso.stem, lasso.cycle, lasso.loop) == ([0], [], None)


def test_eventually_holds_when_every_run_reaches_the_goal() -> None:
    """spec/checking.md section 3.1 (eventually Q is leads-to from the initial state): goal =
    node 2, reached by 0 -> 2 and 0 -> 1 -> 2; the only cycle, 2 -> 2, is inside the goal, so
    the subgraph outside Q has no cycle and no terminal state: no lasso."""
    g = graph({0: [1, 2], 1: [2], 2: [2]})
    assert find_lasso(g, array("b", [0, 0, -1]), [0]) is None


def test_leads_to_starts_where_the_trigger_holds() -> None:
    """spec/checking.md section 3.1 (P ~> Q fails only from a P-state): the cycle 1 <-> 3
    avoids the goal, but only node 2 triggers, and from 2 every run reaches the goal 4:
    leads-to holds. With node 1 triggering, it fails."""
    g = graph({0: [1, 2], 1: [3], 2: [4], 3: [1], 4: [4]})
    label = array("b", [0, 0, 0, 0, -1])
    assert find_lasso(g, label, [2]) is None
    lasso = find_lasso(g, label, [1])
    assert lasso is not None
    assert lasso.cycle


@st.composite
def labelled_graphs(draw: st.DrawFn) -> tuple[dict[int, list[int]], frozenset[int], list[int]]:
    """A random graph renumbered in BFS order from node 0 (what the explorer builds), some
    terminal nodes without successors, and a label of 0 (in the subgraph) or -1 per node."""
    n = draw(st.integers(1, 9))
    raw = {u: draw(st.lists(st.integers(0, n - 1), max_size=3)) for u in range(n)}
    order, seen = [0], {0}
    for u in order:
        for v in raw[u]:
            if v not in seen:
                seen.add(v)
                order.append(v)
    new = {u: i for i, u in enumerate(order)}
    edges = {new[u]: [new[v] for v in raw[u]] for u in order}
    terminal = frozenset(u for u, out in edges.items() if not out and draw(st.booleans()))
    label = [draw(st.sampled_from([0, 0, -1])) for _ in edges]
    return edges, terminal, label


def _subgraph(
    edges: dict[int, list[int]], terminal: frozenset[int], label: list[int]
) -> tuple[nx.DiGraph, set[int]]:  # type: ignore[type-arg]
    """The labelled subgraph by networkx, and its nodes that are terminal or on its cycles."""
    sub = nx.DiGraph()
    sub.add_nodes_from(u for u in edges if label[u] >= 0)
    sub.add_edges_from((u, v) for u in edges for v in edges[u] if label[u] >= 0 <= label[v])
    cores = {u for u in sub if u in terminal or sub.has_edge(u, u)}
    cores |= {u for c in nx.strongly_connected_components(sub) if len(c) > 1 for u in c}
    return sub, cores


@settings(max_examples=600, deadline=None)
@given(labelled_graphs(), st.data())
def test_a_lasso_exists_exactly_when_a_start_can_get_stuck(case, data) -> None:  # type: ignore[no-untyped-def]
    """spec/checking.md 3.1 against networkx: a start of the labelled subgraph can avoid the
    goal forever iff, inside the subgraph, it reaches a terminal node or a cycle; the lasso
    found is a run of the graph that stays in the subgraph. With an assumption on runs
    (spec/properties.md section 2, ``ends``: where ``able`` holds, one value per strongly
    connected component as on the model's graph), only terminal nodes and cycles in ``ends``
    count, and the stem may leave ``ends``."""
    edges, terminal, label = case
    ends = None
    if data.draw(st.booleans()):
        whole = nx.DiGraph()
        whole.add_nodes_from(edges)
        whole.add_edges_from((u, v) for u in edges for v in edges[u])
        ends = bytearray(len(edges))
        for component in nx.strongly_connected_components(whole):
            flag = data.draw(st.booleans())
            for u in component:
                ends[u] = flag
    starts = data.draw(st.lists(st.sampled_from(sorted(edges)), max_size=3))
    sub, cores = _subgraph(edges, terminal, label)
    cores = {u for u in cores if ends is None or ends[u]}
    stuck = any(u in sub and (nx.descendants(sub, u) | {u}) & cores for u in starts)
    lasso = find_lasso(graph(edges, terminal), array("b", label), starts, ends)
    assert (lasso is not None) == stuck
    if lasso is None:
        return
    u, visited = 0, [0]
    for k in lasso.stem + lasso.cycle:
        u = edges[u][k]
        visited.append(u)
    loop = lasso.loop
    assert any(
        w in starts and all(label[x] >= 0 for x in visited[i:]) for i, w in enumerate(visited)
    )
    if loop is None:
        assert visited[-1] in terminal
    else:
        assert visited[-1] == visited[loop]
    assert ends is None or all(ends[x] for x in visited[loop if loop is not None else -1 :])


def test_a_cycle_outside_the_assumption_still_leads_to_one_inside() -> None:
    """spec/properties.md section 2, point 3: the stem may run through a cycle where able
    fails (1 <-> 2) on its way to one where it holds (the self-loop 3), from either of its
    states."""
    g = graph({0: [1], 1: [2, 3], 2: [1], 3: [3]})
    label, ends = array("b", [0] * 4), bytearray([0, 0, 0, 1])
    for start in (1, 2):
        lasso = find_lasso(g, label, [start], ends)
        assert lasso is not None
        assert lasso.cycle == [0]
