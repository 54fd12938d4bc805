"""Checking properties on the explored graph: one exploration, every property judged.

Invariants, step properties and deadlock freedom are judged while the explorer expands each
state, so their counterexamples are shortest (BFS). Liveness (eventually, leads-to and
recurrence) is judged on the whole graph afterwards, as lassos (``model_check.bfs.liveness``).
A witness property holds as soon as one step is found, and has ``no witness`` when the whole
graph has none (spec/decisions.md D33). Every other verdict is ``holds`` only when the
exploration was exhaustive, and vacuous when the property's trigger was met in no state and
on no step (each trigger is looked for while the explorer expands, until it is met); a bound
that was hit makes it ``unknown``, with the bound and how far the search got
(spec/checking.md section 2).
"""

from __future__ import annotations

import itertools
from array import array
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from model_check.bfs.explore import Graph, Successor, explore
from model_check.bfs.liveness import cyclic_nodes, find_lasso
from model_check.bfs.times import MISSION, Recorder, guarantees
from model_check.engine import (
    Bounds,
    Findings,
    Lasso,
    Progress,
    Reach,
    Snapshot,
    Stats,
    Verdict,
    limit,
    unknown,
)
from model_check.engine import Status as S
from model_check.properties import Kind, Pred, Property
from reference.model import State, initial, is_terminal
from reference.scenario import Scenario

HOLDS, VIOLATED, UNKNOWN, NOT_APPLICABLE = S.HOLDS, S.VIOLATED, S.UNKNOWN, S.NOT_APPLICABLE
NO_WITNESS = S.NO_WITNESS


class PythonEngine:
    """The reference engine: the breadth-first explorer over ``reference.model`` itself."""

    name = "python"

    def run(
        self,
        scenario: Scenario,
        properties: Sequence[Property],
        bounds: Bounds,
        progress: Progress | None = None,
    ) -> Findings:
        def watch(graph: Graph, queue: int) -> None:
            assert progress is not None
            starts = [*graph.level_start, graph.states]
            levels = tuple(b - a for a, b in itertools.pairwise(starts))
            progress(Snapshot(stats(graph), queue, graph.expanded, levels))

        names = {p.name for p in properties}
        recorder = Recorder(scenario) if MISSION in names else None
        graph, verdicts = check(
            scenario,
            properties,
            bounds,
            watch if progress else None,
            on_state=None if recorder is None else recorder.add,
        )
        times = guarantees(graph, recorder, verdicts)
        return Findings(self.name, tuple(verdicts), stats(graph), graph.stopped, times)


def stats(graph: Graph) -> Stats:
    return Stats(
        graph.states,
        graph.transitions,
        graph.max_depth,
        graph.seconds,
        graph.peak_rss_mib,
        graph.collision_odds,
    )


SAFETY = (Kind.INVARIANT, Kind.STEP, Kind.DEADLOCK)


@dataclass
class _Liveness:
    """The labelled subgraph of one instance of a liveness property, one label per expanded
    state (BFS id order), and the states a violating run may start from (None: any)."""

    prop: Property
    instance: int
    label: array  # type: ignore[type-arg]
    starts: list[int] | None


