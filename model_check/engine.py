"""The seam between a check and the engine that searches (spec/checking.md section 2).

An engine takes a scenario, the properties to judge and the bounds, and returns
:class:`Findings`: one :class:`Verdict` per property, each violation with its run as choice
indices into ``reference.model.choices`` (so any engine's counterexample is replayed, and
written, through the reference), the search's statistics, and what stopped it. The Python
explorer (``model_check.bfs``) is the reference engine; every other engine is judged
against it. Every engine is bounded by the resident size of its process (:func:`rss_mib`,
with :func:`default_memory_mib` when no bound is given).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Protocol

from reference.scenario import Scenario

if TYPE_CHECKING:
    from model_check.properties import Property


class Status(StrEnum):
    """A property's verdict; the values are the words of the table and of ``--json``."""

    HOLDS = "holds"
    VIOLATED = "violated"
    UNKNOWN = "unknown"
    NOT_APPLICABLE = "n/a"
    NO_WITNESS = "no witness"
    """A witness property on an exhaustive graph that has none: the scenario never shows the
    behaviour, which is not a violation (spec/decisions.md D33)."""
    NO_VIOLATION = "no violation"
    """Random runs (``check --simulate``) broke nothing: a finding about those runs, never a
    ``holds`` (spec/checking.md section 8)."""


@dataclass(frozen=True)
class Bounds:
    """Where exploration stops (``None``: no bound). Hitting one makes a verdict unknown."""

    max_states: int | None = None
    max_depth: int | None = None
    max_seconds: float | None = None
    max_memory_mib: int | None = None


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


@dataclass(frozen=True)
class Lasso:
    """A run that breaks a property, as choice indices from the initial state: ``stem`` to
    ``states[loop]``, then ``cycle`` back to it. An empty ``cycle`` is a finite run: the
    violating step or state of a safety property, or a terminal state that misses a goal."""

    stem: list[int]
    cycle: list[int]

    @property
    def loop(self) -> int | None:
        return len(self.stem) if self.cycle else None


@dataclass(frozen=True)
class Reach:
    """How far a search cut by a bound got (spec/checking.md section 2.3): the bound and its
    value as given (None: interrupted, or bitstate storage), the states stored, and, for a
    breadth-first search, the depth to which it is complete (every state within that many
    steps found and judged, every step out of a nearer one judged) and the deepest state
    found. A depth-first search (pan) has no complete depth: both are None."""

    bound: str
    limit: float | None
    states: int
    complete_depth: int | None = None
    frontier_depth: int | None = None


SAFETY_KINDS = ("invariant", "step", "deadlock")
"""The kinds a search cut by a bound still says something of: no violation among the states
it judged. Liveness needs the whole graph, and a witness not found is not yet absent."""


def limit(bounds: Bounds, bound: str) -> float | None:
    """The value of the bound named ``bound`` (``max-seconds``), None for any other stop."""
    value = {
        "max-states": bounds.max_states,
        "max-depth": bounds.max_depth,
        "max-seconds": bounds.max_seconds,
        "max-memory": bounds.max_memory_mib,
    }.get(bound)
    return None if value is None else float(value)


@dataclass(frozen=True)
class Verdict:
    """A property's verdict. ``vacuous`` (on ``holds``) says what never happened in the
    scenario, when what the property is about never does (spec/properties.md section 2);
    ``reach`` (on ``unknown``) how far the search got; an ``n/a``'s detail is its reason."""

    prop: Property
    status: Status
    detail: str = ""
    counterexample: Lasso | None = None
    vacuous: str | None = None
    reach: Reach | None = None


def unknown(prop: Property, reach: Reach) -> Verdict:
    """The ``unknown`` verdict of ``prop`` in a search cut as ``reach`` says, in every engine's
    words: what it showed for a safety property, nothing more for the rest."""
    if prop.kind == "witness":
        detail = "no witness found yet"
    elif prop.kind not in SAFETY_KINDS:
        detail = "no verdict short of the whole graph"
    elif reach.complete_depth is None:
        detail = (
            f"no violation among the {reach.states:,} states stored (depth-first: no depth"
            " is complete)"
        )
    elif reach.bound == "max-depth" and reach.complete_depth == reach.limit:
        detail = f"no violation up to depth {reach.complete_depth} ({reach.states:,} states)"
    else:
        detail = (
            f"no violation among {reach.states:,} states, complete to depth"
            f" {reach.complete_depth}, frontier at depth {reach.frontier_depth}"
        )
    return Verdict(prop, Status.UNKNOWN, detail, reach=reach)


@dataclass(frozen=True)
class Stats:
    """What a search did: distinct states stored, transitions taken between them, the
    deepest level reached, wall-clock seconds, and the peak resident size in MiB."""

    states: int
    transitions: int
    depth: int
    seconds: float
    peak_rss_mib: float
    collision_odds: float = 0.0  # chance that two stored states were merged by one hash


@dataclass(frozen=True)
class Span:
    """The longest and the shortest of a time over runs, in ticks (``worst`` None: no bound,
    a run may go round a cycle any number of times first)."""

    worst: int | None
    best: int


@dataclass(frozen=True)
class Times:
    """The exact worst and best cases over every run that mission-completes is about
    (spec/checking.md section 9): the mission's time, and the time from a help request to
    the joint push (None: no request on those runs is followed by one); ``worst_run``, the
    choice indices of a run that takes the worst mission time; ``reason``, why there are
    none, in one short phrase."""

    mission: Span | None = None
    request_to_joint_push: Span | None = None
    worst_run: list[int] | None = None
    reason: str | None = None


@dataclass(frozen=True)
class Runs:
    """A simulation as asked (``asked`` runs of at most ``depth`` ticks from seed ``seed``)
    and as done: the runs taken, and how many of them were whole (closed a lasso, ended)."""

    asked: int
    depth: int
    seed: int
    done: int = 0
    lassos: int = 0
    ended: int = 0


@dataclass(frozen=True)
class Findings:
    """What an engine found: a verdict per property asked, in the order asked."""

    engine: str
    verdicts: tuple[Verdict, ...]
    stats: Stats
    stopped: str | None  # the bound hit, "interrupted" or "decided"; None when exhaustive
    times: Times = Times(reason="not computed by this engine")
    runs: Runs | None = None  # a random simulation's, instead of an exploration

    @property
    def complete(self) -> bool:
        """The whole graph was searched: never for random runs, however many."""
        return self.stopped is None and self.runs is None


@dataclass(frozen=True)
class Snapshot:
    """A search as it runs, for its progress line: the statistics so far, the states queued
    and expanded, the states found per BFS depth (the last level still growing), and for a
    random simulation the runs done of those asked."""

    stats: Stats
    queue: int = 0
    expanded: int | None = None
    levels: tuple[int, ...] = ()
    runs: tuple[int, int] | None = None


Progress = Callable[[Snapshot], None]
"""Called every PROGRESS_SECONDS while a search runs (spec/checking.md section 1)."""

PROGRESS_SECONDS = 2.0
"""How often a long run reports its progress: often enough to watch, seldom enough to read."""


class Engine(Protocol):
    """Anything that decides properties of a scenario's state graph."""

    name: str

    def run(
        self,
        scenario: Scenario,
        properties: Sequence[Property],
        bounds: Bounds,
        progress: Progress | None = None,
    ) -> Findings: ...
