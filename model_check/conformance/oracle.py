"""The conformance oracle: is a logged run one the model allows? (spec/conformance.md)

The oracle is a constrained exploration, the product of the model with the log, as TLA+ trace
validation does it: tick by tick it keeps every model state that agrees with everything
logged so far (the *frontier*), steps each through every environment choice with
``reference.model.step``, and keeps the successors whose observed events
(``reference.observe.observe``) agree with the log's lines of that tick. A log that shows every
choice keeps the frontier at one state or a few (a linear replay); a partial log makes it
search. It knows no rule of the model; its explanations read the factors ``step`` records.

``Oracle(scenario).feed(line)`` takes the log's lines one by one (as JSON objects) and raises
:class:`Divergence` at the first that no run of the model explains; ``finish(end)`` returns
the :class:`ConformVerdict`.
"""

from __future__ import annotations

import dataclasses
import time
from bisect import bisect_left, bisect_right
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Set
from dataclasses import dataclass
from typing import Any

from model_check.conformance.explain import (
    alternatives,
    describe_event,
    divergence_lines,
    reasons,
)
from model_check.conformance.tally import Failure, Tally, judge
from model_check.counterexample import TraceError, confirm, read_trace, trace_rules
from model_check.engine import PROGRESS_SECONDS, Bounds, rss_mib
from reference.errors import HelpAllianceError, Invalid, LogError, quote
from reference.formats.event_log import (
    COMPLETABLE,
    Line,
    Log,
    LogReader,
    Reader,
    complete_kinds,
    gap_ranges,
    whole_number,
)
from reference.model import (
    Choice,
    Copy,
    Memo,
    Message,
    State,
    initial,
    is_terminal,
    iter_choices,
    options,
    step,
)
from reference.observe import Event, observe
from reference.scenario import Scenario

CHECK_EVERY = 256
"""The bounds are looked at every this many environment choices of a state and every this
many lines read (spec/conformance.md section 2, "Bounds")."""


@dataclass(slots=True)
class Node:
    """A frontier state with the way the oracle reached it (its parent and the choice).

    Breadth first, a node's run is kept only as far back as an explanation reads it (the
    acceptance behind an impatience reset, ``Oracle._trim``); ``parent`` is None beyond."""

    state: State
    tick: int
    parent: Node | None = None
    choice: Choice | None = None


@dataclass
class Divergence(HelpAllianceError):
    """The first line of a log that no run of the model explains (spec/conformance.md 3)."""

    line: int
    tick: int
    says: str
    allowed: list[str]
    why: list[str]
    runs: int  # frontier states before the tick: the model states that explain every line before
    where: str = "line"  # "state" for an ITF trace

    def __str__(self) -> str:
        return "\n".join(divergence_lines(self))


@dataclass
class ConformVerdict:
    """What the oracle says of a log: ``conforms``, ``diverges`` or ``unknown`` (a bound)."""

    status: str
    ticks: int
    end_states: int  # distinct model states at the end of the runs found (0 unless conforms)
    widest: int  # the largest frontier along the way (at least, once depth first)
    steps: int  # model steps taken
    seconds: float
    divergence: Divergence | None = None
    bound: str | None = None
    depth_first: int | None = None  # the tick whose frontier passed ``wide``, if one did

    @property
    def exit_code(self) -> int:
        return {"conforms": 0, "diverges": 1}.get(self.status, 2)


@dataclass
class _Candidate:
    node: Node
    choice: Choice | None
    after: State
    events: list[Event]
    failure: Failure | None
    wrong: int  # its disagreements with the tick's lines, the first being ``failure``


@dataclass(frozen=True)
class _Block:
    """Ticks ``first..last`` filed together: one tick with its lines, or a silent stretch (no
    lines, the same complete kinds throughout), so a long empty stretch costs one record.
    ``after_block`` is where a missing event of these ticks is placed (see ``Failure``)."""

    first: int
    last: int
    lines: Tally
    after_block: float
    complete: frozenset[str]


