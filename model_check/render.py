"""The report records (``model_check.report``) as the command line shows them: text lines and
JSON. Nothing here decides; an HTML rendering of the same records can sit beside these.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from model_check.conformance.explain import divergence_lines
from model_check.conformance.oracle import Divergence
from model_check.counterexample import print_path
from model_check.engine import Stats, Status
from model_check.properties import Property
from model_check.report import CheckReport, ConformReport, Judged, ReplayReport
from reference.model import MUTANTS


# --- check ---------------------------------------------------------------------------------
def catalogue(props: Sequence[Property]) -> list[str]:
    return [f"{p.name:36} {p.kind:11} {p.section:22} {p.summary}" for p in props]


def mutants() -> list[str]:
    return [f"{name:22} {mutant.summary}" for name, mutant in MUTANTS.items()]


def standard_set(files: int, left_out: Sequence[str]) -> list[str]:
    return [
        f"the standard set: {files} scenarios; left out (millions of states, name",
        f"them to check them under bounds): {', '.join(left_out) or 'none'}",
    ]


def progress(stats: Stats, queue: int) -> str:
    rate = stats.states / stats.seconds if stats.seconds else 0.0
    return (
        f"  ... {stats.states} distinct states, {queue} queued, depth {stats.depth}, "
        f"{rate:.0f} states/s, {stats.peak_rss_mib:.0f} MiB"
    )


def _title(report: CheckReport) -> str:
    return f"{report.scenario.name}{' [' + report.mutant + ']' if report.mutant else ''}"


MARKS = {
    Status.HOLDS: "+",
    Status.VIOLATED: "X",
    Status.UNKNOWN: "?",
    Status.NOT_APPLICABLE: "-",
    Status.NO_WITNESS: "o",
}
WORDS = {Status.HOLDS: "holds", Status.VIOLATED: "VIOLATED", Status.UNKNOWN: "unknown"}


def check_text(report: CheckReport, quiet: bool) -> list[str]:
    """A scenario's statistics, then a line per property, with its counterexample's file and
    (unless ``quiet``) its timeline."""
    st, findings = report.findings.stats, report.findings
    how = "exhaustive" if findings.complete else f"stopped: {findings.stopped}"
    lines = [
        f"{_title(report)}: {st.states} states, {st.transitions} transitions, "
        f"{st.seconds:.1f} s, {how}, hash-collision odds {st.collision_odds:.0e}"
    ]
    for j in report.judged:
        v = j.verdict
        mark = WORDS.get(v.status, v.status)
        lines.append(f"  {v.prop.name:36} {v.prop.kind:11} {mark:9} {v.detail}")
        if j.written is not None:
            w = j.written
            lasso = "" if w.loop is None else f", loops back to state {w.loop}"
            lines.append(f"    counterexample: {w.path} ({w.length} steps{lasso})")
            if not quiet:
                lines.extend(
                    "    " + line for line in print_path(report.scenario, w.states, w.steps)
                )
        if j.unwritten is not None:
            lines.append(f"    counterexample not written: {j.unwritten}")
    return lines


def check_table(reports: Sequence[CheckReport], props: Sequence[Property]) -> list[str]:
    """The verdict table: one line per scenario, one column per property."""
    lines = ["", "verdicts (+ holds, X violated, ? unknown, - not applicable, o no witness):"]
    for n, p in enumerate(props, 1):
        lines.append(f"  {n:>2} {p.name}")
    head = " ".join(f"{n:>2}" for n in range(1, len(props) + 1))
    lines.append(f"  {'scenario':46} {head}   states  seconds")
    for report in reports:
        marks = " ".join(f"{MARKS[j.verdict.status]:>2}" for j in report.judged)
        st = report.findings.stats
        lines.append(f"  {_title(report)[:46]:46} {marks} {st.states:>8} {round(st.seconds, 3):>8}")
    return lines


def check_json(reports: Sequence[CheckReport]) -> str:
    """Every verdict of every scenario, one object each."""
    return json.dumps([_row(r, j) for r in reports for j in r.judged], indent=1)


def _row(report: CheckReport, j: Judged) -> dict[str, object]:
    v, findings = j.verdict, report.findings
    row: dict[str, object] = {
        "scenario": report.scenario.name,
        "mutant": report.mutant,
        "property": v.prop.name,
        "kind": v.prop.kind,
        "verdict": v.status,
        "detail": v.detail,
        "states": findings.stats.states,
        "transitions": findings.stats.transitions,
        "seconds": round(findings.stats.seconds, 3),
        "exhaustive": findings.complete,
        "collision_odds": findings.stats.collision_odds,
    }
    if j.unwritten is not None:
        row["unwritten"] = j.unwritten
    if j.written is not None:
        row["counterexample"] = str(j.written.path)
        row["steps"] = j.written.length
        row["loop"] = j.written.loop
    return row


# --- conform and replay ----------------------------------------------------------------------
def conform_text(report: ConformReport) -> list[str]:
    log, verdict = report.log, report.verdict
    if verdict.divergence is not None:
        lines = divergence_lines(verdict.divergence)
        return [f"{log}: {lines[0]}", *lines[1:]]
    if verdict.status == "unknown":
        return [
            f"{log}: unknown: a bound was hit ({verdict.bound}); judged up to tick {verdict.ticks}"
        ]
    ends = "1 model state" if verdict.end_states == 1 else f"{verdict.end_states} model states"
    return [
        f"{log}: conforms: {verdict.ticks} ticks, a run of the model explains every line "
        f"({ends} at the end; widest search {verdict.widest} states, {verdict.steps} model "
        f"steps, {verdict.seconds:.2f} s)"
    ]


def conform_json(report: ConformReport) -> str:
    v = report.verdict
    return json.dumps(
        {
            "log": report.log,
            "scenario": report.scenario,
            "verdict": v.status,
            "ticks": v.ticks,
            "end_states": v.end_states,
            "widest_frontier": v.widest,
            "model_steps": v.steps,
            "seconds": round(v.seconds, 3),
            "divergence": _divergence(v.divergence) if v.divergence else None,
            "bound": v.bound,
        }
    )


def _divergence(d: Divergence) -> dict[str, Any]:
    return {
        d.where: d.line,
        "tick": d.tick,
        "says": d.says,
        "allowed": d.allowed,
        "why": d.why,
        "frontier_before": d.runs,
    }


def replay_text(report: ReplayReport, quiet: bool) -> list[str]:
    """The trace's timeline (unless ``quiet``), then whether every step is confirmed."""
    if report.problems:
        return [f"{report.trace}: diverges: {report.problems[0].message}"]
    run = report.run
    # Not quiet, a trace of no step shows its empty timeline as an empty line.
    lines = [] if quiet else print_path(report.scenario, run.states, run.steps) or [""]
    closes = "" if run.loop is None else f", and the loop back to state {run.loop}"
    lines.append(
        f"{report.trace}: confirmed: {len(run.steps)} steps{closes}"
        f" (scenario {report.scenario.name})"
    )
    return lines
