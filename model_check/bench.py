"""``help-alliance bench``: how fast and how far the explorer gets, against its targets.

Each configuration ("rung") is explored once with a time limit and reported as one row:
distinct states, transitions, rates, peak resident memory and that peak above what the
process held before the rung, per stored state (graph, visited set and queue together). The
rungs are the standard scenarios, then a ladder of scenarios built in code from small to
large, so the table shows where the explorer stops keeping up. The run ends with a
comparison of the project's Tarjan (``liveness.cyclic_nodes``) with networkx on the largest
exhaustive graph of at most a million states, and one verdict line per target (TARGET_*,
SPIN_*: bytes per stored state; a ten-million-state rung finished).

Each rung runs in a process of its own, forked from this one, so the memory a rung adds is
its own. The explorer samples its resident size every 1024 steps, so the peak is the
queue's longest within a few milliseconds.
"""

from __future__ import annotations

import argparse
import gc
import json
import multiprocessing
import os
import platform
import signal
import statistics
import sys
import threading
import time
from array import array
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from multiprocessing.connection import Connection
from pathlib import Path
from types import FrameType
from typing import Any, TextIO, TypeVar

import networkx as nx

import reference.model
from model_check.bfs.explore import Graph, explore
from model_check.bfs.liveness import cyclic_nodes
from model_check.commands import UsageError
from model_check.engine import Bounds, rss_mib
from model_check.spin.bench import measure as spin_measure
from model_check.spin.run import tools as spin_tools
from model_check.standard import SCENARIOS
from reference.scenario import Box, Channel, Robot, Scenario, validate
from reference.scenario_yaml import load_scenario

T = TypeVar("T")


TARGET_BYTES = 200  # bytes of resident memory per stored state
TARGET_STATES = 10_000_000  # states of one exhaustive rung
LARGE = 100_000  # states from which a rung counts as larger: start-up no longer dominates it
PER_STATE_FROM = 10_000
"""States from which a Python rung's B/state is given: below, the growth of the process is
its start-up allocations (tens of kilobytes a state on the smallest rungs), not its states."""

LADDER_ROBOTS = range(2, 5)
LADDER_BOXES = range(1, 5)
LADDER_DELAYS = range(3)  # delay [0, d]
LADDER_LOSSES = range(2)

SKIPPED = "skipped: smaller rung hit the limit"
EXHAUSTIVE = "exhaustive"
SCC_REPEATS = 3
# networkx keeps dicts per node and edge (about a kilobyte per state here): the SCC
# comparison runs on the largest exhaustive rung up to this size.
SCC_MAX_STATES = 1_000_000
# The explorer looks at the clock between expansions, and one expansion of a large rung can
# take minutes (its choices multiply with the copies in flight); an alarm this much later ends it.
ALARM_GRACE = 1.0
INTERRUPTED = 130  # a rung's process exits with this after Ctrl-C


@dataclass(frozen=True)
class Rung:
    """One configuration to explore; ``family`` is (robots, boxes) for a ladder rung."""

    kind: str  # "standard" or "ladder"
    scenario: Scenario
    family: tuple[int, int] | None = None


@dataclass(frozen=True)
class Row:
    """One line of the table; the measured fields are None for a skipped rung."""

    name: str
    kind: str
    robots: int
    boxes: int
    delay_max: int
    loss_budget: int
    status: str
    states: int | None = None
    transitions: int | None = None
    seconds: float | None = None  # wall clock of the explore call
    states_per_second: float | None = None
    transitions_per_second: float | None = None
    peak_rss_mib: float | None = None
    bytes_per_state: float | None = None  # None also when the peak was no higher than before
    engine: str = "python"  # or "spin": its bytes per state are pan's state store alone


