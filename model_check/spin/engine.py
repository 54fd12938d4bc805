"""SPIN as the second engine (spec/spin.md section 3): the Engine protocol of
model_check.engine, over the Promela twin.

One scenario is one build (the twin, ``spin -a``, two verifiers) and several runs of pan:

- safety (a verifier built with -DSAFETY -DNOCLAIM): every invariant and step property is an
  assertion judged at tick boundaries, and deadlock (a state that is not terminal with no
  successor) is pan's invalid end state. pan stops at the first error; its trail comes back
  through the reference (``trail.follow``), that check is switched off (HA_CHECK) and pan
  runs again, until a run finds nothing. That run's counts are the graph's: ``stored - 1``
  states (pan also stores the state before the initial atomic block) and
  ``stored + matched - 2`` transitions, the Python explorer's ``transitions``.
- the witness (priority-preemption-possible): a run that asserts it never happens, so that
  its "violation" is the witness.
- liveness (the verifier with the never claim, ``-a``): an acceptance cycle is a lasso that
  breaks one property; it is replayed through the reference, confirmed there with the
  catalogue's own predicates, and that property switched off for the next run.
- vacuity (spec/checking.md section 2.3): for the properties that hold, runs that assert
  their triggers absent (``TRIGGERS``), one switched off as pan shows it happens, until a
  run finds none: what is left never happens.

A verdict is ``holds`` only from a run that explored everything it judges: a run cut by a
bound (--max-memory as MEMLIM, --max-seconds, --max-depth as pan's -m) makes it ``unknown``.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from model_check.engine import (
    Bounds,
    Findings,
    Progress,
    Reach,
    Snapshot,
    Stats,
    Status,
    Times,
    Verdict,
    limit,
    unknown,
)
from model_check.properties import Property
from model_check.spin.generate import ABLE_RUNS, CHECKS, TRIGGERS
from model_check.spin.run import Build, PanRun, SpinFailed, replay, run_pan, tools
from model_check.spin.trail import Followed, TwinMismatch, follow
from reference.errors import InputError
from reference.model import IDLE, is_terminal
from reference.scenario import Scenario

WITNESS = CHECKS["priority-preemption-possible"]
STORAGE = {"exhaustive": ["-DNOREDUCE", "-DCOLLAPSE"], "bitstate": ["-DNOREDUCE", "-DBITSTATE"]}
"""Every verifier: no partial-order reduction (the twin's remote references rule it out, and
with one tick per atomic block it would reduce nothing), and either COLLAPSE, pan's
exhaustive compression, which stores each distinct robot record, world and channel once, or
BITSTATE (supertrace): a few bits per state in a table of 2**BITSTATE_BITS, which can miss
states, so that what it does not find is never ``holds`` (spec/spin.md section 3)."""


def safety_flags(storage: str) -> list[str]:
    """The safety verifier's: no never claim, no cycle detection."""
    return ["-DSAFETY", "-DNOCLAIM", *STORAGE[storage]]


SAFETY = safety_flags("exhaustive")
BITSTATE_BITS = 33  # a table of 1 GiB
SAFETY_KINDS = ("invariant", "step")
LIVE_KINDS = ("eventually", "leads-to", "recurrence")
DEPTHS = (1_000_000, 10_000_000)
"""pan's -m without --max-depth, tried in turn: its stack takes about 50 bytes a step, all of
it at start. A search deeper than the last is cut: truncated, and its verdicts unknown."""
HASH_BITS = 24
"""pan's -w: 2**24 slots (128 MiB, allocated at start), chained, so that more states only
slow the search down."""


class SpinBoundError(InputError):
    """A bound pan has no counterpart for (exit 2)."""


NO_MAX_STATES = SpinBoundError(
    "--max-states: pan has no bound on states; with --engine spin bound the search with"
    " --max-memory, --max-seconds or --max-depth"
)