def check(
    scenario: Scenario,
    props: Sequence[Property],
    bounds: Bounds = Bounds(),
    progress: Callable[[Graph, int], None] | None = None,
    on_state: Callable[[State], None] | None = None,
) -> tuple[Graph, list[Verdict]]:
    """Explore ``scenario`` once and judge every property in ``props``; ``on_state`` sees
    every expanded state, in id order."""
    active = [p for p in props if p.applies(scenario)]
    found: dict[str, Verdict] = {}
    safety = [p for p in active if p.kind in SAFETY]
    witnesses = [p for p in active if p.kind == Kind.WITNESS]
    seen: dict[str, list[int]] = {}  # a witness found: the choice indices that reach it
    s0 = initial(scenario)
    lives: list[_Liveness] = []
    # Per assumption on runs: 1 for each expanded state where it holds (BFS id order).
    assumed: dict[Pred, bytearray] = {}
    for p in active:
        if p.assumed is not None:
            assumed[p.assumed] = bytearray()
        if p.goal is not None:
            for x in range(len(p.goal(scenario, s0))):
                lives.append(_Liveness(p, x, array("b"), [0] if p.trigger is None else []))
        if p.persists is not None:
            for x in range(len(p.persists(scenario, s0))):
                lives.append(_Liveness(p, x, array("b"), None))

    def violated(p: Property, path: list[int], detail: str) -> None:
        if p.name not in found:
            found[p.name] = Verdict(p, VIOLATED, detail, Lasso(path, []))

    for p in safety:  # the initial state; every other state is judged when first found
        if p.state is not None and not p.state(scenario, s0):
            violated(p, [], "state 0 breaks it")
    # What each holds is about (its Trigger): looked for in every state found and on every
    # step taken until it happens; a trigger the scenario cannot have never happens.
    pending = [p for p in active if p.vacuity is not None and p.vacuity.scenario(scenario)]
    happened = {p.name for p in pending if p.vacuity and not (p.vacuity.state or p.vacuity.step)}
    pending = [p for p in pending if p.name not in happened]
    for p in pending:
        assert p.vacuity is not None
        if p.vacuity.state is not None and p.vacuity.state(scenario, s0):
            happened.add(p.name)

    def visit(graph: Graph, u: int, state: State, succ: Iterator[Successor]) -> None:
        # One pass over the successors: each safety property is judged on each successor
        # once, and its first violation in choice order is the one kept.
        path: list[int] | None = None
        undecided = [p for p in safety if p.name not in found and p.kind != Kind.DEADLOCK]
        looking = [p for p in witnesses if p.name not in seen]
        unseen = [(p.name, p.vacuity) for p in pending if p.vacuity and p.name not in happened]
        count = 0
        for k, choice, nxt, v, new in succ:
            count += 1
            for name, trig in unseen:
                if name not in happened and (
                    (new and trig.state is not None and trig.state(scenario, nxt))
                    or (trig.step is not None and trig.step(scenario, state, choice, nxt))
                ):
                    happened.add(name)
            for p in looking:
                if (
                    p.name not in seen
                    and p.step is not None
                    and p.step(scenario, state, choice, nxt)
                ):
                    path = path if path is not None else graph.path(u)
                    seen[p.name] = [*path, k]
            for p in undecided:
                if p.name in found:
                    continue
                if p.state is not None:
                    if new and not p.state(scenario, nxt):
                        at = graph.path(v)
                        violated(p, at, f"state {len(at)} breaks it")
                elif p.step is not None and not p.step(scenario, state, choice, nxt):
                    path = path if path is not None else graph.path(u)
                    violated(p, [*path, k], f"step {len(path) + 1} breaks it")
        stuck_here = not count and not is_terminal(state)
        for p in safety:
            if p.kind == Kind.DEADLOCK and p.name not in found and stuck_here:
                path = path if path is not None else graph.path(u)
                violated(p, path, f"state {len(path)} has no successor")
        terminal = is_terminal(state)
        if on_state is not None:
            on_state(state)
        for pred, holds in assumed.items():
            holds.append(pred(scenario, state))
        # Each predicate once per state, not per instance. A leads-to instance's subgraph is
        # the states outside its goal (label 0); a recurrence instance's is the states of one
        # class (its label), terminal states outside: a run that ends keeps nothing forever.
        labels: dict[str, tuple[int, ...]] = {}
        triggers: dict[str, tuple[bool, ...]] = {}
        for live in lives:
            p = live.prop
            if p.name not in labels:
                if p.goal is not None:
                    labels[p.name] = tuple(-1 if g else 0 for g in p.goal(scenario, state))
                else:
                    assert p.persists is not None
                    classes = p.persists(scenario, state)
                    labels[p.name] = tuple(-1 for _ in classes) if terminal else classes
                triggers[p.name] = p.trigger(scenario, state) if p.trigger is not None else ()
            live.label.append(labels[p.name][live.instance])
            if triggers[p.name] and triggers[p.name][live.instance]:
                assert live.starts is not None
                live.starts.append(u)

    def decided() -> bool:
        return (
            not lives
            and all(p.name in found for p in safety)
            and all(p.name in seen for p in witnesses)
        )

    graph = explore(scenario, bounds, visit=visit, progress=progress, stop=decided)
    for holds in assumed.values():
        holds.extend(bytes(graph.states - len(holds)))
    for live in lives:
        _pad(live.label, graph.states)
        if live.prop.name in found:
            continue
        starts = range(graph.states) if live.starts is None else live.starts
        ends = None if live.prop.assumed is None else assumed[live.prop.assumed]
        lasso = find_lasso(graph, live.label, starts, ends)
        if lasso is not None:
            detail = live.prop.lasso_detail(scenario, live.instance, lasso.loop is not None)
            found[live.prop.name] = Verdict(live.prop, VIOLATED, detail, lasso)
    for p in witnesses:
        if p.name in seen:
            detail = f"witness: step {len(seen[p.name])}"
            found[p.name] = Verdict(p, HOLDS, detail)
        elif graph.complete:
            detail = f"no reachable step is a witness ({graph.states} states)"
            found[p.name] = Verdict(p, NO_WITNESS, detail)
    concerned: dict[Pred, bool] = {}

    def unconcerned(p: Property) -> bool:
        """No run ends where ``p``'s assumption holds: ``p`` concerns none of them."""
        if p.assumed is None or p.name in found:
            return False
        if p.assumed not in concerned:
            concerned[p.assumed] = _some_run_ends_in(graph, assumed[p.assumed])
        return not concerned[p.assumed]

    verdicts = []
    for p in props:
        if not p.applies(scenario):
            verdicts.append(Verdict(p, NOT_APPLICABLE, p.not_applicable(scenario)))
        elif graph.complete and unconcerned(p):
            detail = p.no_run_assumed(scenario, graph.states)
            verdicts.append(Verdict(p, NOT_APPLICABLE, detail))
        elif p.name in found:
            verdicts.append(found[p.name])
        elif graph.stopped is None:
            never = p.vacuity.never if p.vacuity and p.name not in happened else None
            verdicts.append(Verdict(p, HOLDS, f"exhaustive, {graph.states} states", vacuous=never))
        else:
            verdicts.append(unknown(p, reach(graph, bounds, graph.stopped)))
    return graph, verdicts


def reach(graph: Graph, bounds: Bounds, stopped: str) -> Reach:
    """How far a cut BFS got: every state shallower than the first one left unexpanded was
    expanded, so every run as long as that state's depth was judged."""
    complete = graph.depth(graph.expanded) if graph.expanded < graph.states else graph.max_depth
    return Reach(stopped, limit(bounds, stopped), graph.states, complete, graph.max_depth)


def _some_run_ends_in(graph: Graph, holds: bytearray) -> bool:
    """Some run ends where the assumption ``holds``: at a terminal state, or on a cycle (the
    states of a cycle agree on it, so a cycle through one such state lies among them)."""
    label = array("b", [0 if h else -1 for h in holds])
    on_cycle = cyclic_nodes(graph, label)
    return any(h and (on_cycle[u] or graph.terminal[u]) for u, h in enumerate(holds))


def _pad(label: array, n: int) -> None:  # type: ignore[type-arg]
    """States never expanded (a bound was hit) are outside every labelled subgraph."""
    label.extend([-1] * (n - len(label)))
