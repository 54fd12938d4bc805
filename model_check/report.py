"""The records the commands produce, which every rendering reads.

``check`` makes one :class:`CheckReport` per scenario, ``conform`` a :class:`ConformReport`
and ``replay`` a :class:`ReplayReport` (``model_check.commands`` makes them). A record holds
what was found and where it was written, never how it is shown: the command line's text and
``--json`` (``model_check.render``), and later an HTML report, each render the same record.
The exit codes are decided here, from the statuses (README.md, "Command line").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from model_check.conformance.oracle import ConformVerdict
from model_check.counterexample import Problem, Run
from model_check.engine import Findings, Status, Verdict
from reference.model import Choice, State
from reference.scenario import Scenario


@dataclass(frozen=True)
class Written:
    """A counterexample as written to its trace file, with its run (for its timeline)."""

    path: Path
    states: list[State]
    steps: list[Choice]
    loop: int | None  # the state the last step leads back to, for a lasso

    @property
    def length(self) -> int:
        """Its steps, the one that closes a lasso included."""
        return len(self.steps) + (1 if self.loop is not None else 0)


@dataclass(frozen=True)
class Judged:
    """One property's verdict, with its counterexample file, or why none was written."""

    verdict: Verdict
    written: Written | None = None
    unwritten: str | None = None  # the file and the error, when writing it failed


@dataclass(frozen=True)
class CheckReport:
    """What ``check`` found on one scenario: the engine's findings, every verdict judged."""

    file: str  # the scenario file, as given
    scenario: Scenario
    findings: Findings
    judged: tuple[Judged, ...]
    worst_case: Written | None = None  # the run of the worst mission time, when asked for
    worst_case_unwritten: str | None = None  # the file and the error, when writing it failed

    @property
    def mutant(self) -> str:
        return self.scenario.mutant


def check_exit_code(reports: Sequence[CheckReport], strict: bool = False) -> int:
    """0 every property holds (or is n/a, has no witness, or no violation in random runs), 1
    one is violated, 2 a bound was hit; with ``strict``, 1 also when one is n/a, holds
    vacuously or has no witness: it was not exercised (spec/checking.md section 2.5)."""
    verdicts = [j.verdict for r in reports for j in r.judged]
    statuses = {v.status for v in verdicts}
    if Status.VIOLATED in statuses:
        return 1
    if Status.UNKNOWN in statuses:
        return 2
    unexercised = bool(statuses & {Status.NOT_APPLICABLE, Status.NO_WITNESS}) or any(
        v.vacuous for v in verdicts
    )
    return 1 if strict and unexercised else 0


@dataclass(frozen=True)
class ConformReport:
    """What ``conform`` said of one log (or ITF trace) of a run of a scenario."""

    log: str
    scenario: str  # its name
    verdict: ConformVerdict

    @property
    def exit_code(self) -> int:
        return self.verdict.exit_code


@dataclass(frozen=True)
class ReplayReport:
    """What ``replay`` found: the run the trace records, and where it leaves the model."""

    trace: str
    scenario: Scenario
    run: Run
    problems: list[Problem]

    @property
    def exit_code(self) -> int:
        return 1 if self.problems else 0
