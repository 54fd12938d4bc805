"""The report records (``model_check.report``) as the command line shows them: text lines and
JSON. Nothing here decides; an HTML rendering of the same records can sit beside these.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from typing import Any

from model_check.conformance.explain import divergence_lines
from model_check.conformance.oracle import Divergence
from model_check.counterexample import print_path
from model_check.culprits import breach, describe
from model_check.engine import Reach, Stats, Status, Verdict
from model_check.properties import Property
from model_check.report import CheckReport, ConformReport, Judged, ReplayReport
from reference.model import MUTANTS, VARIANTS, Choice


# --- check ---------------------------------------------------------------------------------
def catalogue(props: Sequence[Property]) -> list[str]:
    rows = [("property", "kind", "spec section", "what it says")]
    rows += [(p.name, p.kind, p.section, p.summary) for p in props]
    return [f"{name:36} {kind:11} {section:22} {summary}" for name, kind, section, summary in rows]


def mutants() -> list[str]:
    rows = [
        ("mutant", "what it changes in the rules"),
        *((n, m.summary) for n, m in MUTANTS.items()),
    ]
    return [f"{name:22} {summary}" for name, summary in rows]


def variants() -> list[str]:
    rows = [("variant", "the model it is (spec/variants.md)")]
    rows += [(n, v.summary) for n, v in VARIANTS.items()]
    return [f"{name:10} {summary}" for name, summary in rows]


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
    rules = report.scenario.rules_name
    return f"{report.scenario.name}{' [' + rules + ']' if rules else ''}"


MARKS = {
    Status.HOLDS: "+",
    Status.VIOLATED: "X",
    Status.UNKNOWN: "?",
    Status.NOT_APPLICABLE: "-",
    Status.NO_WITNESS: "o",
}
VACUOUS_MARK = "~"
WORDS = {
    Status.HOLDS: "holds",
    Status.VIOLATED: "VIOLATED",
    Status.UNKNOWN: "unknown",
    Status.NO_WITNESS: "no witness",
}


def mark(v: Verdict) -> str:
    """A verdict's mark in the table: a vacuous holds is told from a holds."""
    return VACUOUS_MARK if v.vacuous is not None else MARKS[v.status]


def bound(reach: Reach) -> str:
    """The bound hit, with its value as given: ``max-seconds 60``."""
    return reach.bound if reach.limit is None else f"{reach.bound} {reach.limit:g}"


def verdict_line(v: Verdict) -> str:
    """A verdict in words (spec/checking.md section 2): ``holds``, ``holds (vacuous: what
    never happened)``, ``VIOLATED``, ``unknown (the bound): what was shown``, ``n/a: why``."""
    if v.status == Status.NOT_APPLICABLE:
        return f"n/a: {v.detail}"
    if v.reach is not None:
        return f"unknown ({bound(v.reach)}): {v.detail}"
    if v.vacuous is not None:
        return f"holds (vacuous: {v.vacuous}): {v.detail}"
    return f"{WORDS[v.status]:9} {v.detail}"


def _common(a: Sequence[Choice], b: Sequence[Choice]) -> int:
    """The length of the longest common prefix: from one initial state, the same choices make
    the same states."""
    n = min(len(a), len(b))
    return next((k for k in range(n) if a[k] != b[k]), n)


def run_length(steps: int, loop: int | None) -> str:
    """A run's length as ``check`` and ``replay`` both say it (spec/checking.md section 5):
    every step, the one that closes a lasso included, as in ``--json``'s ``steps``."""
    if loop is None:
        return f"{steps} steps"
    return f"{steps + 1} steps, the last back to state {loop}"


def check_text(report: CheckReport, quiet: bool, full: bool = False) -> list[str]:
    """A scenario's statistics, then a line per property, with its counterexample's file and
    (unless ``quiet``) its timeline: what changed tick by tick, a prefix shared with a
    counterexample printed above said once; ``full``: every tick whole (spec/checking.md 5)."""
    st, findings = report.findings.stats, report.findings
    how = "exhaustive" if findings.complete else f"stopped: {findings.stopped}"
    lines = [
        f"{_title(report)}: {st.states} states, {st.transitions} transitions, "
        f"{st.seconds:.1f} s, {how}, hash-collision odds {st.collision_odds:.0e}"
    ]
    printed: list[tuple[str, list[Choice]]] = []
    for j in report.judged:
        v = j.verdict
        said = verdict_line(v)
        if j.written is not None:
            w = j.written
            found = breach(report.scenario, v.prop, w.states, w.steps, w.loop)
            if found is not None and found.tick is not None:  # a lasso's verdict names them
                # the verdict says where already: the culprits without their "state N: "
                said += (
                    ": "
                    + describe(report.scenario, v.prop, found, w.states, w.loop).split(": ", 1)[1]
                )
        lines.append(f"  {v.prop.name:36} {v.prop.kind:11} {said}")
        if j.written is not None:
            w = j.written
            lines.append(f"    counterexample: {w.path} ({run_length(len(w.steps), w.loop)})")
            if not quiet:
                shared, source = max(
                    ((_common(w.steps, steps), name) for name, steps in printed),
                    default=(0, ""),
                )
                # the breaking tick is always shown; --full, today's listing, repeats prefixes
                shared = 0 if full else min(shared, len(w.steps) - 1)
                if shared:
                    lines.append(f"    t=0..{shared} as in the counterexample of {source} above")
                lines.extend(
                    "    " + line
                    for line in print_path(report.scenario, w.states, w.steps, w.loop, shared, full)
                )
                printed.append((v.prop.name, w.steps))
        if j.unwritten is not None:
            lines.append(f"    counterexample not written: {j.unwritten}")
    return lines


