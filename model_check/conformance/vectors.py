"""The conformance vectors of ``traces/conformance/`` (its README.md; spec/conformance.md 5).

For each standard scenario: logs the model's simulator wrote, in full and in partial
observation, that must conform; and logs of realistic implementation bugs that must diverge,
each at the tick where the bug first shows. The expected verdicts are worked out here from how
each log was made, never by asking the oracle, so the test that runs the oracle on every
vector can fail:

- a simulator log of the model is a run of the model: it conforms, whatever it leaves out;
- a bug made by a mutant of the rules (``reference.model.MUTANTS``) shows at the first tick
  where the mutant's run does something the model, given the same environment choice in the
  same state, does not (the log shows every choice, so no other run explains it);
- a bug made by editing a log shows at the edited tick.

``python -m model_check.conformance.vectors [FOLDER]`` writes them (default
``traces/conformance``); the same code writes the same bytes.
"""

from __future__ import annotations

import dataclasses
import sys
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

from model_check.standard import ROOT, SCENARIOS, SEEDS, TRACES
from reference.formats.event_log import COMPLETABLE, dumps, log_lines
from reference.io import write_text
from reference.model import ACCEPT, REQUEST, Choice, Message, State, initial, step
from reference.observe import Event, observe
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario
from reference.simulate import run

FOLDER = TRACES / "conformance"
WIDE = {"four-robots-two-heavy-lossy"}
"""Scenarios whose runs the oracle cannot search without the receptions (four robots, each
copy's delay and loss unknown: over a million model steps by tick 9, and no answer in ten
minutes). Their partial vectors keep the receptions: they leave out the search ends, one tick,
or all but the messages. The other lossy scenarios' gap is two ticks, the rest's four."""
BUG_SEEDS = range(1, 21)
"""Seeds tried, in order, until a bug shows; the first that shows it is used."""


class Simulated(NamedTuple):
    """A simulated run: per tick its events (motivations included); the states (state ``t``
    after tick ``t``) and choices; for a mutant, the first tick at which the mutant does
    what the model, in the same state under the same choice, does not."""

    events: list[tuple[int, list[Event]]]
    states: list[State]
    choices: list[Choice]
    first_difference: int | None

    @property
    def end(self) -> int:
        return len(self.choices)


class Vector(NamedTuple):
    name: str  # file name without the folder
    scenario: str  # scenario file, repository-relative
    verdict: str  # "conforms" or "diverges"
    tick: int | None  # the tick of the first divergence
    made: str  # how the log was made, one sentence
    text: str  # the log


def simulate(scenario: Scenario, seed: int) -> Simulated:
    """One simulated run. For a mutant, ``first_difference`` is set only when it is clean:
    up to that tick the mutant's states are the model's, and at that tick their observed
    events differ. A mutant whose state leaves the model's unseen first gives None."""
    model = dataclasses.replace(scenario, mutant="")
    events: list[tuple[int, list[Event]]] = []
    states = [initial(scenario)]
    taken: list[Choice] = []
    first: int | None = None
    tracking = bool(scenario.mutant)
    for tick in run(scenario, seed, scenario.simulation.ticks):
        before = states[-1]
        seen = observe(scenario, before, tick.choice, tick.state, tick.sent, motivation=True)
        if tracking:
            sent: list[Message] = []
            after = step(model, before, tick.choice, sent=sent)
            if after != tick.state:
                tracking = False
                if _contradicts(seen, observe(model, before, tick.choice, after, sent), after):
                    first = tick.tick
        events.append((tick.tick, seen))
        states.append(tick.state)
        taken.append(tick.choice)
    return Simulated(events, states, taken, first)


def _contradicts(logged: list[Event], model: list[Event], after: State) -> bool:
    """Whether a tick logged with every kind complete (``logged``, with motivations) says
    what the model's step (its events ``model``, its state ``after``) does not: the events
    differ, or a logged motivation is not the model's (spec/conformance.md section 2)."""
    facts = Counter(e for e in logged if e.kind != "motivation")
    if facts != Counter(e for e in model if e.kind != "motivation"):
        return True
    return any(
        not after.alive[e.robot] or after.robots[e.robot].m[e.slot] != e.value
        for e in logged
        if e.kind == "motivation"
    )


