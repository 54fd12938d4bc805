"""A SPIN trail, back through the reference (spec/spin.md section 4).

When pan replays a trail, the twin prints each tick's choice (``C``) and each state (``S``).
:func:`follow` turns those lines into choice indices into ``reference.model.choices`` and
replays them through ``reference.model.step``: the counterexample any engine reports is one
the reference itself takes. Where the reference cannot follow, the twin and the reference
disagree, and :class:`TwinMismatch` names the tick and the field: a bug, never a verdict.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from model_check.engine import Lasso
from model_check.spin.generate import parse_choice, parse_state
from reference.errors import HelpAllianceError
from reference.model import State, choices, initial, step
from reference.scenario import Scenario

CYCLE = "START OF CYCLE"


class TwinMismatch(HelpAllianceError):
    """The twin and the reference part on a trail: a bug in one of them, not a verdict."""


@dataclass(frozen=True)
class Followed:
    lasso: Lasso
    states: list[State]  # the reference's, from the initial state on


def follow(scenario: Scenario, lines: Sequence[str], cycle: bool = False) -> Followed:
    """The run the twin printed, as the reference takes it.

    ``lines`` are the twin's: one ``S`` for the initial state, then per tick a ``C`` and (but
    after a violation inside the tick that stops the replay) an ``S``. With ``cycle``, the
    ``START OF CYCLE`` marker says where the loop of a lasso begins.
    """
    state = initial(scenario)
    states = [state]
    indices: list[int] = []
    loop: int | None = None
    shown = 0  # the states the twin has printed
    for line in lines:
        if CYCLE in line:
            loop = len(indices)
        elif line.startswith("C"):
            choice = parse_choice(scenario, line)
            options = choices(scenario, state)
            if choice not in options:
                raise TwinMismatch(
                    f"tick {len(indices) + 1}: the twin chose {choice}, which is not one of"
                    f" the {len(options)} choices of the reference in state {len(indices)}"
                )
            indices.append(options.index(choice))
            state = step(scenario, state, choice)
            states.append(state)
        elif shown < len(states):
            _compare(scenario, shown, parse_state(scenario, line), states[shown])
            shown += 1
        else:
            raise TwinMismatch(f"the twin printed state {shown} before choosing tick {shown}")
    if not shown:
        raise TwinMismatch("the twin printed no initial state while pan replayed its trail")
    if cycle:
        if loop is None:
            raise TwinMismatch("pan reported an acceptance cycle, but its trail marks none")
        if states[-1] != states[loop]:
            raise TwinMismatch(
                f"the cycle of the trail does not close: state {len(indices)}"
                f" {_difference(states[loop], states[-1], 'state')} state {loop}"
            )
        return Followed(Lasso(indices[:loop], indices[loop:]), states)
    return Followed(Lasso(indices, []), states)


def _compare(scenario: Scenario, tick: int, twin: State, reference: State) -> None:
    if twin != reference:
        where = _difference(twin, reference, "state")
        raise TwinMismatch(f"state {tick}: the twin and the reference part at {where}")


def _difference(a: object, b: object, path: str) -> str:
    """The first field where ``a`` and ``b`` differ, with both values."""
    if isinstance(a, tuple) and isinstance(b, tuple):
        fields = getattr(a, "_fields", None)
        if len(a) != len(b) and fields is None:
            return f"{path}: {len(a)} items in the twin, {len(b)} in the reference"
        for k, (x, y) in enumerate(zip(a, b, strict=False)):
            if x != y:
                name = f"{path}.{fields[k]}" if fields else f"{path}[{k}]"
                return _difference(x, y, name)
    return f"{path}: {a} in the twin, {b} in the reference"