class BoundHit(HelpAllianceError):
    """The oracle hit one of its bounds; the verdict is unknown."""


class Oracle:
    """The product of the model and a log, fed line by line (spec/conformance.md section 2).

    ``complete`` and ``gaps`` are the header's: which kinds the log has completely, and the
    tick ranges it did not observe. ``feed`` takes the events (JSON objects of
    spec/event-log.md) in tick order. While the frontier stays narrow (at most ``wide``
    states) each tick is judged as soon as a later one begins, and ``feed`` raises the
    divergence there; once it grows wider, the oracle keeps the remaining ticks and
    ``finish`` searches them depth first, which finds one explaining run without holding
    every run at once (and proves a divergence by trying them all).
    """

    def __init__(
        self,
        scenario: Scenario,
        complete: Iterable[str] = COMPLETABLE,
        gaps: Iterable[tuple[int, int]] = (),
        bounds: Bounds = Bounds(),
        wide: int = 4096,
        progress: Callable[[Reading], None] | None = None,
    ) -> None:
        self.scenario = scenario
        self.progress = progress
        try:  # the header's values, refused as the header's would be
            self.complete, self.gaps = complete_kinds(tuple(complete)), gap_ranges(tuple(gaps))
        except Invalid as e:
            raise LogError(f"header: {e}") from None
        self._gap_ends = [b for _, b in self.gaps]
        self.bounds = bounds
        self.wide = wide
        self._reader = Reader(scenario)
        # An explanation reads a run back to the acceptance behind an impatience reset, at
        # most reset_period ticks before; what is older is forgotten (``_trim``).
        self._memory = 1 + max(r.params.reset_period for r in scenario.robots)
        self._trimmed = 0
        self._fed = 0
        start = initial(scenario)
        self.frontier: dict[State, Node] = {start: Node(start, 0)}
        self.tick = 0  # the last tick judged eagerly
        self.depth_first: int | None = None  # the tick whose frontier grew wider than ``wide``
        self._blocks: list[_Block] = []  # the ticks filed, in order
        self._firsts: list[int] = []  # their first ticks, to find a tick's block
        self._filed = 0  # the last tick whose lines are all in, judged or not
        self._open, self._open_tick = Tally(), 0  # the lines of the tick still being fed
        self._next_line = 1
        self.widest = 1
        self.steps = 0
        self._started = time.monotonic()
        self._next_report = self._started + PROGRESS_SECONDS

    # --- input -------------------------------------------------------------------------------
    def feed(self, event: dict[str, Any] | Line) -> None:
        """Take one event line; raise :class:`Divergence` when a tick it closes has no run,
        ``LogError`` when the line is not an event of this scenario, ``BoundHit`` on a bound."""
        if isinstance(event, Line):
            line = event
        else:
            self._next_line += 1  # numbered as in a file, after the header (line 1)
            try:
                if not isinstance(event, dict):
                    raise Invalid(f"expected an event object, found {quote(event, json=True)}")
                if event.get("kind") in ("header", "end"):  # Oracle() and finish() take those
                    raise Invalid(f"kind: expected an event, found the {event['kind']} line")
                tick, ev = self._reader.event(event)
            except Invalid as e:
                raise LogError(f"line {self._next_line}: {e}") from None
            line = Line(self._next_line, tick, ev)
        self._fed += 1
        if self._fed % CHECK_EVERY == 0:  # reading takes time and memory too, judged or not
            self._check_clock(f"reading line {line.number} at tick {line.tick}")
        last = self._open_tick if self._open.count else self._filed
        if line.tick < last or line.tick <= self.tick:
            raise LogError(f"line {line.number}: tick {line.tick} goes back from tick {last}")
        if self._open.count and line.tick > last:
            self._close(line.tick - 1, line.number)
        self._open_tick = line.tick
        self._open.add(line.number, line.event)

    def finish(self, end: int, end_line: int | None = None) -> ConformVerdict:
        """Judge every tick up to ``end``; the verdict. A divergence is returned, not raised;
        ``LogError`` when a fed event lies past ``end`` or ``end`` is no end tick."""
        try:
            end = whole_number(end, "end", 0)
        except Invalid as e:
            raise LogError(str(e)) from None
        if self._open.first is not None and self._open_tick > end:
            first = self._open.first[0]
            raise LogError(f"line {first}: tick {self._open_tick} is past the end {end}")
        try:
            self._close(end, end_line if end_line is not None else self._next_line + 1)
            if self.depth_first is not None:
                self._search(end)
        except Divergence as d:
            return self._verdict("diverges", divergence=d)
        except BoundHit as b:
            return self._verdict("unknown", bound=str(b))
        except KeyboardInterrupt:
            return self._verdict("unknown", bound=f"interrupted at tick {self.tick + 1}")
        return self._verdict("conforms")

    def _verdict(
        self, status: str, divergence: Divergence | None = None, bound: str | None = None
    ) -> ConformVerdict:
        return ConformVerdict(
            status,
            self.tick,
            len(self.frontier) if status == "conforms" else 0,
            self.widest,
            self.steps,
            time.monotonic() - self._started,
            divergence,
            bound,
            self.depth_first,
        )

    def _close(self, upto: int, next_line: int) -> None:
        """Every tick up to ``upto`` is fed whole: file its lines, judge them unless deferred."""
        if self._open.first is not None:
            tick = self._open_tick
            self._file(self._filed + 1, tick - 1, Tally(), self._open.first[0] - 0.5)
            self._file(tick, tick, self._open, self._open.last + 0.5)
        self._file(self._filed + 1, upto, Tally(), next_line - 0.5)
        self._open = Tally()
        while self.depth_first is None and self.tick < self._filed:
            block = self._block(self.tick + 1)
            if block.lines.count:
                self._advance()
            else:
                self._cross(block)
        if self.depth_first is None:
            # Breadth first, a tick judged is never looked at again: the oracle holds the lines
            # of the ticks still to judge, not the log.
            done = max(0, bisect_right(self._firsts, self.tick + 1) - 1)
            del self._blocks[:done], self._firsts[:done]

    def _file(self, first: int, last: int, tally: Tally, after_block: float) -> None:
        """File ticks ``first..last`` as blocks, split where a gap begins or ends."""
        if first > last:
            return
        t = first
        while t <= last:
            g = bisect_left(self._gap_ends, t)  # the first gap not over before t
            if g < len(self.gaps) and self.gaps[g][0] <= t:
                upto, complete = min(last, self.gaps[g][1]), frozenset[str]()
            else:
                until = self.gaps[g][0] - 1 if g < len(self.gaps) else last
                upto, complete = min(last, until), self.complete
            self._blocks.append(_Block(t, upto, tally, after_block, complete))
            self._firsts.append(t)
            t = upto + 1
        self._filed = max(self._filed, last)

    def _block(self, t: int) -> _Block:
        return self._blocks[bisect_right(self._firsts, t) - 1]

    def _advance(self) -> bool:
        """Judge the next tick breadth first; False once the frontier is too wide for that."""
        t = self.tick + 1
        frontier = self._step_frontier(t)
        if frontier is None:
            # The tick's frontier is not held whole, but it passed ``wide``: that much is known.
            self.depth_first = t
            self.widest = max(self.widest, self.wide + 1)
            return False
        self.frontier, self.tick = frontier, t
        self.widest = max(self.widest, len(frontier))
        if t >= self._trimmed + self._memory:
            self._trim()
        return True

    def _trim(self) -> None:
        """Cut the runs of the frontier ``_memory`` ticks back, further than any explanation
        reads them, so that breadth first the oracle holds a few ticks of runs, not one node
        for every tick of the log. Every ``_memory`` ticks, so it costs a step per state."""
        keep = self.tick - self._memory
        for node in self.frontier.values():
            while node.parent is not None and node.tick > keep:
                node = node.parent
            node.parent = None
        self._trimmed = self.tick

    def _cross(self, block: _Block) -> None:
        """Breadth first through a silent stretch, skipping its periodic part exactly: every
        tick of it is judged by the same rule (no lines, the same complete kinds), so the
        frontier of a tick, in its order, decides every later one; once a frontier repeats
        that of ``period`` ticks before, the frontiers repeat with that period up to the end
        of the stretch (spec/conformance.md section 2, "Silent stretches")."""
        seen: dict[tuple[State, ...], int] = {tuple(self.frontier): self.tick}
        while self.tick < block.last and self._advance():
            period = self.tick - seen.setdefault(tuple(self.frontier), self.tick)
            if period:
                # The runs of the skipped ticks are not kept: an explanation walking back past
                # the skip names "an acceptance" instead of whose.
                self.tick += (block.last - self.tick) // period * period
                self.frontier = {s: Node(s, self.tick) for s in self.frontier}
                seen.clear()

    # --- the product ---------------------------------------------------------------------------
    def _step_frontier(self, t: int) -> dict[State, Node] | None:
        """Breadth first: the frontier of tick ``t``, or None once it is wider than ``wide``."""
        frontier: dict[State, Node] = {}
        for node in self.frontier.values():
            for cand in self._steps(node, prefilter=True):
                if cand.failure is None and cand.after not in frontier:
                    frontier[cand.after] = Node(cand.after, t, node, cand.choice)
                    if len(frontier) > self.wide:
                        return None
        if not frontier:
            raise self._explain(t, self.frontier)
        return frontier

    def _search(self, end: int) -> None:
        """Depth first from the frontier through the deferred ticks, up to ``end``. Each
        (tick, state) is entered once, so a divergence costs what breadth first would. A run
        that comes back to a state within a silent stretch can go round that loop again, so
        the state is entered at the last tick of the stretch the loop reaches too, and tried
        first (spec/conformance.md section 2, "Silent stretches")."""
        seen: dict[int, dict[State, Node]] = {self.tick: dict(self.frontier)}
        deepest = self.tick
        stack: list[tuple[Node, Iterator[_Candidate]]] = []
        path: dict[State, int] = {}  # the states of the run on the stack, at their first tick

        def enter(node: Node) -> bool:
            """Enter a (tick, state) not entered before; True when it is the end."""
            nonlocal deepest
            at = seen.setdefault(node.tick, {})
            if node.state in at:
                return False
            at[node.state] = node
            self.widest = max(self.widest, len(at))
            deepest = max(deepest, node.tick)
            if node.tick == end:
                self.frontier, self.tick = {node.state: node}, node.tick
                return True
            path.setdefault(node.state, node.tick)
            stack.append((node, self._steps(node, prefilter=True)))
            return False

        for start in reversed(list(self.frontier.values())):
            path[start.state] = start.tick
            stack.append((start, self._steps(start, prefilter=True)))
            while stack:
                node, steps = stack[-1]
                cand = next(steps, None)
                if cand is None:
                    stack.pop()
                    if path.get(node.state) == node.tick:
                        del path[node.state]
                    continue
                if cand.failure is not None:
                    continue
                t = node.tick + 1
                block = self._block(t)
                if not block.lines.count and is_terminal(cand.after):
                    t = block.last  # its one run stays put and shows nothing
                since = path.get(cand.after)  # the loop's first tick, if it closes one
                if enter(Node(cand.after, t, node, cand.choice)):
                    return
                if since is not None and not block.lines.count and since >= block.first - 1:
                    jump = t + (block.last - t) // (t - since) * (t - since)
                    if jump > t and enter(Node(cand.after, jump)):
                        return
        self.tick = deepest
        raise self._explain(deepest + 1, seen[deepest])

    def _steps(self, node: Node, prefilter: bool) -> Iterator[_Candidate]:
        """Every step from ``node`` into its next tick, judged against that tick's lines, in
        choice order (so the first best explanation is reproducible). A terminal state
        stays put and shows nothing (spec/conformance.md section 2)."""
        t = node.tick + 1
        block = self._block(t)
        lines, after_block, complete = block.lines, block.after_block, block.complete
        self._check_bounds(t)
        if is_terminal(node.state):
            failure, wrong = judge([], node.state, lines, complete, after_block, True)
            yield _Candidate(node, None, node.state, [], failure, wrong)
            return
        memo: list[Memo] = [{} for _ in node.state.robots]
        may_deliver = None
        if prefilter and "receive" in complete:
            may_deliver = _deliverable(self.scenario, node.state, lines.receive.keys())

        found = iter_choices(self.scenario, node.state, may_deliver, lose_late=True)
        for tried, choice in enumerate(found):
            if tried % CHECK_EVERY == CHECK_EVERY - 1:
                self._check_bounds(t)  # choices the prefilter skips take time too
            if prefilter and not _may_match(
                node.state, choice, complete, lines.receive, lines.found
            ):
                continue
            sent: list[Message] = []
            after = step(self.scenario, node.state, choice, memo=memo, sent=sent)
            self.steps += 1
            events = observe(self.scenario, node.state, choice, after, sent)
            failure, wrong = judge(events, after, lines, complete, after_block, False)
            yield _Candidate(node, choice, after, events, failure, wrong)

    def _check_bounds(self, t: int) -> None:
        b = self.bounds
        if b.max_states is not None and self.steps >= b.max_states:
            raise BoundHit(f"max-states: {b.max_states} model steps tried, at tick {t}")
        self._check_clock(f"at tick {t}")

    def _check_clock(self, where: str) -> None:
        """The bounds that reading the log spends too: time and memory."""
        b = self.bounds
        now = time.monotonic()
        elapsed = now - self._started
        if self.progress is not None and now >= self._next_report:
            self._next_report = now + PROGRESS_SECONDS
            self.progress(
                Reading(self._fed, self.tick, len(self.frontier), self.steps, elapsed, rss_mib())
            )
        if b.max_seconds is not None and elapsed >= b.max_seconds:
            raise BoundHit(f"max-seconds: {b.max_seconds:g} s, {where}")
        if b.max_memory_mib is not None and rss_mib() >= b.max_memory_mib:
            raise BoundHit(f"max-memory: {b.max_memory_mib} MiB resident, {where}")

    # --- explanations (spec/conformance.md section 3) -------------------------------------------
    def _explain(self, t: int, frontier: dict[State, Node]) -> Divergence:
        """No state of ``frontier`` (tick t - 1) steps into tick t as the log says: explain
        from every step, the ones the prefilter skips included, the one that got furthest."""
        tried = [c for node in frontier.values() for c in self._steps(node, prefilter=False)]

        def rank(c: _Candidate) -> tuple[float, int]:
            # Furthest down the log first; of those, the step with the fewest disagreements.
            return (c.failure.position if c.failure else 0.0, -c.wrong)

        best = max(tried, key=rank)
        failure = best.failure
        assert failure is not None
        sc = self.scenario
        ev = failure.event
        says = {
            "unlogged": f"the log says {describe_event(sc, ev)}",
            "value": f"the log says {describe_event(sc, ev)}",
            "missing": f"the log has no line for {describe_event(sc, ev)}",
            "over": f"the log says {describe_event(sc, ev)}, after the mission ended",
        }[failure.problem]
        allowed = alternatives(sc, ev, tried, failure)
        why = reasons(sc, best, failure, self._block(t).lines)
        return Divergence(failure.line, t, says, allowed, why, len(frontier))


