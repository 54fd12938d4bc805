"""The report records (``model_check.report``) as the command line shows them: text lines and
JSON. Nothing here decides; an HTML rendering of the same records can sit beside these.
"""

from __future__ import annotations

import itertools
import json
import shutil
import textwrap
from collections.abc import Callable, Sequence
from typing import Any

from model_check.conformance.explain import divergence_lines
from model_check.conformance.oracle import Divergence, Reading
from model_check.counterexample import print_path
from model_check.culprits import breach, describe
from model_check.engine import Bounds, Reach, Snapshot, Span, Status, Verdict
from model_check.properties import Property
from model_check.report import CheckReport, ConformReport, Judged, ReplayReport
from reference.model import MUTANTS, VARIANTS, Choice
from reference.scenario import Scenario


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
    """The note on the standard set, filled to the terminal's width (at most 100 columns),
    never inside a phrase or a scenario's name."""
    names = [f"{name}," for name in left_out] or ["none"]
    names[-1] = names[-1].rstrip(",")
    return _fill(
        [
            f"the standard set: {files} scenarios;",
            "left out (millions of states, name them to check them under bounds):",
            *names,
        ]
    )


def _fill(phrases: Sequence[str]) -> list[str]:
    """The phrases in lines as wide as the terminal, at most WIDTH: a line breaks only
    between two phrases (or inside one wider than a line)."""
    width = min(shutil.get_terminal_size((WIDTH, 24)).columns, WIDTH)
    lines: list[str] = []
    for phrase in phrases:
        if lines and len(lines[-1]) + 1 + len(phrase) <= width:
            lines[-1] += " " + phrase
        else:
            lines += textwrap.wrap(phrase, width, break_on_hyphens=False) or [""]
    return lines


WIDTH = 100
"""The widest a note is filled to, whatever the terminal."""


def progress(title: str, snap: Snapshot, bounds: Bounds) -> str:
    """A progress line (spec/checking.md section 1): what runs, each measure against its
    bound, and the time left where it can be told: from a bound, or from the last BFS levels
    once they shrink (their growth is shown either way)."""
    st = snap.stats
    used = [
        _of(f"{st.seconds:.0f} s", st.seconds, "max-seconds", bounds.max_seconds),
        _of(f"{st.states:,} states", st.states, "max-states", bounds.max_states),
    ]
    rate = st.states / st.seconds if st.seconds else 0.0
    said = f"{title}: {used[0]}"
    if snap.runs is not None:
        said += f", run {snap.runs[0] + 1} of {snap.runs[1]}"
    said += f", {used[1]} ({rate:,.0f}/s"
    if snap.runs is None and snap.expanded is not None:
        said += f", {snap.queue:,} queued"
    said += f", depth {st.depth}"
    said += f" of max-depth {bounds.max_depth})" if bounds.max_depth else ")"
    said += ", " + _of(
        f"{st.peak_rss_mib:.0f} MiB", st.peak_rss_mib, "max-memory", bounds.max_memory_mib
    )
    return said + _left(snap, bounds, rate)


def conform_progress(title: str, r: Reading, total: int | None, bounds: Bounds) -> str:
    """conform's progress line: the log's lines judged against its total, the search's
    size, each measure against its bound, and the time left if the rest reads as fast."""
    of = "" if total is None else f" of {total:,} ({100 * r.lines / max(total, 1):.0f}%)"
    rate = r.steps / r.seconds if r.seconds else 0.0
    seconds = _of(f"{r.seconds:.0f} s", r.seconds, "max-seconds", bounds.max_seconds)
    steps = _of(f"{r.steps:,} model steps", r.steps, "max-states", bounds.max_states)
    memory = _of(f"{r.rss_mib:.0f} MiB", r.rss_mib, "max-memory", bounds.max_memory_mib)
    said = (
        f"{title}: {seconds}, line {r.lines:,}{of}, tick {r.tick}, frontier {r.frontier:,}"
        f" states, {steps} ({rate:,.0f}/s), {memory}"
    )
    if total and r.lines:
        left = r.seconds * max(total - r.lines, 0) / r.lines
        said += f"; about {left:,.0f} s left if the rest reads as fast"
    return said


