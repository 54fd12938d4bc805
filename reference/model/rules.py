"""The rules in force: one switch per rule of the paper that a variant may switch off.

The model is :data:`MODEL`, every rule on. A mutant (spec/checking.md section 4) is the model
with exactly one switch off, named in :data:`MUTANTS`; a scenario names it in
``scenario.mutant`` and the model reads it through :func:`rules_of`. Every rule of the model
reads its switch as ``rules.<name>``, so a misspelt switch is a type error. A variant
(spec/variants.md), a model compared with the paper's (Parker's ALLIANCE, static
allocation), is one more record of the same kind, in :data:`VARIANTS`, with as many
switches off as its rules differ; switched off, a rule of the model gives way to the one
its docstring names.

``Rules`` is compiled with the model into a native class: reading a switch is a field read,
not the dictionary lookup of a Python attribute (spec/model.md section 7).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, NamedTuple, final

from reference.scenario import Scenario


@final
@dataclass(frozen=True)
class Rules:
    """Which rules hold. Each field names the rule it switches and where the spec states it."""

    impatience_reset: bool = True
    """An acceptance heard zeroes motivation for ``reset_period`` (D9, motivation.md 3.4)."""
    arbitration: bool = True
    """The requester chooses one partner and starts only it (D11, handshake.md section 2)."""
    priority_suppression: bool = True
    """Suppression spares higher priorities and a waiting requester (D6, D29, motivation.md
    3.3); off, an active behaviour suppresses every other (Parker's rule)."""
    help_boost: bool = True
    """The factor ``(1 + Help_Request)`` of equation (1) (D17, motivation.md 3.5)."""
    request_rebroadcast: bool = True
    """A help request is sent again, periodically and on each change of partner (D13, D25);
    off, it is sent once, when the robot finds it cannot push."""
    help: bool = True
    """Help requests and help behaviours exist at all (the paper's extension of ALLIANCE);
    off, replacement only, and a robot that cannot push is silent in ``wait`` (Parker's
    ALLIANCE is the variant ``replace``, spec/variants.md section 2)."""
    give_up: bool = True
    """Acquiescence gives up after lambda (D10, motivation.md 3.6)."""
    saturation: bool = True
    """Motivation is capped at theta (D15, motivation.md section 4)."""
    inhibition: bool = True
    """An activation zeroes the other candidates in the same tick (D18, motivation.md 4)."""
    heavy_needs_two: bool = True
    """One robot moves only a box its strength can move (D2, world.md section 2)."""
    channel_bound: bool = True
    """Every copy is delivered or lost by ``delay_max`` (D21, world.md section 4)."""
    wait_requests: bool = True
    """A robot in ``wait``, ``paired`` or ``joint`` broadcasts its help request (D13, D25);
    off, its declaration of its own task, Parker's broadcast of current activity (D35,
    variants.md section 2)."""
    reset_every_episode: bool = True
    """The push-slot impatience reset fires at every new episode heard (D9, motivation.md
    3.4); off, once per teammate and task, Parker's one-shot reset (D36, variants.md 2)."""
    yields: bool = True
    """Acquiescence yields after psi to another robot on the task (D10, motivation.md 3.6);
    off, it never yields (D38, variants.md section 3)."""
    yield_to_lower_id: bool = True
    """The yield after psi is to a lower id only (D10, motivation.md 3.6); off, to any robot
    heard on the task, Parker's rule (D37, variants.md section 2)."""
    reallocation: bool = True
    """A robot may select a task another robot is on, and so take it over through
    impatience (motivation.md 3.1, 3.2); off, a task another robot was ever heard on is not
    required of it (D38, variants.md section 3)."""


MODEL: Final = Rules()
"""The model: every rule of the paper in force."""


def remembers(rules: Rules) -> bool:
    """Whether a robot keeps ``heard``, which teammates it ever heard on each push task: the
    rules that read it are Parker's one-shot reset and static allocation (spec/variants.md
    section 1). Under every other rule set the field is empty, so the model's states are
    those it always had."""
    return not (rules.reset_every_episode and rules.reallocation)


class Mutant(NamedTuple):
    """A named variant that breaks one rule: what it does, and the rules it runs."""

    summary: str
    rules: Rules


MUTANTS: Final = {
    "no-impatience-reset": Mutant(
        "the impatience reset never zeroes motivation (D9 dropped)",
        Rules(impatience_reset=False),
    ),
    "no-arbitration": Mutant(
        "the requester does not choose: every acceptor is started and keeps helping",
        Rules(arbitration=False),
    ),
    "parker-suppression": Mutant(
        "Parker's suppression: an active behaviour suppresses every other",
        Rules(priority_suppression=False),
    ),
    "no-help-boost": Mutant(
        "the (1 + Help_Request) factor of equation (1) is removed", Rules(help_boost=False)
    ),
    "single-help-request": Mutant(
        "the help request is sent once, never re-broadcast", Rules(request_rebroadcast=False)
    ),
    "no-help": Mutant(
        "no help requests, no help behaviours: replacement only, a waiting robot silent",
        Rules(help=False),
    ),
    "no-give-up": Mutant("acquiescence never gives up after lambda", Rules(give_up=False)),
    "no-saturation": Mutant(
        "motivation is not capped at theta (D15 dropped)", Rules(saturation=False)
    ),
    "no-inhibition": Mutant(
        "an activation does not suppress the other candidates at once (D18 dropped)",
        Rules(inhibition=False),
    ),
    "solo-heavy": Mutant(
        "one robot moves any box alone, whatever its weight (D2 dropped)",
        Rules(heavy_needs_two=False),
    ),
    "late-delivery": Mutant(
        "a copy may be held one tick past d_max (the channel bound broken)",
        Rules(channel_bound=False),
    ),
}
"""Named variants of the rules, each breaking one (spec/checking.md section 4); every mutant
is a test of the properties, never a model."""


class Variant(NamedTuple):
    """A model to compare with the paper's: what it is, and the rules it runs."""

    summary: str
    rules: Rules


VARIANTS: Final = {
    "help": Variant("the model: help-supporting ALLIANCE, the paper's rules", MODEL),
    "replace": Variant(
        "Parker's ALLIANCE: replacement only; a robot that cannot finish keeps declaring"
        " until it acquiesces",
        Rules(
            help=False,
            wait_requests=False,
            reset_every_episode=False,
            yield_to_lower_id=False,
            priority_suppression=False,
        ),
    ),
    "static": Variant(
        "static allocation: a robot keeps the task it selects until the box is at the wall;"
        " a robot that cannot finish stops",
        Rules(
            help=False, give_up=False, yields=False, reallocation=False, priority_suppression=False
        ),
    ),
}
"""Models compared in the experiment (issue 15), each a documented model of its own, never a
test of the properties as a mutant is (spec/variants.md); ``scenario.variant`` names one."""


def rules_of(scenario: Scenario) -> Rules:
    """The rules a scenario runs: those of the mutant it names, else of its variant."""
    return MUTANTS[scenario.mutant].rules if scenario.mutant else VARIANTS[scenario.variant].rules
