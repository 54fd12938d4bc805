"""The environment: what it may choose in a state, and in which order (spec/model.md section 4).

All nondeterminism of the model is here. :func:`options` lists the items of the next tick
(faults, search ends, copies in flight) and what each may do; :func:`choices` is their
product, as an odometer, with the combinations that lose too many copies left out.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from typing import Final

from reference.scenario import Scenario

from .rules import rules_of
from .state import (
    SEARCH_PHASES,
    Choice,
    Copy,
    Options,
    State,
    is_terminal,
    new_choice,
    search_window,
    slot_task,
)

# A copy's options (spec/model.md section 4.2), in the order choices lists them.
DELIVER: Final = 0
HOLD: Final = 1
LOSE: Final = 2
CopyOptions = list[list[tuple[int, int]]]
"""Per copy item: its (channel index, DELIVER/HOLD/LOSE) options, in order."""


def options(scenario: Scenario, state: State) -> Options:
    """Every nondeterministic item of the next tick, in a fixed order (spec/model.md 4.1)."""
    if is_terminal(state):
        return Options((), (), (), 0)
    tick = state.clock + 1
    faults = []
    for f, fault in enumerate(scenario.faults):  # D23
        lo, hi = fault.window
        if state.fired[f] or not state.alive[fault.robot] or tick < lo:
            continue
        if hi is not None and tick > hi:
            continue
        faults.append((f, fault.forced))
    found = []
    for i, r in enumerate(state.robots):  # D22
        if state.alive[i] and r.phase in SEARCH_PHASES:
            lo, hi = search_window(scenario, i, slot_task(scenario, r.behaviour)[0])
            e = r.elapsed + 1
            if e >= lo:
                found.append((i, e >= hi))
    ch = scenario.channel  # D21
    can_lose = state.losses_left > 0
    copies = []
    hold_until = ch.delay_max + (not rules_of(scenario).channel_bound)
    for idx, c in enumerate(state.channel):
        if c.age >= ch.delay_min:
            copies.append((idx, c.age < hold_until, can_lose))
    return Options(tuple(faults), tuple(found), tuple(copies), state.losses_left)


def choices(scenario: Scenario, state: State) -> list[Choice]:
    """All environment choices, in the documented order (spec/model.md section 4.2).

    Items vary like an odometer, the last copy fastest; each fault is first not injected, then
    injected; each search first ends, then goes on; each copy is first delivered, then held,
    then lost. Forced items have one option. At most ``losses_left`` copies are lost.
    """
    return list(iter_choices(scenario, state))


def iter_choices(
    scenario: Scenario,
    state: State,
    may_deliver: Callable[[Copy], bool] | None = None,
    lose_late: bool = False,
) -> Iterator[Choice]:
    """``choices`` one at a time, so a search that needs only the first few (the oracle's,
    depth first) never builds the whole product. ``may_deliver`` and ``lose_late`` are the
    oracle's pruning (:func:`_copy_options`): without them, every choice."""
    if is_terminal(state):
        return
    opts = options(scenario, state)
    fault_opts = [((f,),) if forced else ((), (f,)) for f, forced in opts.faults]
    found_opts = [((i,),) if forced else ((i,), ()) for i, forced in opts.found]
    copy_opts = _copy_options(state, opts, may_deliver, lose_late)
    for fs in itertools.product(*fault_opts):
        faults = tuple(f for part in fs for f in part)
        for gs in itertools.product(*found_opts):
            found = tuple(i for part in gs for i in part)
            for deliver, lose in _copy_combinations(copy_opts, opts.losses_left):
                yield new_choice(faults, found, deliver, lose)


def _copy_options(
    state: State, opts: Options, may_deliver: Callable[[Copy], bool] | None, lose_late: bool
) -> CopyOptions:
    """Each copy item's options: delivered, held if it may be held, lost if it may be lost.

    The oracle's pruning seam (spec/conformance.md section 2). ``may_deliver`` refuses the
    delivery of copies a log rules out; ``lose_late`` drops the loss of a copy that could
    still be held (a loss the log cannot tell from a later one). Each leaves out, in the same
    order, the choices it rules out without generating them: the oracle's search pays one call
    of ``may_deliver`` per copy item instead of a ``step`` per choice it would refuse. Without
    them (the simulator, the explorer) they cost one test per copy item."""
    copy_opts: CopyOptions = []
    for idx, can_hold, can_lose in opts.copies:
        o: list[tuple[int, int]] = []
        if may_deliver is None or may_deliver(state.channel[idx]):
            o.append((idx, DELIVER))
        if can_hold:
            o.append((idx, HOLD))
        if can_lose and not (lose_late and can_hold):
            o.append((idx, LOSE))
        copy_opts.append(o)
    return copy_opts


def _copy_combinations(
    copy_opts: CopyOptions, budget: int
) -> Iterator[tuple[tuple[int, ...], tuple[int, ...]]]:
    """(deliver, lose) of every combination of copy options with at most ``budget`` losses,
    in odometer order (the last copy fastest): the order of ``itertools.product`` with the
    over-budget combinations left out, but never generated, so a state with many copies in
    flight and a small budget costs what it has, not 3**copies."""
    # A copy's options end with its loss when it may be lost (an option list may be empty).
    if sum(1 for o in copy_opts if o and o[-1][1] == LOSE) <= budget:
        # No combination is over budget: the product itself, which halves what a choice
        # costs on the bench's rungs (every yield of the recursion climbs a generator per copy).
        for combo in itertools.product(*copy_opts):
            yield (
                tuple([idx for idx, what in combo if what == DELIVER]),
                tuple([idx for idx, what in combo if what == LOSE]),
            )
        return
    picks: list[tuple[int, int]] = []

    def extend(k: int, losses: int) -> Iterator[tuple[tuple[int, ...], tuple[int, ...]]]:
        if k == len(copy_opts):
            yield (
                tuple(idx for idx, what in picks if what == DELIVER),
                tuple(idx for idx, what in picks if what == LOSE),
            )
            return
        for idx, what in copy_opts[k]:
            if what == LOSE and losses == budget:
                continue
            picks.append((idx, what))
            yield from extend(k + 1, losses + (what == LOSE))
            picks.pop()

    yield from extend(0, 0)