def _text(
    scenario: Scenario,
    events: list[tuple[int, list[Event]]],
    end: int,
    source: str,
    complete: tuple[str, ...] = COMPLETABLE,
    gaps: tuple[tuple[int, int], ...] = (),
) -> str:
    return "".join(log_lines(scenario, events, end, complete, gaps, source))


def _keep(
    events: list[tuple[int, list[Event]]], keep: Callable[[int, Event], bool]
) -> list[tuple[int, list[Event]]]:
    return [(t, [e for e in evs if keep(t, e)]) for t, evs in events]


# --- log edits: bugs a mutant of the rules cannot make ---------------------------------------
Edit = tuple[list[tuple[int, list[Event]]], int]
"""An edited log's events and the tick at which it must diverge."""


def _without(
    events: list[tuple[int, list[Event]]], t: int, e: Event
) -> list[tuple[int, list[Event]]]:
    out = list(events)
    evs = list(out[t - 1][1])
    evs.remove(e)
    out[t - 1] = (t, evs)
    return out


def _received_in_sending_tick(r: Simulated) -> Edit | None:
    """A zero-latency shortcut: a copy shown received in the tick of its broadcast. The first
    reception whose message was broadcast the tick before and had no older copy in flight to
    that receiver: no run of the model delivers it that early (D21)."""
    for t, evs in r.events:
        if t < 2:
            continue
        for e in evs:
            if e.kind != "receive" or e.msg is None:
                continue
            older = any(c.receiver == e.robot and c.msg == e.msg for c in r.states[t - 2].channel)
            broadcast = any(x.kind == "send" and x.msg == e.msg for x in r.events[t - 2][1])
            if broadcast and not older:
                out = _without(r.events, t, e)
                out[t - 2] = (t - 1, [*out[t - 2][1], e])
                return out, t - 1
    return None


def _acted_on_lost(scenario: Scenario, r: Simulated) -> Edit | None:
    """A robot acts on a copy the channel lost: a reception of a request or an acceptance is
    left out (the implementation's channel dropped it) while the robot goes on as if it had
    heard it. The first such reception without which the model's robots behave otherwise in
    that very tick (whether the copy is then held or lost), so no run explains the tick."""
    for t in range(1, r.end + 1):
        before, choice = r.states[t - 1], r.choices[t - 1]
        for idx in choice.deliver:
            c = before.channel[idx]
            if c.msg.kind not in (REQUEST, ACCEPT):
                continue
            e = Event("receive", c.receiver, c.msg)
            alt = choice._replace(deliver=tuple(i for i in choice.deliver if i != idx))
            sent: list[Message] = []
            after = step(scenario, before, alt, sent=sent)
            edited = _without(r.events, t, e)
            if _contradicts(edited[t - 1][1], observe(scenario, before, alt, after, sent), after):
                return edited, t
    return None