def _deliverable(
    scenario: Scenario, state: State, wanted: Set[tuple[int, Message | None]]
) -> Callable[[Copy], bool]:
    """The copies a choice may deliver when the tick's receptions are ``wanted`` exactly:
    those received, and any to a robot that may crash in the tick (a copy delivered to a
    robot that crashes shows no reception)."""
    faults = scenario.faults
    crashing = {
        faults[f].robot for f, _ in options(scenario, state).faults if faults[f].kind == "crash"
    }

    def may_deliver(c: Copy) -> bool:
        return c.receiver in crashing or (c.receiver, c.msg) in wanted

    return may_deliver


def _may_match(
    before: State,
    choice: Choice,
    complete: Set[str],
    wanted_receive: Counter[tuple[int, Message | None]],
    wanted_found: set[int],
) -> bool:
    """A cheap test before stepping: can ``choice`` give the receptions and search ends the
    tick's lines claim? Without faults, the receive events of a choice are exactly its
    delivered copies (every copy in the channel is to a live robot) and its found events its
    ended searches, so skipping a choice here never skips one ``observe`` would match.
    Choices with faults are always stepped."""
    if choice.faults:
        return True
    got: Counter[tuple[int, Message | None]] = Counter(
        (before.channel[i].receiver, before.channel[i].msg) for i in choice.deliver
    )
    if "receive" in complete:
        if got != wanted_receive:
            return False
    elif any(got[k] < n for k, n in wanted_receive.items()):
        return False
    found = set(choice.found)
    return found == wanted_found if "found" in complete else wanted_found <= found