def run_bench(args: argparse.Namespace) -> int:
    """Run the rungs, print as they finish, then the SCC comparison and the targets.

    Exit code 0, or 130 after Ctrl-C (with the rows finished so far); a ``--rung`` of no
    rung is a ``UsageError``. With ``--json`` the
    human-readable report goes to stderr so that stdout is exactly one JSON document.
    """
    out = sys.stderr if args.json else sys.stdout
    rungs = []
    if args.only in (None, "standard"):
        rungs += standard_rungs()
    if args.only in (None, "ladder"):
        rungs += ladder_rungs()
    if args.rung:
        names = {r.scenario.name for r in rungs}
        unknown = [name for name in args.rung if name not in names]
        if unknown:
            scope = f" (--only {args.only} leaves out the others)" if args.only else ""
            raise UsageError(
                f"--rung {unknown[0]}: expected a standard scenario's name"
                f" or ladder-rN-bM-dD-lL with N in {_span(LADDER_ROBOTS)}, M in"
                f" {_span(LADDER_BOXES)}, D in {_span(LADDER_DELAYS)}, L in"
                f" {_span(LADDER_LOSSES)}{scope}"
            )
        rungs = [r for r in rungs if r.scenario.name in args.rung]
    if args.max_rungs is not None:
        rungs = rungs[: args.max_rungs]
    rows: list[Row] = []
    print(
        f"help-alliance bench: {os.cpu_count()} CPUs, Python {platform.python_version()}"
        f" ({platform.python_implementation()}), {platform.system()} {platform.machine()};"
        f" {args.rung_seconds:g} s per rung; the model {model_build()}",
        file=out,
    )
    ladder = any(r.kind == "ladder" for r in rungs)
    print(
        f"targets: <= {TARGET_BYTES} bytes per stored state on the larger rungs (>= {LARGE}"
        f" states){f', a {TARGET_STATES}-state rung finished' if ladder else ''}"
        "; columns: see --help",
        file=out,
    )
    width = max([len("rung"), *(len(r.scenario.name) for r in rungs)])
    print(_header(width, args.engine != "python"), file=out, flush=True)
    try:
        # A ladder rung with at least the delay and the loss budget of a rung of its family
        # that hit the limit has at least as many states (every run of that one is a run of
        # this one), so it would hit the limit too: it is skipped.
        hit: dict[tuple[str, tuple[int, int]], list[tuple[int, int]]] = {}  # family -> (d, l)
        # The largest exhaustive rung so far that networkx can hold in memory.
        largest: tuple[int, Rung] | None = None
        engines = ("python", "spin") if args.engine == "both" else (args.engine,)
        if "spin" in engines:
            spin_tools()  # missing: one line and exit 2, before any rung
        for rung in rungs:
            ch = rung.scenario.channel
            pair = []
            for engine in engines:
                family = (engine, rung.family) if rung.family is not None else None
                done = hit.setdefault(family, []) if family is not None else []
                if any(ch.delay_max >= d and ch.loss_budget >= k for d, k in done):
                    row = replace(_row(rung, SKIPPED), engine=engine)
                else:
                    row = _measure_engine(engine, rung, args.rung_seconds)
                    if row.status != EXHAUSTIVE:
                        done.append((ch.delay_max, ch.loss_budget))
                    elif (
                        engine == "python"
                        and (row.states or 0) <= SCC_MAX_STATES
                        and (largest is None or (row.states or 0) > largest[0])
                    ):
                        largest = (row.states or 0, rung)
                rows.append(row)
                pair.append(row)
                print(
                    _format(row, width, len(engines) > 1 or engines != ("python",)),
                    file=out,
                    flush=True,
                )
            if len(pair) == 2:
                print(_ratio(*pair), file=out, flush=True)
        print(file=out)
        if largest is None:
            print(
                f"SCC timing: no rung of at most {SCC_MAX_STATES} states was explored exhaustively",
                file=out,
            )
        else:
            for line in _compare_scc(largest[1].scenario):
                print(line, file=out)
        print(file=out)
    except KeyboardInterrupt:
        print(f"\ninterrupted: {len(rows)} of {len(rungs)} rungs done", file=out)
        _finish(rows, args.json, out)
        return 130
    _finish(rows, args.json, out)
    return 0


def _span(values: range) -> str:
    return f"{values.start}..{values.stop - 1}"