class SpinEngine:
    """The Promela twin of the scenario, searched by SPIN's pan (exhaustive storage)."""

    name = "spin"

    def __init__(
        self, optimise: str = "-O2", hash_bits: int = HASH_BITS, storage: str = "exhaustive"
    ) -> None:
        self.optimise = optimise  # the C compiler's: -O0 compiles in a third of the time
        self.hash_bits = hash_bits
        self.storage = storage

    def run(
        self,
        scenario: Scenario,
        properties: Sequence[Property],
        bounds: Bounds,
        progress: Progress | None = None,
    ) -> Findings:
        if bounds.max_states is not None:
            raise NO_MAX_STATES
        chain = tools()
        with tempfile.TemporaryDirectory(prefix="help-alliance-spin-") as folder:
            build = Build(scenario, Path(folder), chain, self.optimise)
            bits = BITSTATE_BITS if self.storage == "bitstate" else self.hash_bits
            return _Search(scenario, properties, bounds, build, bits, progress, self.storage).run()


class _Search:
    def __init__(
        self,
        scenario: Scenario,
        properties: Sequence[Property],
        bounds: Bounds,
        build: Build,
        hash_bits: int,
        progress: Progress | None,
        storage: str,
    ) -> None:
        self.scenario = scenario
        self.hash_bits = hash_bits
        self.progress = progress
        self.properties = properties
        self.bounds = bounds
        self.build = build
        self.started = time.monotonic()
        self.memory = [] if bounds.max_memory_mib is None else [f"-DMEMLIM={bounds.max_memory_mib}"]
        if bounds.max_depth is None:
            self.depths = list(DEPTHS)
        else:
            # pan's depth counts steps, several per tick: at least N ticks fit
            self.depths = [1 + bounds.max_depth * build.twin.steps]
        self.found: dict[str, Verdict] = {}
        self.concerned = True  # some run ends where the liveness assumption holds
        self.stopped: dict[str, str | None] = {}  # per property: the bound of the run judging it
        self.storage = storage

    def _left(self) -> float | None:
        if self.bounds.max_seconds is None:
            return None
        return max(0.0, self.bounds.max_seconds - (time.monotonic() - self.started))

    def _watch(self, states: int, transitions: int, depth: int, memory: float) -> None:
        if self.progress is not None:
            seconds = time.monotonic() - self.started
            self.progress(Snapshot(Stats(states, transitions, depth, seconds, memory)))

    def _pan(self, verifier: Path, args: list[str], checks: int) -> PanRun:
        """A run of ``verifier``; one cut by the depth of pan's stack again with a deeper
        stack, while there is one."""
        while True:
            common = [f"-m{self.depths[0]}", "-n", "-c1", f"-w{self.hash_bits}"]
            result = run_pan(verifier, [*common, *args], checks, self._left(), watch=self._watch)
            if not result.truncated or len(self.depths) == 1:
                return result
            self.depths.pop(0)

    def run(self) -> Findings:
        sc = self.scenario
        active = [p for p in self.properties if p.applies(sc)]
        witness = next((p for p in active if p.kind == "witness"), None)
        live = [p for p in active if p.kind in LIVE_KINDS]
        graph = self._safety(active, witness is not None or bool(live))
        states = max(0, graph.stored - 1)
        # A graph cut by a bound (or Ctrl-C) leaves the other runs nothing to decide in time.
        if witness is not None and graph.stopped is None:
            self._witness(witness, states)
        if live and graph.stopped is None:
            self._liveness(live)
        judged = {p.name: self.stopped.get(p.name, graph.stopped) for p in self.properties}
        if self.storage == "bitstate":
            factor = f"bitstate: not exhaustive, hash factor {graph.hash_factor:.0f}"
            judged = {name: stopped or factor for name, stopped in judged.items()}
        holding = [
            p
            for p in active
            if p.name not in self.found and judged[p.name] is None and p.vacuity is not None
        ]
        vacuous, undecided = self._vacuity(holding) if holding else ({}, None)
        verdicts = []
        for p in self.properties:
            stopped = judged[p.name]
            if not p.applies(sc):
                verdicts.append(Verdict(p, Status.NOT_APPLICABLE, p.not_applicable(sc)))
            elif p.name in self.found:
                verdicts.append(self.found[p.name])
            elif stopped is None and p.assumed is not None and not self.concerned:
                detail = p.no_run_assumed(sc, states)
                verdicts.append(Verdict(p, Status.NOT_APPLICABLE, detail))
            elif stopped is None:
                detail = f"exhaustive, {states} states"
                if undecided is not None and p in holding and p.name not in vacuous:
                    detail += f"; vacuity not decided ({undecided})"
                verdicts.append(Verdict(p, Status.HOLDS, detail, vacuous=vacuous.get(p.name)))
            else:
                reach = Reach(stopped, limit(self.bounds, stopped), states)
                verdicts.append(unknown(p, reach))
        stats = Stats(
            states,
            max(0, graph.stored + graph.matched - 2),
            graph.depth,
            time.monotonic() - self.started,
            graph.memory_mib,
        )
        cut = [s for s in (graph.stopped, *self.stopped.values()) if s is not None]
        if self.storage == "bitstate":
            cut.append("bitstate")
        spin_times = Times(reason="not computed by the spin engine")
        return Findings("spin", tuple(verdicts), stats, cut[0] if cut else None, spin_times)

    def _safety_verifier(self) -> Path:
        return self.build.verifier([*safety_flags(self.storage), *self.memory])

    def _safety(self, active: list[Property], more: bool) -> PanRun:
        """Runs of the safety verifier until one finds nothing: the graph's run. Once every
        safety property is violated and ``more`` (other runs) does not need the graph's
        counts, the last run stands, ``decided``, as the Python explorer stops."""
        verifier = self._safety_verifier()
        checks = {CHECKS[p.name]: p for p in active if p.kind in SAFETY_KINDS}
        deadlock = next((p for p in active if p.kind == "deadlock"), None)
        while True:
            mask = sum(1 << n for n in checks)
            result = self._pan(verifier, [] if deadlock is not None else ["-E"], mask)
            if result.assertion is not None:
                if result.assertion not in checks:
                    raise SpinFailed(f"pan reported check {result.assertion}, not asked for")
                prop = checks.pop(result.assertion)
                lasso = follow(self.scenario, replay(verifier, mask).lines).lasso
                what = "state" if prop.kind == "invariant" else "step"
                detail = f"{what} {len(lasso.stem)} breaks it"
                self.found[prop.name] = Verdict(prop, Status.VIOLATED, detail, lasso)
            elif result.invalid_end and deadlock is not None:
                lasso = follow(self.scenario, replay(verifier, mask).lines).lasso
                detail = f"state {len(lasso.stem)} has no successor"
                self.found[deadlock.name] = Verdict(deadlock, Status.VIOLATED, detail, lasso)
                deadlock = None
            else:
                return result
            if not checks and deadlock is None and not more:
                return dataclasses.replace(result, decided=True)

    def _witness(self, prop: Property, states: int) -> None:
        verifier = self._safety_verifier()
        result = self._pan(verifier, ["-E"], 1 << WITNESS)
        self.stopped[prop.name] = result.stopped
        if result.assertion == WITNESS:
            steps = len(follow(self.scenario, replay(verifier, 1 << WITNESS).lines).lasso.stem)
            self.found[prop.name] = Verdict(prop, Status.HOLDS, f"witness: step {steps}")
            self.stopped[prop.name] = None
        elif result.stopped is None:
            detail = f"no reachable step is a witness ({states} states)"
            self.found[prop.name] = Verdict(prop, Status.NO_WITNESS, detail)

    def _vacuity(self, holding: list[Property]) -> tuple[dict[str, str], str | None]:
        """Which of ``holding`` (properties that hold) hold vacuously, with what never
        happened, and the bound that cut the runs short, if one did (then those whose
        trigger was not seen are undecided, not vacuous)."""
        sc = self.scenario
        vacuous: dict[str, str] = {}
        pending: dict[int, Property] = {}
        for p in holding:
            assert p.vacuity is not None
            if not p.vacuity.scenario(sc):
                vacuous[p.name] = p.vacuity.never
            elif p.vacuity.state is not None or p.vacuity.step is not None:
                pending[TRIGGERS[p.name]] = p
        verifier = self._safety_verifier()
        while pending:
            result = self._pan(verifier, ["-E"], sum(1 << n for n in pending))
            if result.assertion is not None:
                if result.assertion not in pending:
                    raise SpinFailed(f"pan reported check {result.assertion}, not asked for")
                del pending[result.assertion]  # it happens
            elif result.stopped is not None:
                return vacuous, result.stopped
            else:
                for p in pending.values():
                    assert p.vacuity is not None
                    vacuous[p.name] = p.vacuity.never
                break
        return vacuous, None

    def _liveness(self, live: list[Property]) -> None:
        """Runs of the verifier with the never claim (-a) until one finds no lasso."""
        verifier = self.build.verifier([*STORAGE[self.storage], *self.memory])
        checks = {CHECKS[p.name]: p for p in live if p.name not in self.found}
        while checks:
            mask = sum(1 << n for n in checks)
            result = self._pan(verifier, ["-a"], mask)
            for p in checks.values():
                self.stopped[p.name] = result.stopped
            if not result.acceptance:
                break
            shown = replay(verifier, mask)
            if shown.claim_line not in self.build.twin.accepting:
                raise SpinFailed(f"an acceptance cycle ending on line {shown.claim_line}")
            name, instance = self.build.twin.accepting[shown.claim_line]
            prop = next(p for p in checks.values() if p.name == name)
            followed = follow(self.scenario, shown.lines, cycle=True)
            _confirm(self.scenario, prop, instance, followed)
            detail = prop.lasso_detail(self.scenario, instance, followed.lasso.loop is not None)
            self.found[name] = Verdict(prop, Status.VIOLATED, detail, followed.lasso)
            self.stopped[name] = None
            del checks[CHECKS[name]]
        assuming = [p for p in checks.values() if p.assumed is not None]
        if assuming and not any(self.stopped[p.name] for p in assuming):
            # No run breaks them: does any run end where their assumption holds at all?
            result = self._pan(verifier, ["-a"], 1 << ABLE_RUNS)
            self.concerned = result.acceptance  # found: pan stops there, and is done
            for p in assuming:
                self.stopped[p.name] = None if result.acceptance else result.stopped


