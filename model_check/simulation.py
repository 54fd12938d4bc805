"""Random simulation as a mode of checking: ``check --simulate N`` (spec/checking.md section 8).

A scenario too big to exhaust can still be run: N random runs of at most D ticks, each drawn
by the simulator (``reference.simulate``, run ``r`` with seed ``S + r - 1``, so that run is
``simulate --seed S+r-1 --ticks D`` too), judged by the same predicates as the explorer
(``model_check.properties``): every invariant on every state, every step property and witness
on every step, deadlock freedom on every state; a liveness property only on a run that is
whole, one that closes a lasso (a state met again: every cycle is fair, section 3.2) or ends
in a terminal state. A violation is a run, as choice indices, written and replayed as the
explorer's are. No violation is never ``holds``: it is ``no violation`` in so many runs.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from model_check.engine import (
    PROGRESS_SECONDS,
    SAFETY_KINDS,
    Bounds,
    Findings,
    Lasso,
    Progress,
    Reach,
    Runs,
    Snapshot,
    Stats,
    Status,
    Times,
    Verdict,
    limit,
    rss_mib,
)
from model_check.properties import Kind, Property
from reference.model import Choice, State, initial, is_terminal, iter_choices
from reference.scenario import Scenario
from reference.simulate import run as simulate


class SimulationEngine:
    """Random runs through the properties; an :class:`~model_check.engine.Engine`."""

    name = "simulate"

    def __init__(self, runs: int, depth: int | None, seed: int) -> None:
        self.runs, self.depth, self.seed = runs, depth, seed

    def run(
        self,
        scenario: Scenario,
        properties: Sequence[Property],
        bounds: Bounds,
        progress: Progress | None = None,
    ) -> Findings:
        plan = Runs(self.runs, self.depth or scenario.simulation.ticks, self.seed)
        return _Simulation(scenario, properties, plan, bounds, progress).findings()


class _Simulation:
    def __init__(
        self,
        scenario: Scenario,
        props: Sequence[Property],
        plan: Runs,
        bounds: Bounds,
        progress: Progress | None,
    ) -> None:
        self.sc, self.props, self.plan, self.bounds = scenario, props, plan, bounds
        self.progress = progress
        active = [p for p in props if p.applies(scenario)]
        self.safety = [p for p in active if p.kind in SAFETY_KINDS]
        self.witnesses = [p for p in active if p.kind == Kind.WITNESS]
        self.lives = [p for p in active if p.goal is not None or p.persists is not None]
        self.found: dict[str, Verdict] = {}
        self.judged: dict[str, set[int]] = {p.name: set() for p in self.lives}  # whole runs
        self.states = self.transitions = self.longest = 0
        self.lassos = self.ended = 0
        self.started = time.monotonic()
        self.next_report = self.started + PROGRESS_SECONDS
        self.peak = rss_mib()

    def findings(self) -> Findings:
        done, stopped = 0, None
        try:
            for r in range(self.plan.asked):
                stopped = self._bound()
                if stopped is None and self._decided():
                    stopped = "decided"
                if stopped is not None:
                    break
                self._one(r + 1)
                done += 1
        except KeyboardInterrupt:
            stopped = "interrupted"
        seconds = time.monotonic() - self.started
        self.peak = max(self.peak, rss_mib())
        stats = Stats(self.states, self.transitions, self.longest, seconds, self.peak)
        plan = Runs(self.plan.asked, self.plan.depth, self.plan.seed, done, self.lassos, self.ended)
        verdicts = tuple(self._verdict(p, plan, stopped) for p in self.props)
        return Findings(
            SimulationEngine.name,
            verdicts,
            stats,
            stopped,
            Times(reason="not computed from random runs"),
            plan,
        )

    def _bound(self) -> str | None:
        b = self.bounds
        if b.max_seconds is not None and time.monotonic() - self.started >= b.max_seconds:
            return "max-seconds"
        return None

    def _decided(self) -> bool:
        """Every property asked is violated or witnessed: more runs can change nothing."""
        return all(p.name in self.found for p in (*self.safety, *self.witnesses, *self.lives))

    def _one(self, r: int) -> None:
        """Run ``r``: judge each state and step as it comes, each lasso as it closes."""
        sc = self.sc
        seed = self.plan.seed + r - 1
        where = f"run {r}, seed {seed}"
        states: list[State] = [initial(sc)]
        steps: list[Choice] = []
        first = {states[0]: 0}  # each state's first place in the run
        labels: dict[str, list[Label]] = {p.name: [] for p in self.lives}
        self._state(states, steps, labels, where, True)
        closed = False
        for tick in simulate(sc, seed, self.plan.depth):
            before = states[-1]
            states.append(tick.state)
            steps.append(tick.choice)
            self.transitions += 1
            for p in self.safety + self.witnesses:
                if p.name in self.found or p.step is None:
                    continue
                holds = p.step(sc, before, tick.choice, tick.state)
                if holds if p.kind == Kind.WITNESS else not holds:
                    self._found(p, states, steps, [], where)
            back = first.setdefault(tick.state, len(states) - 1)
            self._state(states, steps, labels, where, back == len(states) - 1)
            if back < len(states) - 1:  # a lasso: the run from ``back`` on repeats forever
                closed = True
                self._lasso(r, states, steps, labels, back, where)
            self._report(r)
        self.longest = max(self.longest, len(steps))
        if is_terminal(states[-1]):
            self.ended += 1
            self._lasso(r, states, steps, labels, None, where)
        self.lassos += closed

    def _state(
        self,
        states: list[State],
        steps: list[Choice],
        labels: dict[str, list[Label]],
        where: str,
        new: bool,
    ) -> None:
        """Judge the run's last state (a state met before in the run is judged already)."""
        sc, s = self.sc, states[-1]
        self.states += 1
        for p in self.safety:
            if p.name in self.found or not new:
                continue
            if p.kind == Kind.DEADLOCK:
                broken = not is_terminal(s) and next(iter_choices(sc, s), None) is None
            else:
                broken = p.state is not None and not p.state(sc, s)
            if broken:
                self._found(p, states, steps, [], where)
        for p in self.lives:
            labels[p.name].append(_label(sc, p, s))

    def _lasso(
        self,
        r: int,
        states: list[State],
        steps: list[Choice],
        labels: dict[str, list[Label]],
        back: int | None,
        where: str,
    ) -> None:
        """Judge every liveness property on the whole run: ``states[:-1]`` then the step back
        to ``states[back]`` forever, or (``back`` None) ``states`` ending in a terminal state."""
        n = len(states) - 1 if back is not None else len(states)
        start = back if back is not None else n - 1  # where the run stays forever
        for p in self.lives:
            if p.name in self.found:
                continue
            if p.assumed is not None and not p.assumed(self.sc, states[start]):
                continue  # a run that ends where the assumption fails does not count
            self.judged[p.name].add(r)
            rows = labels[p.name][:n]
            for x in range(len(rows[0][0])):
                if _breaks(p, rows, start, x, back is not None):
                    stem, cycle = steps[:start], steps[start:] if back is not None else []
                    detail = p.lasso_detail(self.sc, x, back is not None)
                    self._found(p, states, stem, cycle, where, detail)
                    break

    def _found(
        self,
        p: Property,
        states: list[State],
        stem: list[Choice],
        cycle: list[Choice],
        where: str,
        detail: str | None = None,
    ) -> None:
        """``p`` is decided by this run: a violation (a witness, for a witness property),
        its run as choice indices, as the explorer gives it."""
        if detail is None:
            k = len(stem)
            detail = (
                f"witness: step {k}"
                if p.kind == Kind.WITNESS
                else f"step {k} breaks it"
                if p.kind == Kind.STEP
                else f"state {k} has no successor"
                if p.kind == Kind.DEADLOCK
                else f"state {k} breaks it"
            )
        if p.kind == Kind.WITNESS:  # one step proves it; its run is not kept
            self.found[p.name] = Verdict(p, Status.HOLDS, f"{detail} ({where})")
            return
        path = _indices(self.sc, states, [*stem, *cycle])
        lasso = Lasso(path[: len(stem)], path[len(stem) :])
        self.found[p.name] = Verdict(p, Status.VIOLATED, f"{detail} ({where})", lasso)

    def _verdict(self, p: Property, plan: Runs, stopped: str | None) -> Verdict:
        if not p.applies(self.sc):
            return Verdict(p, Status.NOT_APPLICABLE, p.not_applicable(self.sc))
        if p.name in self.found:
            return self.found[p.name]
        runs = f"{plan.done} random runs of at most {plan.depth} ticks"
        if p.kind == Kind.WITNESS:
            return self._open(p, f"no witness found in {runs}", stopped)
        if p.name in self.judged:
            whole = len(self.judged[p.name])
            assumed = "" if p.assumed is None else " where its assumption holds"
            if not whole:
                said = f"none of {runs} closed a lasso or ended{assumed}"
                return self._open(p, said, stopped, True)
            said = f"in {runs}, judged on the {whole} that closed a lasso or ended{assumed}"
            return self._open(p, said, stopped)
        return self._open(p, f"in {runs}", stopped)

    def _open(self, p: Property, said: str, stopped: str | None, nothing: bool = False) -> Verdict:
        """No violation found (``said`` where): ``no violation``, or ``unknown`` when a bound
        cut the runs short, or when no run could judge the property at all."""
        reach = None
        if stopped in ("max-seconds", "interrupted"):
            reach = Reach(stopped, limit(self.bounds, stopped), self.states)
        cut = reach is not None
        if p.kind == Kind.WITNESS or nothing or cut:
            if p.kind != Kind.WITNESS and not nothing:
                said = f"no violation {said}, of the {self.plan.asked} asked"
            return Verdict(p, Status.UNKNOWN, said, reach=reach)
        return Verdict(p, Status.NO_VIOLATION, said)

    def _report(self, r: int) -> None:
        if self.progress is None or time.monotonic() < self.next_report:
            return
        now = time.monotonic()
        self.next_report = now + PROGRESS_SECONDS
        self.peak = max(self.peak, rss_mib())
        stats = Stats(self.states, self.transitions, self.longest, now - self.started, self.peak)
        self.progress(Snapshot(stats, runs=(r - 1, self.plan.asked)))