def model_build() -> str:
    """Which model runs: the mypyc extension or the source (spec/model.md section 7)."""
    path = Path(reference.model.__file__ or "")
    return "compiled (mypyc)" if path.suffix != ".py" else "as Python source"


def standard_rungs() -> list[Rung]:
    """The standard scenarios of spec/scenarios, in file name order."""
    return [Rung("standard", load_scenario(p)) for p in sorted(SCENARIOS.glob("*.yaml"))]


def ladder_scenario(robots: int, boxes: int, delay: int, loss: int) -> Scenario:
    """A generated scenario: ``robots`` robots of strength 2 (in a team of three or more the
    last has 3, so teams are not all alike while the others still need help with a heavy box),
    ``boxes`` boxes at distance 2 alternating heavy (3) and light (2), heavy first so that even
    one box needs help; a channel with delay [0, ``delay``] and ``loss`` losses.

    Valid (``validate`` checks it): the default tau (8) is at least
    max(broadcast_period, request_period) + delay + 1 for delay <= 5, and two robots of
    strength 2 move a heavy box.
    """
    team = tuple(Robot(f"r{i}", 3 if robots >= 3 and i == robots - 1 else 2) for i in range(robots))
    load = tuple(Box(f"b{j}", 3 if j % 2 == 0 else 2, 2) for j in range(boxes))
    name = f"ladder-r{robots}-b{boxes}-d{delay}-l{loss}"
    return validate(Scenario(name, team, load, Channel(0, delay, loss)))


def ladder_rungs() -> list[Rung]:
    """Every ladder rung, from small to large: robots, then boxes, then delay, then loss."""
    return [
        Rung("ladder", ladder_scenario(n, m, d, k), (n, m))
        for n in LADDER_ROBOTS
        for m in LADDER_BOXES
        for d in LADDER_DELAYS
        for k in LADDER_LOSSES
    ]


# --- measuring ----------------------------------------------------------------------------


_Handler = Callable[[int, FrameType | None], Any] | int | signal.Handlers | None


class _Alarm:
    """Within ``with``, SIGALRM after ``seconds`` raises KeyboardInterrupt, which the explorer
    takes as the end of its run (``stopped = "interrupted"``); ``rang`` tells it from Ctrl-C.

    Only the main thread can set a signal handler; elsewhere (or without SIGALRM) the
    explorer's own time bound is all there is.
    """

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self.rang = False
        self._armed = False
        self._previous: _Handler = None

    def __enter__(self) -> _Alarm:
        if hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGALRM, self._ring)
            self._armed = True
            signal.setitimer(signal.ITIMER_REAL, self.seconds)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._armed:
            self._armed = False  # first: a signal that arrives from here on does nothing
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self._previous)

    def _ring(self, signum: int, frame: FrameType | None) -> None:
        if self._armed:
            self.rang = True
            raise KeyboardInterrupt


def _measure_engine(engine: str, rung: Rung, seconds: float) -> Row:
    """A rung's row by one engine: the Python explorer in a process of its own, or SPIN
    (model_check/spin/bench.py), whose pan is a process of its own anyway."""
    if engine == "python":
        return _measure_apart(rung, seconds)
    status, states, transitions, elapsed, peak, per_state = spin_measure(rung.scenario, seconds)
    return replace(
        _row(rung, status),
        states=states,
        transitions=transitions,
        seconds=elapsed,
        states_per_second=states / elapsed,
        transitions_per_second=transitions / elapsed,
        peak_rss_mib=peak,
        bytes_per_state=per_state or None,
        engine="spin",
    )


def _ratio(python: Row, spin: Row) -> str:
    """How many times sooner SPIN was (at least that, when Python hit the limit first); when
    neither finished, how many times the transitions per second."""
    if not (python.seconds and spin.seconds):
        return "  python / spin time: -"
    if spin.status != EXHAUSTIVE:
        rate = (spin.transitions_per_second or 0.0) / (python.transitions_per_second or 1.0)
        return f"  neither finished: spin ran {rate:.1f}x the transitions per second"
    ratio = python.seconds / spin.seconds
    bound = "" if python.status == EXHAUSTIVE else " at least (python did not finish)"
    return f"  python / spin time: {ratio:.1f}x{bound}"


