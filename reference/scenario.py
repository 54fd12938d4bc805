"""The scenario: a frozen description of one mission, and the rules it must keep
(spec/scenario-format.md).

A scenario is to this project what a TLC ``.cfg`` is to a TLA+ spec: the constants the model
is run with. This module is what the model imports: the dataclasses, and :func:`validate`, the
semantic rules of spec/scenario-format.md section 3, for a scenario however it was made.
Reading one from a YAML file, with the JSON Schema and messages that name the line, is
:mod:`reference.scenario_yaml`'s; it checks the same rules through :func:`problems`.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field
from typing import NamedTuple

from reference.errors import ScenarioError, quote

HEAVY, FAULT = 0, 1
REQUEST_TYPES = ("heavy", "fault")
"""The names of the request types, indexed by HEAVY and FAULT (spec/handshake.md)."""


@dataclass(frozen=True)
class Params:
    """The constants of equation (1) for one robot (spec/motivation.md section 2)."""

    theta: int = 6
    delta_fast: int = 2
    delta_slow: int = 1
    tau: int = 8
    phi: int = 6
    psi: int = 4
    lam: int = 60
    broadcast_period: int = 2
    request_period: int = 2
    reset_period: int = 6
    help_interval: int = 4
    help_value: int = 1
    type_weight: tuple[int, int] = (1, 2)


@dataclass(frozen=True)
class Robot:
    """One robot (spec/scenario-format.md section 2.3); ``params`` are already merged (2.2)."""

    name: str
    strength: int
    speed: int = 1
    efficiency: int = 1
    params: Params = field(default_factory=Params)


@dataclass(frozen=True)
class Box:
    """One box, that is, one task (spec/scenario-format.md section 2.4)."""

    name: str
    weight: int
    distance: int
    search: tuple[int, int] = (1, 1)
    priority: int = 0
    criticality: int = 1


@dataclass(frozen=True)
class Channel:
    """The broadcast channel (spec/scenario-format.md section 2.5)."""

    delay_min: int = 0
    delay_max: int = 0
    loss_budget: int = 0


@dataclass(frozen=True)
class Fault:
    """A fault the environment may inject once, at a tick in ``window`` (inclusive).

    ``window[1] is None`` means no upper end. ``forced`` faults (written ``at: T``) happen
    exactly at tick T; the others may happen at any tick of their window, or never.
    """

    robot: int
    kind: str  # "partial" or "crash"
    strength: int  # the strength left after a partial fault; 0 for a crash
    window: tuple[int, int | None]
    forced: bool


@dataclass(frozen=True)
class Simulation:
    """How ``simulate`` resolves the environment's choices (spec/simulation.md)."""

    ticks: int = 300
    loss_probability: float = 0.1


@dataclass(frozen=True)
class Scenario:
    """One mission; ``source`` is the file it was loaded from (spec/scenario-format.md)."""

    name: str
    robots: tuple[Robot, ...]
    boxes: tuple[Box, ...]
    channel: Channel = Channel()
    faults: tuple[Fault, ...] = ()
    simulation: Simulation = Simulation()
    description: str = ""
    source: str = "<memory>"
    mutant: str = ""  # a named mutant of the rules (reference.model.MUTANTS); "" is none
    variant: str = "help"  # the model compared (reference.model.VARIANTS); "help" is the paper's

    @property
    def rules_name(self) -> str:
        """The mutant or variant run, as labels and file names name it; "" for the model."""
        return self.mutant or ("" if self.variant == "help" else self.variant)

    # Cached: the model reads them a few times per robot per tick.
    @functools.cached_property
    def n(self) -> int:
        return len(self.robots)

    @functools.cached_property
    def m(self) -> int:
        return len(self.boxes)


PARAM_FIELDS = {
    "theta": "theta",
    "delta_fast": "delta_fast",
    "delta_slow": "delta_slow",
    "tau": "tau",
    "phi": "phi",
    "psi": "psi",
    "lambda": "lam",
    "broadcast_period": "broadcast_period",
    "request_period": "request_period",
    "reset_period": "reset_period",
    "help_interval": "help_interval",
    "help_value": "help_value",
}
"""The name of each field of :class:`Params` in a scenario file (spec/scenario-format.md 2.2)."""