def vectors() -> list[Vector]:
    """Every conformance vector, in a fixed order."""
    out: list[Vector] = []
    for path in sorted(SCENARIOS.glob("*.yaml")):
        scenario = load_scenario(path)
        rel = path.relative_to(ROOT).as_posix()
        name = scenario.name
        full: dict[int, Simulated] = {}
        for seed in SEEDS:
            r = full[seed] = simulate(scenario, seed)
            out.append(
                Vector(
                    f"{name}.seed{seed}.full.jsonl",
                    rel,
                    "conforms",
                    None,
                    f"the model's simulator, seed {seed}, every kind complete with motivations",
                    _text(scenario, r.events, r.end, f"help-alliance simulate, seed {seed}"),
                )
            )
        r = full[1]
        hidden = "found" if name in WIDE else "receive"
        what = "search ends" if name in WIDE else "receptions"

        def shown(t: int, e: Event, hidden: str = hidden) -> bool:
            return e.kind not in (hidden, "motivation")

        out.append(
            Vector(
                f"{name}.seed1.no-{hidden}.jsonl",
                rel,
                "conforms",
                None,
                f"seed 1 with no {what} and no motivations logged: they are searched",
                _text(
                    scenario,
                    _keep(r.events, shown),
                    r.end,
                    f"help-alliance simulate, seed 1, {what} left out",
                    tuple(k for k in COMPLETABLE if k != hidden),
                ),
            )
        )
        r = full[2]
        lossy = scenario.channel.loss_budget > 0
        gap = (3, 3 if name in WIDE else 4 if lossy else min(6, max(3, r.end)))

        def unobserved(t: int, e: Event, gap: tuple[int, int] = gap) -> bool:
            return not gap[0] <= t <= gap[1]

        out.append(
            Vector(
                f"{name}.seed2.gap.jsonl",
                rel,
                "conforms",
                None,
                f"seed 2 with ticks {gap[0]}-{gap[1]} not observed at all",
                _text(
                    scenario,
                    _keep(r.events, unobserved),
                    r.end,
                    f"help-alliance simulate, seed 2, ticks {gap[0]}-{gap[1]} lost",
                    COMPLETABLE,
                    (gap,),
                ),
            )
        )
        r = full[3]
        kept = ("send", "receive") if name in WIDE else ("send",)
        said = "broadcasts and receptions" if name in WIDE else "broadcasts"

        def messages(t: int, e: Event, kept: tuple[str, ...] = kept) -> bool:
            return e.kind in (*kept, "moved")

        out.append(
            Vector(
                f"{name}.seed3.{'messages' if name in WIDE else 'sends'}-only.jsonl",
                rel,
                "conforms",
                None,
                f"seed 3 with only the {said} logged (complete) and the boxes' moves (partly)",
                _text(
                    scenario,
                    _keep(r.events, messages),
                    r.end,
                    f"help-alliance simulate, seed 3, {said} only",
                    kept,
                ),
            )
        )
        out.extend(_bugs(scenario, rel))
    return out


BUG_MUTANTS = (
    ("wrong-factor", "no-help-boost", "the (1 + Help_Request) factor of equation (1) left out"),
    ("missing-reset", "no-impatience-reset", "the impatience reset after an acceptance left out"),
    ("two-helpers", "no-arbitration", "the requester starts every acceptor, not the one it chose"),
    ("never-rebroadcast", "single-help-request", "the help request sent once, never again"),
)


def _bugs(scenario: Scenario, rel: str) -> list[Vector]:
    out = []
    name = scenario.name
    for bug, mutant, what in BUG_MUTANTS:
        variant = dataclasses.replace(scenario, mutant=mutant)
        for seed in BUG_SEEDS:
            r = simulate(variant, seed)
            if r.first_difference is not None:
                out.append(
                    Vector(
                        f"{name}.{bug}.jsonl",
                        rel,
                        "diverges",
                        r.first_difference,
                        f"{what}: the simulator with mutant {mutant}, seed {seed}",
                        _text(
                            variant, r.events, r.end, f"bug {bug} (mutant {mutant}), seed {seed}"
                        ),
                    )
                )
                break
    base = simulate(scenario, 1)
    edits = (
        (
            "out-of-order",
            "a copy shown received in the tick it was broadcast (zero latency)",
            _received_in_sending_tick(base),
        ),
        (
            "acted-on-lost",
            "a reception left out (lost) while the robot acts on the message",
            _acted_on_lost(scenario, base) if scenario.channel.loss_budget else None,
        ),
    )
    for bug, what, edited in edits:
        if edited is None:
            continue
        events, tick = edited
        out.append(
            Vector(
                f"{name}.{bug}.jsonl",
                rel,
                "diverges",
                tick,
                f"{what}: seed 1, edited",
                _text(scenario, events, base.end, f"bug {bug}, seed 1"),
            )
        )
    return out


def manifest(vs: list[Vector]) -> str:
    rows: list[dict[str, Any]] = [
        {
            "log": v.name,
            "scenario": v.scenario,
            "verdict": v.verdict,
            "tick": v.tick,
            "made": v.made,
        }
        for v in vs
    ]
    return "".join(dumps(row) for row in rows)


def write(folder: Path = FOLDER) -> list[Vector]:
    folder.mkdir(parents=True, exist_ok=True)
    vs = vectors()
    for v in vs:
        write_text(folder / v.name, v.text)
    write_text(folder / "expected.jsonl", manifest(vs))
    return vs


def main(argv: list[str]) -> int:
    folder = Path(argv[0]) if argv else FOLDER
    vs = write(folder)
    print(f"{len(vs)} vectors in {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