def _measure_apart(rung: Rung, seconds: float) -> Row:
    """``_measure`` in a process of its own (forked, where the platform can), so the memory
    a rung is charged is its own: within one process an allocator hands a rung the memory an
    earlier, larger rung freed, and the growth of the resident size shows too little."""
    if "fork" not in multiprocessing.get_all_start_methods():
        return _measure(rung, seconds)
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_measure_into, args=(rung, seconds, send), daemon=True)
    child.start()
    send.close()
    try:
        row: Row = receive.recv()
    except EOFError:
        child.join()
        if child.exitcode == INTERRUPTED:
            raise KeyboardInterrupt from None
        return _row(rung, f"failed: its process ended with exit code {child.exitcode}")
    finally:
        child.join(timeout=5)
        if child.is_alive():
            child.terminate()
    return row


def _measure_into(rung: Rung, seconds: float, send: Connection) -> None:
    try:
        row = _measure(rung, seconds)
    except KeyboardInterrupt:
        os._exit(INTERRUPTED)  # a Ctrl-C: the parent, which had it too, stops the bench
    send.send(row)
    send.close()


def _measure(rung: Rung, seconds: float) -> Row:
    """Explore one rung; a Ctrl-C during it propagates (its partial row is not a result)."""
    gc.collect()
    before = rss_mib()
    # The alarm can also ring just after the explorer's loop has ended on its own (freeing a
    # large BFS queue takes a while); the exception then escapes the explorer, and with it its
    # return value: ``keep`` holds on to the graph (one cheap call per expanded state).
    kept: list[Graph] = []

    def keep(graph: Graph, *_: object) -> None:
        if not kept:
            kept.append(graph)

    alarm = _Alarm(seconds + ALARM_GRACE)
    started = time.monotonic()
    try:
        with alarm:
            graph = explore(rung.scenario, Bounds(max_seconds=seconds), visit=keep)
    except KeyboardInterrupt:
        if not (alarm.rang and kept):
            raise
        graph = kept[0]
    elapsed = time.monotonic() - started
    if graph.stopped == "interrupted":
        if not alarm.rang:
            raise KeyboardInterrupt  # a Ctrl-C, which the explorer caught
        status = "max-seconds"
    else:
        status = graph.stopped or EXHAUSTIVE
    peak = max(graph.peak_rss_mib, rss_mib())
    grown = (peak - before) * 2**20
    # graph.transitions, not len(succ): a rung cut inside an expansion keeps that expansion's
    # successors among its states but not among its edges; on four-robots-two-heavy-lossy one
    # state has more successors than a 10 s rung can step, and len(succ) said 3.
    transitions = graph.transitions
    return replace(
        _row(rung, status),
        states=graph.states,
        transitions=transitions,
        seconds=elapsed,
        states_per_second=graph.states / elapsed,
        transitions_per_second=transitions / elapsed,
        peak_rss_mib=peak,
        bytes_per_state=grown / graph.states
        if grown > 0 and graph.states >= PER_STATE_FROM
        else None,
    )


def _row(rung: Rung, status: str) -> Row:
    """The row of ``rung`` without measurements (what a skipped rung shows)."""
    sc = rung.scenario
    return Row(sc.name, rung.kind, sc.n, sc.m, sc.channel.delay_max, sc.channel.loss_budget, status)


