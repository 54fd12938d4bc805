"""The explored state graph as a file for the tools people have: GraphML or DOT
(``check --graph``, spec/checking.md section 7).

The graph is the explorer's own (``model_check.bfs.explore``), explored once more without
stopping when the properties are decided, so that every state and transition is in it; the
properties are the catalogue's predicates, evaluated where the checker evaluates them: an
invariant (and deadlock freedom) on each state, a step property on each transition. A state's
key is its ITF state (``reference.formats.itf``) without the trace's tick, as compact JSON;
a transition's choice is the ITF ``#meta`` choice, as compact JSON.

Only small graphs are written: above :data:`MAX_GRAPH_STATES` states the export is refused
before the file is touched, since a picture of more is no picture, and every state's key is
held in memory.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import networkx as nx

from model_check.bfs.explore import Graph, Successor, explore
from model_check.engine import Bounds
from model_check.properties import Kind, Property
from reference.errors import InputError
from reference.formats.itf import choice_to_itf, state_to_itf
from reference.model import State, initial, is_terminal
from reference.scenario import Scenario

MAX_GRAPH_STATES = 10_000
"""The most states ``--graph`` writes."""

SUFFIXES = (".graphml", ".dot", ".gv")


class GraphError(InputError):
    """An export that cannot be made: a path, a suffix, a graph too big (exit 2)."""


@dataclass
class Exported:
    """The explored graph with what each state and transition is and breaks."""

    keys: list[str] = field(default_factory=list)
    breaks: list[list[str]] = field(default_factory=list)  # per state, property names
    edges: list[tuple[int, int, str, list[str]]] = field(default_factory=list)
    graph: Graph | None = None


def compact(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"))


def state_key(scenario: Scenario, state: State) -> str:
    """A compact, stable string of ``state``: its ITF state without the trace's tick."""
    itf = state_to_itf(scenario, state, 0)
    del itf["tick"]
    return compact(itf)


def writable(path: str) -> None:
    """Refuse, before any exploring, a path whose suffix is not known or that cannot be
    written: the graph is written only after the run."""
    if not path.endswith(SUFFIXES):
        raise GraphError(f"--graph {path}: expected a name ending in {', '.join(SUFFIXES)}")
    folder = Path(os.path.realpath(path)).parent
    if Path(path).is_dir() or not folder.is_dir():
        raise GraphError(f"--graph {path}: expected a file path in an existing folder")
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as e:
        raise GraphError(f"--graph {path}: cannot write there: {e.strerror or e}") from None


def explore_graph(scenario: Scenario, props: Sequence[Property], bounds: Bounds) -> Exported:
    """Explore ``scenario`` (within ``bounds`` and at most :data:`MAX_GRAPH_STATES` states)
    recording every state and transition, with the properties each breaks."""
    active = [p for p in props if p.applies(scenario)]
    invariants = [p for p in active if p.kind == Kind.INVARIANT and p.state is not None]
    steps = [p for p in active if p.kind == Kind.STEP and p.step is not None]
    deadlock = [p.name for p in active if p.kind == Kind.DEADLOCK]
    out = Exported()

    def found(state: State) -> None:
        out.keys.append(state_key(scenario, state))
        out.breaks.append([p.name for p in invariants if p.state and not p.state(scenario, state)])

    def visit(graph: Graph, u: int, state: State, succ: Iterator[Successor]) -> None:
        count = 0
        for _, choice, nxt, v, new in succ:
            count += 1
            if new:
                found(nxt)
            broken = [p.name for p in steps if p.step and not p.step(scenario, state, choice, nxt)]
            out.edges.append((u, v, compact(choice_to_itf(choice)), broken))
        if not count and not is_terminal(state):
            out.breaks[u].extend(deadlock)

    found(initial(scenario))
    cap = MAX_GRAPH_STATES + 1
    limit = cap if bounds.max_states is None else min(bounds.max_states, cap)
    out.graph = explore(scenario, replace(bounds, max_states=limit), visit=visit)
    if out.graph.states > MAX_GRAPH_STATES:
        raise GraphError(
            f"--graph: {scenario.name} has more than {MAX_GRAPH_STATES} states:"
            " expected a smaller scenario (or a lower --max-states or --max-depth)"
        )
    # A cut run leaves the steps of the state being expanded in neither graph nor queue.
    out.edges = out.edges[: len(out.graph.succ)]
    return out


def to_networkx(scenario: Scenario, exported: Exported) -> nx.MultiDiGraph:
    graph = exported.graph
    assert graph is not None
    g = nx.MultiDiGraph(scenario=scenario.name, mutant=scenario.mutant or "")
    g.graph["stopped"] = graph.stopped or ""
    for u in range(graph.states):
        g.add_node(
            str(u),
            key=exported.keys[u],
            depth=graph.depth(u),
            breaks=",".join(exported.breaks[u]),
            terminal=bool(graph.terminal[u]),
        )
    for u, v, choice, broken in exported.edges:
        g.add_edge(str(u), str(v), choice=choice, breaks=",".join(broken))
    return g


def write_graph(path: str, scenario: Scenario, exported: Exported) -> None:
    g = to_networkx(scenario, exported)
    try:
        if path.endswith(".graphml"):
            nx.write_graphml(g, path)
        else:
            Path(path).write_text("".join(dot_lines(g)), encoding="utf-8")
    except OSError as e:
        raise GraphError(f"--graph {path}: cannot write there: {e.strerror or e}") from None


def dot_lines(g: nx.MultiDiGraph) -> Iterator[str]:
    """DOT text of ``g``, one line per attribute list, node and edge: networkx writes DOT
    only through pydot or pygraphviz, which this project does not depend on."""
    yield "digraph states {\n"
    yield f"  graph [{_attributes(g.graph)}];\n"
    for n, data in g.nodes(data=True):
        colour = {"color": "red"} if data["breaks"] else {}
        yield f"  {_quote(n)} [{_attributes({**data, **colour})}];\n"
    for u, v, data in g.edges(data=True):
        colour = {"color": "red"} if data["breaks"] else {}
        yield f"  {_quote(u)} -> {_quote(v)} [{_attributes({**data, **colour})}];\n"
    yield "}\n"


def _attributes(data: dict[str, Any]) -> str:
    return ", ".join(f"{name}={_quote(value)}" for name, value in data.items())


def _quote(value: object) -> str:
    """A DOT double-quoted string: backslashes and quotes escaped, lines joined."""
    text = str(value).lower() if isinstance(value, bool) else str(value)
    text = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{text}"'