def _confirm(scenario: Scenario, prop: Property, instance: int, run: Followed) -> None:
    """The lasso breaks ``prop`` in the reference too, judged by the catalogue's own
    predicates: else the claim and the catalogue disagree (a twin mismatch)."""
    states, loop = run.states, run.lasso.loop
    cycle = states[loop:] if loop is not None else states[-1:]
    if prop.kind == "recurrence":
        held = {s.robots[instance].behaviour for s in cycle}
        breaks = loop is not None and held != {IDLE} and len(held) == 1
        breaks = breaks and not any(is_terminal(s) for s in cycle)
    else:
        assert prop.goal is not None
        goals = [prop.goal(scenario, s)[instance] for s in states]
        if prop.trigger is None:
            breaks = not any(goals)
        else:
            trigger = prop.trigger
            breaks = any(
                trigger(scenario, s)[instance] and not any(goals[k:]) for k, s in enumerate(states)
            )
        breaks = breaks and (loop is not None or is_terminal(states[-1]))
        assumed = prop.assumed
        breaks = breaks and (assumed is None or all(assumed(scenario, s) for s in cycle))
    if not breaks:
        raise TwinMismatch(
            f"the lasso pan found for {prop.name} ({prop.instances(scenario)[instance]}) does"
            " not break it in the reference"
        )