def _of(value: str, x: float, bound: str, limit: float | None) -> str:
    """``12 s of max-seconds 60 (20%)``: a measure and how much of its bound it uses."""
    return value if not limit else f"{value} of {bound} {limit:,g} ({100 * x / limit:.0f}%)"


def _left(snap: Snapshot, bounds: Bounds, rate: float) -> str:
    """The estimate of the time left, where one can be had."""
    st = snap.stats
    left: list[tuple[float, str]] = []
    if bounds.max_seconds:
        left.append((bounds.max_seconds - st.seconds, "max-seconds"))
    if bounds.max_states and rate:
        left.append(((bounds.max_states - st.states) / rate, "max-states"))
    if snap.runs is not None and snap.runs[0]:
        done, asked = snap.runs
        left.append((st.seconds * (asked - done) / done, "the runs at this pace"))
    growth = ""
    done_levels = snap.levels[:-1]  # the deepest level is still being found
    ratios = [b / a for a, b in itertools.pairwise(done_levels) if a][-3:]
    if ratios:
        growth = "; last levels " + " ".join(f"x{r:.2f}" for r in ratios)
        expanded = snap.expanded or 0
        if ratios[-1] < 1 and expanded and st.seconds:
            r = ratios[-1]  # the levels to come, shrinking as the last did: a geometric sum
            total = st.states - snap.levels[-1] + done_levels[-1] * r / (1 - r)
            left.append(
                ((total - expanded) * st.seconds / expanded, "if the levels keep shrinking")
            )
    if not left:
        return growth + ("" if not growth else ": no estimate while they grow")
    seconds, why = min(left)
    return f"{growth}; about {max(seconds, 0):,.0f} s left ({why})"


def title(scenario: Scenario) -> str:
    """A scenario as the table and the progress lines name it: with its mutant or variant."""
    rules = scenario.rules_name
    return f"{scenario.name}{' [' + rules + ']' if rules else ''}"


def _title(report: CheckReport) -> str:
    return title(report.scenario)