def check_table(reports: Sequence[CheckReport], props: Sequence[Property]) -> list[str]:
    """The verdict table: one line per scenario, one column per property; then the summary."""
    lines = [
        "",
        f"verdicts (+ holds, {VACUOUS_MARK} holds vacuously, X violated, ? unknown,"
        " - not applicable, o no witness):",
    ]
    for n, p in enumerate(props, 1):
        lines.append(f"  {n:>2} {p.name}")
    head = " ".join(f"{n:>2}" for n in range(1, len(props) + 1))
    lines.append(f"  {'scenario':46} {head}   states  seconds")
    for report in reports:
        marks = " ".join(f"{mark(j.verdict):>2}" for j in report.judged)
        st = report.findings.stats
        lines.append(f"  {_title(report)[:46]:46} {marks} {st.states:>8} {round(st.seconds, 3):>8}")
    return [*lines, *summary_lines(reports)]


def summary_lines(reports: Sequence[CheckReport]) -> list[str]:
    """How many verdicts of each word, then each reason of an n/a and each thing that never
    happened in a vacuous holds, with the scenarios and properties it concerns."""
    counts = _counts(reports)
    lines = [
        f"summary: {counts['holds']} holds ({counts['vacuous']} vacuous), {counts['violated']}"
        f" VIOLATED, {counts['unknown']} unknown, {counts['n/a']} n/a"
        + (f", {counts[Status.NO_WITNESS]} no witness" if counts[Status.NO_WITNESS] else "")
    ]
    for head, why in (("n/a", _reasons), ("vacuous", _nevers)):
        for reason, where in why(reports).items():
            said = "; ".join(f"{scenario}: {', '.join(names)}" for scenario, names in where.items())
            lines.append(f"  {head}, {reason}: {said}")
    return lines


def _counts(reports: Sequence[CheckReport]) -> dict[str, int]:
    verdicts = [j.verdict for r in reports for j in r.judged]
    counts = {str(s): sum(v.status == s for v in verdicts) for s in Status}
    counts["vacuous"] = sum(v.vacuous is not None for v in verdicts)
    return counts


Where = dict[str, dict[str, list[str]]]
"""Per reason, per scenario (with its mutant), the properties it concerns."""


def _grouped(reports: Sequence[CheckReport], reason: Callable[[Verdict], str | None]) -> Where:
    where: Where = {}
    for r in reports:
        for j in r.judged:
            said = reason(j.verdict)
            if said is not None:
                where.setdefault(said, {}).setdefault(_title(r), []).append(j.verdict.prop.name)
    return where


def _reasons(reports: Sequence[CheckReport]) -> Where:
    return _grouped(reports, lambda v: v.detail if v.status == Status.NOT_APPLICABLE else None)


def _nevers(reports: Sequence[CheckReport]) -> Where:
    return _grouped(reports, lambda v: v.vacuous)


def check_json(reports: Sequence[CheckReport]) -> str:
    """Every verdict of every scenario, one object each, and the summary's counts and
    reasons (spec/checking.md section 2.4)."""
    summary: dict[str, object] = dict(_counts(reports))
    for key, why in (("n/a_reasons", _reasons), ("vacuous_reasons", _nevers)):
        summary[key] = [
            {"reason": reason, "scenario": scenario, "properties": names}
            for reason, where in why(reports).items()
            for scenario, names in where.items()
        ]
    verdicts = [_row(r, j) for r in reports for j in r.judged]
    return json.dumps({"verdicts": verdicts, "summary": summary}, indent=1)


def _row(report: CheckReport, j: Judged) -> dict[str, object]:
    v, findings = j.verdict, report.findings
    row: dict[str, object] = {
        "scenario": report.scenario.name,
        "mutant": report.mutant,
        "variant": report.scenario.variant,
        "property": v.prop.name,
        "kind": v.prop.kind,
        "verdict": v.status,
        "detail": v.detail,
        "reason": v.detail if v.status == Status.NOT_APPLICABLE else None,
        "vacuous": v.vacuous,
        "bound": None if v.reach is None else v.reach.bound,
        "limit": None if v.reach is None else v.reach.limit,
        "complete_depth": None if v.reach is None else v.reach.complete_depth,
        "frontier_depth": None if v.reach is None else v.reach.frontier_depth,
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
    widest = f"widest search {verdict.widest} states"
    if verdict.depth_first is not None:  # that tick's frontier was never held whole
        widest = f"widest search at least {verdict.widest} states, depth first from tick "
        widest += str(verdict.depth_first)
    return [
        f"{log}: conforms: {verdict.ticks} ticks, a run of the model explains every line "
        f"({ends} at the end; {widest}, {verdict.steps} model steps, {verdict.seconds:.2f} s)"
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
            "depth_first_from": v.depth_first,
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
    lines = [] if quiet else print_path(report.scenario, run.states, run.steps, full=True) or [""]
    lines.append(
        f"{report.trace}: confirmed: {run_length(len(run.steps), run.loop)}"
        f" (scenario {report.scenario.name})"
    )
    return lines