FieldPath = tuple[str | int, ...]
"""Where a field is, as a scenario file writes it: ``("robots", 1, "params", "lambda")``."""


def field_name(path: FieldPath) -> str:
    """``("robots", 1, "strength")`` -> ``"robots[1].strength"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        elif re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", part):
            out += f".{part}" if out else part
        else:
            out += f"[{part!r}]"
    return out or "(top level)"


# --- the semantic rules (spec/scenario-format.md section 3) ---------------------------------


class Problem(NamedTuple):
    """A rule the scenario breaks: the field to blame, and what was expected and found."""

    path: FieldPath
    text: str


class Written:
    """How a scenario was written, for the messages of the rules that point at its fields.

    This base is a scenario made in code: each robot's params are its own (a robot's field
    is blamed, not the team's), and no field is on a line or a default. The YAML loader's
    subclass answers from the file (:mod:`reference.scenario_yaml`)."""

    def sets(self, path: FieldPath) -> bool:
        """Whether the scenario itself gives the field at ``path`` a value."""
        return path[0] == "robots"

    def line(self, path: FieldPath) -> str:
        """``", line N"``, to follow a reference to the field at ``path``; or nothing."""
        return ""

    def default(self, path: FieldPath) -> str:
        """``" (the default)"`` after the value of a field the scenario does not write."""
        return ""

    def fault_robot(self, k: int, fault: Fault) -> object:
        """The robot fault ``k`` names, as the scenario names it."""
        return fault.robot


def validate(scenario: Scenario) -> Scenario:
    """``scenario`` itself, if it keeps the semantic rules (spec/scenario-format.md section 3);
    else :class:`ScenarioError` for the first rule it breaks, naming the field.

    The rules assume what the schema ensures of a loaded scenario (spec/scenario-format.md
    section 2: at least one robot, the integers in their ranges); they are the checks the
    schema cannot make, between fields and robots."""
    for path, text in problems(scenario):
        raise ScenarioError(f"{scenario.source}: {field_name(path)}: {text}")
    return scenario


def _blame(written: Written, i: int, keys: tuple[str, str]) -> tuple[FieldPath, str]:
    """The first of ``keys`` robot ``i`` sets, else the first the team sets, else ``keys[0]``."""
    for key in keys:
        if written.sets(("robots", i, "params", key)):
            return ("robots", i, "params", key), key
    for key in keys:
        if written.sets(("params", key)):
            return ("params", key), key
    return ("params", keys[0]), keys[0]


def problems(sc: Scenario, written: Written = Written()) -> list[Problem]:
    """Every rule of spec/scenario-format.md section 3 that ``sc`` breaks, in the order of
    the section; ``written`` says how it was written, for the messages."""
    broken: list[Problem] = []

    def add(path: FieldPath, text: str) -> None:
        broken.append(Problem(path, text))

    # 3.1 ids are unique.
    for block, noun, names in (
        ("robots", "robot", [r.name for r in sc.robots]),
        ("boxes", "box", [b.name for b in sc.boxes]),
    ):
        first: dict[str, int] = {}
        for i, name in enumerate(names):
            if name in first:
                j = first[name]
                add(
                    (block, i, "id"),
                    f"expected a unique {noun} id, found {name!r} again"
                    f" (first at {block}[{j}].id{written.line((block, j, 'id'))})",
                )
            else:
                first[name] = i

    # 3.2 - 3.5 relations between the params, on each robot's merged params.
    d_max = sc.channel.delay_max
    for i, robot in enumerate(sc.robots):
        own: FieldPath = ("robots", i, "params")
        p = robot.params

        # 3.2 tau outlasts the longest silence of a live teammate.
        need = max(p.broadcast_period, p.request_period) + d_max + 1
        if p.tau < need:
            if any(written.sets((*own, k)) for k in ("tau", "broadcast_period", "request_period")):
                path: FieldPath = ("robots", i, "params", "tau")
            else:
                path = ("params", "tau")
            add(
                path,
                f"expected an integer >= {need} for robot {robot.name}"
                f" (tau >= max(broadcast_period, request_period) + delay max + 1"
                f" = max({p.broadcast_period}, {p.request_period}) + {d_max} + 1;"
                f" otherwise a live teammate would be presumed stopped),"
                f" found {p.tau}{written.default(path)}",
            )

        for low, high, why in (
            ("psi", "lambda", "a robot yields (psi) before it gives up (lambda)"),
            ("delta_slow", "delta_fast", "Parker assumes the fast rate is faster"),
            (
                "request_period",
                "help_interval",
                "a re-broadcast request must keep Help_Request positive",
            ),
        ):
            low_value = getattr(p, PARAM_FIELDS[low])
            high_value = getattr(p, PARAM_FIELDS[high])
            if low_value <= high_value:
                continue
            # Blame the primary key of the rule (psi, delta_slow, help_interval) unless only the
            # other one is set where the robot's value comes from.
            primary, other = (high, low) if low == "request_period" else (low, high)
            path, key = _blame(written, i, (primary, other))
            suffix = f" for robot {robot.name}" if path[0] == "robots" else ""
            if key == low:
                expected = f"an integer <= {high} ({high_value}){suffix}"
                found = low_value
            else:
                expected = f"an integer >= {low} ({low_value}){suffix}"
                found = high_value
            add(path, f"expected {expected}: {why}, found {found}{written.default(path)}")

    # 3.6 every box can be moved, by one robot (light) or two (heavy).
    strongest = sorted(sc.robots, key=lambda r: -r.strength)
    for j, box in enumerate(sc.boxes):
        if box.weight <= strongest[0].strength:
            continue
        if len(strongest) == 1:
            add(
                ("boxes", j, "weight"),
                f"expected a weight <= {strongest[0].strength}, the strength of"
                f" {strongest[0].name} (a heavy box needs two robots; the team has one),"
                f" found {box.weight}",
            )
            continue
        a, b = strongest[0], strongest[1]
        if box.weight > a.strength + b.strength:
            add(
                ("boxes", j, "weight"),
                f"expected a weight <= {a.strength + b.strength}, what the two strongest robots"
                f" push together ({a.name} {a.strength} + {b.name} {b.strength}; at most two"
                f" robots share a box), found {box.weight}",
            )

    # 3.7 ranges are ordered.
    def ordered(path: FieldPath, low: int, high: int | None, names: tuple[str, str]) -> None:
        if high is not None and low > high:
            a, b = names
            add(path, f"expected [{a}, {b}] with {a} <= {b}, found [{low}, {high}]")

    for j, box in enumerate(sc.boxes):
        ordered(("boxes", j, "search"), box.search[0], box.search[1], ("lo", "hi"))
    ordered(("channel", "delay"), sc.channel.delay_min, sc.channel.delay_max, ("d_min", "d_max"))
    if not 0.0 <= sc.simulation.loss_probability <= 1.0:  # only nan gets past the schema
        add(
            ("simulation", "loss_probability"),
            f"expected a number between 0 and 1, found {quote(sc.simulation.loss_probability)}",
        )

    # 3.8 faults name robots of the team, leave a partial robot weaker, crash a robot once.
    crashed: dict[int, int] = {}
    known = ", ".join(r.name for r in sc.robots)
    for k, fault in enumerate(sc.faults):
        if not fault.forced:
            ordered(("faults", k, "window"), fault.window[0], fault.window[1], ("lo", "hi"))
        if not 0 <= fault.robot < sc.n:
            add(
                ("faults", k, "robot"),
                f"expected a robot id (known: {known}), found unknown robot id"
                f" {written.fault_robot(k, fault)!r}",
            )
            continue
        robot = sc.robots[fault.robot]
        if fault.kind == "partial" and fault.strength >= robot.strength:
            add(
                ("faults", k, "strength"),
                f"expected an integer < {robot.strength}, the strength of {robot.name}"
                f" (a partial fault leaves the robot weaker), found {fault.strength}",
            )
        if fault.kind == "crash":
            if fault.robot in crashed:
                j = crashed[fault.robot]
                add(
                    ("faults", k, "kind"),
                    f"expected at most one crash of robot {robot.name}, found a second crash"
                    f" (the first is faults[{j}]{written.line(('faults', j))})",
                )
            else:
                crashed[fault.robot] = k
    return broken