def _compare_scc(scenario: Scenario) -> list[str]:
    """Time ``cyclic_nodes`` against networkx on ``scenario``'s (exhaustive) graph.

    The graph is explored again rather than kept from its rung, so that no rung's memory
    figures include another rung's graph. Each timing is the median of a few runs.
    """
    graph = explore(scenario)
    if graph.stopped == "interrupted":
        raise KeyboardInterrupt
    label = array("b", bytes(graph.states))  # all zeros: the whole graph
    ours, on_cycle = _median_time(lambda: cyclic_nodes(graph, label))
    build, digraph = _median_time(lambda: _digraph(graph))
    scc, components = _median_time(lambda: list(nx.strongly_connected_components(digraph)))
    theirs = bytearray(graph.states)
    for component in components:
        if len(component) > 1 or any(digraph.has_edge(u, u) for u in component):
            for u in component:
                theirs[u] = 1
    agree = "yes" if theirs == on_cycle else "NO"
    return [
        f"SCC timing on {scenario.name} ({graph.states} states, {graph.transitions} transitions;"
        f" medians of {SCC_REPEATS}):",
        f"  liveness.cyclic_nodes (iterative Tarjan on the arrays)  {ours:9.4f} s",
        f"  networkx: build DiGraph {build:.4f} s + strongly_connected_components {scc:.4f} s"
        f" = {build + scc:.4f} s",
        f"  ratio cyclic_nodes / networkx: {ours / max(scc, 1e-9):.2f}x the SCC alone,"
        f" {ours / max(build + scc, 1e-9):.2f}x build + SCC; same cyclic nodes: {agree}",
    ]


def _digraph(graph: Graph) -> nx.DiGraph:
    digraph = nx.DiGraph()
    digraph.add_nodes_from(range(graph.states))
    digraph.add_edges_from((u, v) for u in range(graph.expanded) for v in graph.successors(u))
    return digraph


def _median_time(run: Callable[[], T]) -> tuple[float, T]:
    times = []
    for _ in range(SCC_REPEATS):
        started = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - started)
    return statistics.median(times), result


# --- output -------------------------------------------------------------------------------

_COLUMNS = (  # title, width
    ("robots", 6),
    ("boxes", 5),
    ("delay", 5),
    ("loss", 4),
    ("states", 10),
    ("transitions", 11),
    ("seconds", 8),
    ("states/s", 8),
    ("trans/s", 8),
    ("peak MiB", 8),
    ("B/state", 8),
)


def _header(width: int, engines: bool = False) -> str:
    """The table's head; with ``engines``, a column saying which engine a row measured."""
    cells = " ".join(f"{title:>{w}}" for title, w in _COLUMNS)
    return f"{'rung':<{width}} {'engine ' if engines else ''}{cells}  status"


def _format(row: Row, width: int, engines: bool = False) -> str:
    values = (
        row.robots,
        row.boxes,
        row.delay_max,
        row.loss_budget,
        row.states,
        row.transitions,
        None if row.seconds is None else f"{row.seconds:.2f}",
        _whole(row.states_per_second),
        _whole(row.transitions_per_second),
        None if row.peak_rss_mib is None else f"{row.peak_rss_mib:.1f}",
        _whole(row.bytes_per_state),
    )
    cells = " ".join(
        f"{'-' if v is None else v:>{w}}" for v, (_, w) in zip(values, _COLUMNS, strict=True)
    )
    return f"{row.name:<{width}} {f'{row.engine:<6} ' if engines else ''}{cells}  {row.status}"


def _whole(x: float | None) -> int | None:
    return None if x is None else round(x)


def _finish(rows: list[Row], as_json: bool, out: TextIO) -> None:
    python = [r for r in rows if r.engine == "python"]
    spin = [r for r in rows if r.engine == "spin"]
    for line in [
        *(_targets(python) if python else []),
        *(_spin_targets(python, spin) if spin else []),
    ]:
        print(line, file=out)
    if as_json:
        json.dump([asdict(r) for r in rows], sys.stdout, indent=2)
        print()