@dataclass(frozen=True)
class Reading:
    """How far the oracle is, for a progress line: event lines fed, the last tick judged,
    the frontier's states, the model steps tried, seconds, and the resident size in MiB."""

    lines: int
    tick: int
    frontier: int
    steps: int
    seconds: float
    rss_mib: float


def conform(
    scenario: Scenario,
    log: Log | LogReader,
    bounds: Bounds = Bounds(),
    progress: Callable[[Reading], None] | None = None,
) -> ConformVerdict:
    """Judge a log (spec/conformance.md section 2): a :class:`Log` read whole, or one being
    read, line by line as it is judged, within the bounds (``LogError`` on a bad line), under
    the variant its header names (spec/event-log.md section 1.1)."""
    scenario = dataclasses.replace(scenario, variant=log.variant)
    oracle = Oracle(scenario, log.complete, log.gaps, bounds, progress=progress)
    try:
        for line in log.lines if isinstance(log, Log) else log:
            oracle.feed(line)
    except Divergence as d:
        return oracle._verdict("diverges", divergence=d)
    except BoundHit as b:
        return oracle._verdict("unknown", bound=str(b))
    except KeyboardInterrupt:  # Ctrl-C ends the search like a bound, as it does for check
        return oracle._verdict("unknown", bound=f"interrupted at tick {oracle.tick + 1}")
    assert log.end is not None, "a log read to its end has its end line"
    return oracle.finish(log.end, log.end_line)


def conform_trace(scenario: Scenario, path: str) -> ConformVerdict:
    """Judge an ITF trace: every state is shown, so this is a replay (spec/conformance.md 2),
    under the variant its ``#meta`` names (spec/trace-format.md section 1)."""
    started = time.monotonic()
    trace = read_trace(path)
    try:
        scenario = dataclasses.replace(scenario, variant=trace_rules(trace)[1])
    except Invalid as e:
        raise TraceError(f"{path}: {e}") from None
    problems = confirm(scenario, trace, path)
    ticks = len(trace["states"]) - 1
    elapsed = time.monotonic() - started
    if not problems:
        return ConformVerdict("conforms", ticks, 1, 1, ticks, elapsed)
    p = problems[0]
    # Told at the state it names: the initial state needs no context; a loop that does not
    # close is told at state 0.
    state = p.step or 0
    says = p.detail if p.step == 0 else f"{p.context}: {p.detail}"
    divergence = Divergence(state, state, says, [], [], 1, where="state")
    return ConformVerdict("diverges", ticks, 0, 1, ticks, elapsed, divergence)
