"""Lassos on the explored graph: the counterexamples of leads-to properties (spec/checking.md 3).

A leads-to property ``P ~> Q`` fails when some reachable state satisfies ``P`` and, from it, a
run can avoid ``Q`` forever: it reaches a terminal state outside ``Q``, or a cycle outside
``Q``. ``eventually Q`` is ``initial ~> Q``. Every cycle of the graph is fair (spec/checking.md
section 3.2), so no fairness filter is needed: any cycle is a legitimate infinite run.

The search works on a *labelled subgraph*: node ``u`` is in it when ``label[u] >= 0``, and an
edge ``u -> v`` when ``label[u] == label[v] >= 0``. For ``P ~> Q`` the label is 0 outside
``Q`` and -1 inside; for a recurrence it is the class of the state (a robot's behaviour).
Strongly connected components come from an iterative Tarjan over the graph's arrays (no
recursion, no copy of the graph).

A liveness property with an assumption on runs (``able``, spec/properties.md section 2)
counts a run only when the assumption holds on its cycle, or at its terminal state: the
search then ends only in nodes where it holds (``ends``), and the stem goes anywhere in the
labelled subgraph. That is exact because the assumption reads fields that never grow, so it
is one and the same on every state of a cycle.
"""

from __future__ import annotations

from array import array
from collections import deque
from collections.abc import Callable, Iterable

from model_check.bfs.explore import Graph
from model_check.engine import Lasso


def _edges(graph: Graph, label: array, u: int) -> Iterable[tuple[int, int]]:  # type: ignore[type-arg]
    """(choice index, successor) of ``u`` inside the labelled subgraph."""
    if u >= graph.expanded:
        return ()
    lab = label[u]
    return [(k, v) for k, v in enumerate(graph.successors(u)) if label[v] == lab]


def cyclic_nodes(graph: Graph, label: array) -> bytearray:  # type: ignore[type-arg]
    """1 for every node of the labelled subgraph that lies on a cycle of it."""
    return components(graph, label)[0]


def components(graph: Graph, label: array) -> tuple[bytearray, array, array]:  # type: ignore[type-arg]
    """The strongly connected components of the labelled subgraph: ``cyclic_nodes``; the
    subgraph's nodes in the order their components were completed, every component after
    all the components it reaches (a reverse topological order); and where each component
    ends in that order."""
    n = graph.states
    on_cycle = bytearray(n)
    order = array("i")
    ends_at = array("i")
    index = array("q", [-1]) * n
    low = array("q", [0]) * n
    on_stack = bytearray(n)
    stack: list[int] = []
    counter = 0
    for root in range(min(n, graph.expanded)):
        if label[root] < 0 or index[root] >= 0:
            continue
        # Each frame: (node, iterator over its subgraph successors).
        work = [(root, iter(_edges(graph, label, root)))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = 1
        while work:
            u, it = work[-1]
            for _, v in it:
                if index[v] < 0:  # tree arc: descend
                    index[v] = low[v] = counter
                    counter += 1
                    stack.append(v)
                    on_stack[v] = 1
                    work.append((v, iter(_edges(graph, label, v))))
                    break
                if on_stack[v]:  # back or cross arc inside the current component
                    low[u] = min(low[u], index[v])
            else:  # every successor seen: postvisit
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[u])
                if low[u] == index[u]:  # u roots a component
                    members = []
                    while True:
                        w = stack.pop()
                        on_stack[w] = 0
                        members.append(w)
                        if w == u:
                            break
                    order.extend(members)
                    ends_at.append(len(order))
                    if len(members) > 1 or any(v == u for _, v in _edges(graph, label, u)):
                        for w in members:
                            on_cycle[w] = 1
    return on_cycle, order, ends_at


def find_lasso(
    graph: Graph,
    label: array,  # type: ignore[type-arg]
    starts: Iterable[int],
    ends: bytearray | None = None,
) -> Lasso | None:
    """The shortest-stem run from a start that stays in the labelled subgraph forever, and
    whose cycle (or terminal state) is in ``ends`` (None: anywhere)."""
    n = graph.states
    on_cycle, order, ends_at = components(graph, label)
    core = bytearray(n)
    for u in range(n):
        if label[u] >= 0 and (on_cycle[u] or graph.terminal[u]) and (ends is None or ends[u]):
            core[u] = 1
    # A core node on a cycle of the subgraph has its whole cycle in ``ends``: the cycle's
    # states share the fields the assumption reads. The nodes that can get stuck: those of a
    # component with a core node, or with an edge of the subgraph to such a node. Components
    # come after every component they reach, so one pass over them decides.
    bad = bytearray(core)
    begin = 0
    for end in ends_at:
        members = order[begin:end]
        begin = end
        if any(bad[u] or any(bad[v] for _, v in _edges(graph, label, u)) for u in members):
            for u in members:
                bad[u] = 1
    candidates = [u for u in starts if label[u] >= 0 and bad[u]]
    if not candidates:
        return None
    start = min(candidates, key=lambda u: (graph.depth(u), u))
    tail, end = _shortest(graph, label, start, lambda v: bool(core[v]))
    stem = graph.path(start) + tail
    if not on_cycle[end]:
        return Lasso(stem, [])
    cycle, _ = _shortest(graph, label, end, lambda v: v == end, leave_first=True)
    return Lasso(stem, cycle)


def _shortest(
    graph: Graph,
    label: array,  # type: ignore[type-arg]
    start: int,
    goal: Callable[[int], bool],
    leave_first: bool = False,
) -> tuple[list[int], int]:
    """BFS inside the labelled subgraph: choice indices from ``start`` to a ``goal`` node
    (with ``leave_first``, at least one step: the shortest cycle back when goal is start)."""
    if not leave_first and goal(start):
        return [], start
    came: dict[int, tuple[int, int]] = {}
    queue = deque([start])
    seen = {start}
    while queue:
        u = queue.popleft()
        for k, v in _edges(graph, label, u):
            if goal(v):
                path = [k]
                while u != start:
                    u, k = came[u]
                    path.append(k)
                return path[::-1], v
            if v not in seen:
                seen.add(v)
                came[v] = (u, k)
                queue.append(v)
    raise AssertionError("the goal is reachable by construction")