Label = tuple[tuple[int, ...], tuple[bool, ...] | None]
"""What a liveness property reads of one state: per instance, its goal (1 met) and trigger,
or for a recurrence its class and no trigger."""


def _label(sc: Scenario, p: Property, s: State) -> Label:
    if p.persists is not None:
        return p.persists(sc, s), None
    assert p.goal is not None
    return p.goal(sc, s), p.trigger(sc, s) if p.trigger is not None else None


def _breaks(p: Property, rows: list[Label], start: int, x: int, loops: bool) -> bool:
    """Instance ``x`` of ``p`` fails on the run ``rows`` that stays in ``rows[start:]``
    forever (a cycle when ``loops``, else the terminal state ``rows[-1]``): spec/checking.md
    section 3.1 on one run."""
    if p.persists is not None:  # no robot keeps one class forever: a run that ends keeps none
        classes = {row[0][x] for row in rows[start:]}
        return loops and len(classes) == 1 and min(classes) >= 0
    goal = [bool(row[0][x]) for row in rows]
    if any(goal[start:]):
        return False
    last = max((k for k in range(start) if goal[k]), default=-1)
    triggers = [row[1] for row in rows[last + 1 :]]
    if p.trigger is None:  # eventually: from the initial state
        return last < 0
    return any(t is not None and t[x] for t in triggers)


def _indices(sc: Scenario, states: list[State], steps: list[Choice]) -> list[int]:
    """Each step as its index among ``choices`` of the state before it, as traces keep it."""
    return [
        next(k for k, c in enumerate(iter_choices(sc, s)) if c == choice)
        for s, choice in zip(states, steps, strict=False)
    ]