MARKS = {
    Status.HOLDS: "+",
    Status.VIOLATED: "X",
    Status.UNKNOWN: "?",
    Status.NOT_APPLICABLE: "-",
    Status.NO_WITNESS: "o",
    Status.NO_VIOLATION: ".",
}
VACUOUS_MARK = "~"
WORDS = {
    Status.HOLDS: "holds",
    Status.VIOLATED: "VIOLATED",
    Status.UNKNOWN: "unknown",
    Status.NO_WITNESS: "no witness",
    Status.NO_VIOLATION: "no violation",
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


def check_text(
    report: CheckReport, quiet: bool, full: bool = False, verbose: bool = False
) -> list[str]:
    """A scenario's statistics, then a line per verdict other than a plain holds or a no
    violation (a vacuous holds included; ``verbose``: every property), with its
    counterexample's file and (unless ``quiet``) its timeline: what changed tick by tick, a
    prefix shared with a counterexample printed above said once; ``full``: every tick whole
    (spec/checking.md 5)."""
    lines = [_heading(report)]
    printed: list[tuple[str, list[Choice]]] = []
    unsaid = {Status.HOLDS: 0, Status.NO_VIOLATION: 0}
    for j in report.judged:
        v = j.verdict
        if v.status in unsaid and v.vacuous is None and not verbose:
            unsaid[v.status] += 1
            continue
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
    if unsaid[Status.HOLDS]:
        lines.append(f"  and {unsaid[Status.HOLDS]} more hold (--verbose lists them)")
    if unsaid[Status.NO_VIOLATION]:
        lines.append(
            f"  and {unsaid[Status.NO_VIOLATION]} more with no violation in the random runs"
            " (--verbose lists them)"
        )
    return lines


def _heading(report: CheckReport) -> str:
    """What the search did: the states and transitions explored, or the random runs."""
    st, findings, runs = report.findings.stats, report.findings, report.findings.runs
    how = "exhaustive" if findings.complete else f"stopped: {findings.stopped}"
    if runs is None:
        return (
            f"{_title(report)}: {st.states} states, {st.transitions} transitions, "
            f"{st.seconds:.1f} s, {how}, hash-collision odds {st.collision_odds:.0e}"
        )
    stopped = "" if findings.stopped in (None, "decided") else f", stopped: {findings.stopped}"
    return (
        f"{_title(report)}: {runs.done} random runs of at most {runs.depth} ticks, seed"
        f" {runs.seed} (run r is simulate --seed {runs.seed}+r-1 --ticks {runs.depth}):"
        f" {st.states} states, {st.transitions} steps, {st.seconds:.1f} s; {runs.lassos}"
        f" closed a lasso, {runs.ended} ended{stopped}"
    )


def check_table(reports: Sequence[CheckReport], props: Sequence[Property]) -> list[str]:
    """The verdict matrix: one line per scenario, one column per property, each column under
    its property's name (a staircase of names); then the summary."""
    legend = [f"{MARKS[s]} {LEGEND[s]}," for s in Status]
    legend.insert(1, f"{VACUOUS_MARK} holds vacuously,")
    legend[0], legend[-1] = f"verdicts ({legend[0]}", legend[-1].rstrip(",") + "):"
    lines = ["", *_fill(legend)]
    width = max(len("scenario"), *(len(_title(r)) for r in reports))
    left = " " * (width + 3)
    lines += [left + "| " * n + p.name for n, p in enumerate(props)]
    lines.append(f"  {'scenario':{width}} " + "| " * len(props) + f"{'states':>8} {'seconds':>8}")
    for report in reports:
        marks = " ".join(mark(j.verdict) for j in report.judged)
        st = report.findings.stats
        lines.append(f"  {_title(report):{width}} {marks} {st.states:>8} {round(st.seconds, 3):>8}")
    return [*lines, *times_lines(reports), *summary_lines(reports)]


def _span(span: Span) -> str:
    return f"{'unbounded' if span.worst is None else span.worst} / {span.best}"


def times_lines(reports: Sequence[CheckReport]) -> list[str]:
    """Per scenario, the worst and best case of the mission's time and of a request's wait
    for the joint push, over every run mission-completes is about, or why they are not
    reported (spec/checking.md section 9); the worst-case run's file, when written."""
    width = max(len("scenario"), *(len(_title(r)) for r in reports))
    lines = [
        "times in ticks, worst / best case over every run mission-completes is about"
        " (spec/checking.md 9):",
        f"  {'scenario':{width}} {'mission':>10}   request to joint push",
    ]
    for report in reports:
        t = report.findings.times
        if t.mission is None:
            said = f"not reported: {t.reason}"
        else:
            wait = t.request_to_joint_push
            said = f"{_span(t.mission):>10}   " + (
                _span(wait) if wait is not None else "no request is followed by a joint push"
            )
        lines.append(f"  {_title(report):{width}} {said}")
        if report.worst_case is not None:
            w = report.worst_case
            lines.append(f"    worst case: {w.path} ({run_length(len(w.steps), None)})")
        if report.worst_case_unwritten is not None:
            lines.append(f"    worst case not written: {report.worst_case_unwritten}")
    return lines


LEGEND = {
    Status.HOLDS: "holds",
    Status.VIOLATED: "violated",
    Status.UNKNOWN: "unknown",
    Status.NOT_APPLICABLE: "not applicable",
    Status.NO_WITNESS: "no witness",
    Status.NO_VIOLATION: "no violation in the random runs",
}


def summary_lines(reports: Sequence[CheckReport]) -> list[str]:
    """How many verdicts of each word, then each reason of an n/a and each thing that never
    happened in a vacuous holds, with the scenarios and properties it concerns."""
    counts = _counts(reports)
    lines = [
        f"summary: {counts['holds']} holds ({counts['vacuous']} vacuous), {counts['violated']}"
        f" VIOLATED, {counts['unknown']} unknown, {counts['n/a']} n/a"
        + "".join(f", {counts[s]} {s}" for s in OPTIONAL_COUNTS if counts[s])
    ]
    for head, why in (("n/a", _reasons), ("vacuous", _nevers)):
        for reason, where in why(reports).items():
            each = [f"{scenario}: {', '.join(names)}" for scenario, names in where.items()]
            line = f"  {head}, {reason}: {'; '.join(each)}"
            if len(line) <= SUMMARY_WIDTH:
                lines.append(line)
            else:  # one scenario a line, rather than one line past the terminal's edge
                lines += [f"  {head}, {reason}:", *(f"    {said}" for said in each)]
    return lines


SUMMARY_WIDTH = 100
"""The widest a summary line of reasons is kept on one line."""


OPTIONAL_COUNTS = (Status.NO_WITNESS, Status.NO_VIOLATION)
"""Counts the summary line names only when some verdict has them."""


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


CHECK_FORMAT = "help-alliance check"
CHECK_VERSION = 1
"""``check --json``'s format and its version (spec/check-output.schema.json): a version is
raised by a change a reader of the old one would misread."""


def check_json(reports: Sequence[CheckReport], bounds: Bounds) -> str:
    """The run's fields once, each scenario's search, every verdict of every scenario, and
    the summary's counts and reasons (spec/checking.md section 2.5)."""
    summary: dict[str, object] = dict(_counts(reports))
    for key, why in (("n/a_reasons", _reasons), ("vacuous_reasons", _nevers)):
        summary[key] = [
            {"reason": reason, "scenario": scenario, "properties": names}
            for reason, where in why(reports).items()
            for scenario, names in where.items()
        ]
    runs = next((r.findings.runs for r in reports if r.findings.runs is not None), None)
    doc = {
        "format": CHECK_FORMAT,
        "version": CHECK_VERSION,
        "engine": reports[0].findings.engine if reports else None,
        "bounds": {
            "max_states": bounds.max_states,
            "max_depth": bounds.max_depth,
            "max_seconds": bounds.max_seconds,
            "max_memory_mib": bounds.max_memory_mib,
        },
        "simulation": None if runs is None else {"runs": runs.asked, "seed": runs.seed},
        "scenarios": [_search(r) for r in reports],
        "verdicts": [_row(r, j) for r in reports for j in r.judged],
        "summary": summary,
    }
    return json.dumps(doc, indent=1)


def _search(report: CheckReport) -> dict[str, object]:
    """A scenario's search, said once for all its verdicts."""
    findings, st, runs = report.findings, report.findings.stats, report.findings.runs
    return {
        "scenario": report.scenario.name,
        "file": report.file,
        "mutant": report.mutant or None,
        "variant": report.scenario.variant,
        "states": st.states,
        "transitions": st.transitions,
        "depth": st.depth,
        "seconds": round(st.seconds, 3),
        "peak_rss_mib": round(st.peak_rss_mib, 1),
        "exhaustive": findings.complete,
        "stopped": findings.stopped,
        "collision_odds": st.collision_odds,
        "runs": None
        if runs is None
        else {
            "asked": runs.asked,
            "done": runs.done,
            "depth": runs.depth,
            "seed": runs.seed,
            "lassos": runs.lassos,
            "ended": runs.ended,
        },
        "times": _times(report),
    }


def _times(report: CheckReport) -> dict[str, object]:
    """A scenario's times (spec/checking.md sections 2.5 and 9)."""
    t = report.findings.times

    def span(s: Span | None) -> dict[str, int | None] | None:
        return None if s is None else {"worst": s.worst, "best": s.best}

    return {
        "mission": span(t.mission),
        "request_to_joint_push": span(t.request_to_joint_push),
        "reason": t.reason,
        "worst_case": None if report.worst_case is None else str(report.worst_case.path),
    }


def _row(report: CheckReport, j: Judged) -> dict[str, object]:
    v, w = j.verdict, j.written
    return {
        "scenario": report.scenario.name,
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
        "counterexample": None if w is None else str(w.path),
        "steps": None if w is None else w.length,
        "loop": None if w is None else w.loop,
        "unwritten": j.unwritten,
    }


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