def _targets(rows: list[Row]) -> list[str]:
    """One line per target: reached or not, with the measured numbers. The ten-million-state
    target is judged only over ladder rungs, the only ones that large."""
    large = [r for r in rows if (r.states or 0) >= LARGE]
    lines = []
    if large:
        # Measured, not a target: issue 13 withdrew the 50,000 states/s target (SPIN brings speed).
        rates = [r.states_per_second or 0.0 for r in large]
        best = max(large, key=lambda r: r.states_per_second or 0.0)
        lines.append(
            f"speed on the larger rungs: median {statistics.median(rates):.0f} states/s over"
            f" {len(large)} rungs, best {max(rates):.0f} on {best.name} (no target)"
        )
    sizes = [(r.bytes_per_state, r.name) for r in large if r.bytes_per_state is not None]
    if sizes:
        median = statistics.median(b for b, _ in sizes)
        least, name = min(sizes)
        lines.append(
            f"target <= {TARGET_BYTES} bytes per stored state: {_reached(median <= TARGET_BYTES)}"
            f" (median {median:.0f} over {len(sizes)} larger rungs, least {least:.0f} on {name})"
        )
    else:
        lines.append(
            f"target <= {TARGET_BYTES} bytes per stored state: not reached"
            f" (no rung got to {LARGE} states)"
        )
    if not any(r.kind == "ladder" for r in rows):
        return lines  # no rung of the standard set comes near ten million states
    finished = [r for r in rows if r.status == EXHAUSTIVE]
    explored = [r for r in rows if r.states is not None]
    text = f"target a {TARGET_STATES}-state rung finished: "
    if finished:
        top = max(finished, key=lambda r: r.states or 0)
        text += _reached((top.states or 0) >= TARGET_STATES)
        text += f" (largest exhaustive rung {top.name}, {top.states} states"
    else:
        text += "not reached (no exhaustive rung"
    if explored:
        most = max(explored, key=lambda r: r.states or 0)
        text += f"; most states in one rung {most.states}, {most.name}, {most.status}"
    lines.append(text + ")")
    return lines


SPIN_SOONER = 10  # times sooner than the Python engine on the larger rungs
SPIN_BYTES = 64  # bytes per stored state, exhaustive storage
SPIN_SECONDS = 300  # for the ten-million-state rung


def _spin_targets(python: list[Row], spin: list[Row]) -> list[str]:
    """SPIN's targets: on the rungs Python does not finish, a verdict ten times
    sooner; at most 64 bytes per state; the ten-million-state rung in five minutes."""
    by_name = {r.name: r for r in python}
    larger = [
        (by_name[r.name], r)
        for r in spin
        if r.name in by_name and by_name[r.name].status not in (EXHAUSTIVE, SKIPPED) and r.seconds
    ]
    lines = []
    if larger:
        ratios = [(p.seconds or 0.0) / (s.seconds or 1.0) for p, s in larger]
        done = [s for _, s in larger if s.status == EXHAUSTIVE]
        lines.append(
            f"target spin >= {SPIN_SOONER}x sooner on the rungs python does not finish:"
            f" {_reached(len(done) == len(larger) and min(ratios) >= SPIN_SOONER)}"
            f" ({len(done)} of {len(larger)} finished by spin; at least"
            f" {statistics.median(ratios):.1f}x sooner in the median, {min(ratios):.1f}x least)"
        )
    else:
        lines.append(f"target spin >= {SPIN_SOONER}x sooner: no rung python left unfinished")
    sizes = [r.bytes_per_state for r in spin if r.bytes_per_state and (r.states or 0) >= LARGE]
    if sizes:
        median = statistics.median(sizes)
        lines.append(
            f"target spin <= {SPIN_BYTES} bytes per stored state: {_reached(median <= SPIN_BYTES)}"
            f" (median {median:.0f} over {len(sizes)} rungs of >= {LARGE} states, least"
            f" {min(sizes):.0f})"
        )
    big = [r for r in spin if r.status == EXHAUSTIVE and (r.states or 0) >= TARGET_STATES]
    if big:
        fastest = min(big, key=lambda r: r.seconds or 0.0)
        lines.append(
            f"target spin: a {TARGET_STATES}-state rung in {SPIN_SECONDS} s:"
            f" {_reached((fastest.seconds or 0.0) <= SPIN_SECONDS)} ({fastest.name},"
            f" {fastest.states} states in {fastest.seconds:.0f} s)"
        )
    else:
        lines.append(f"target spin: a {TARGET_STATES}-state rung in {SPIN_SECONDS} s: no such rung")
    return lines


def _reached(ok: bool) -> str:
    return "reached" if ok else "not reached"
