"""``help-alliance check``: explore scenarios and judge every property; write counterexamples."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
from pathlib import Path

from model_check.bfs.check import HOLDS, UNKNOWN, VIOLATED, PythonEngine
from model_check.cli.arguments import Parser, UsageError, add_bounds, positive
from model_check.counterexample import print_path, trace_path, write_counterexample
from model_check.engine import Bounds, Findings, Stats, Verdict, default_memory_mib
from model_check.properties import BY_NAME, CATALOGUE, Property
from model_check.standard import CHECKED, SCENARIOS
from reference.model import MUTANTS, Choice, State
from reference.scenario import Scenario, load_scenario


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    chk = sub.add_parser(
        "check",
        help="explore scenarios exhaustively and judge every property",
        description="Explore each scenario breadth-first and say for each property: holds "
        "(exhaustively), violated (with a shortest counterexample written to --out), or "
        "unknown (which bound was hit).",
    )
    chk.add_argument("scenario", nargs="*", help="scenario YAML files (default: the standard set)")
    chk.add_argument("--property", action="append", metavar="NAME", help="check only these")
    chk.add_argument("--mutant", metavar="NAME", help="check a named variant of the rules")
    chk.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    add_bounds(chk, "distinct states to store")
    chk.add_argument("--max-depth", type=positive, metavar="N")
    chk.add_argument("--progress", action="store_true", help="report progress on stderr")
    chk.add_argument("--out", default="traces", help="folder for counterexamples (traces)")
    chk.add_argument("--quiet", action="store_true", help="do not print counterexample steps")
    chk.add_argument("--list-properties", action="store_true", help="print the catalogue")
    chk.add_argument("--list-mutants", action="store_true", help="print the mutants")


def _progress(stats: Stats, queue: int) -> None:
    rate = stats.states / stats.seconds if stats.seconds else 0.0
    print(
        f"  ... {stats.states} distinct states, {queue} queued, depth {stats.depth}, "
        f"{rate:.0f} states/s, {stats.peak_rss_mib:.0f} MiB",
        file=sys.stderr,
    )


def run(args: argparse.Namespace) -> int:
    if args.list_properties:
        for p in CATALOGUE:
            print(f"{p.name:36} {p.kind:11} {p.section:22} {p.summary}")
        return 0
    if args.list_mutants:
        for name, what in MUTANTS.items():
            print(f"{name:22} {what}")
        return 0
    if args.mutant is not None and args.mutant not in MUTANTS:
        raise UsageError(f"--mutant {args.mutant}: expected one of {', '.join(MUTANTS)}")
    names = args.property or [p.name for p in CATALOGUE]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise UsageError(
            f"--property {unknown[0]}: expected one of {', '.join(BY_NAME)} (--list-properties)"
        )
    props = [BY_NAME[n] for n in names]
    files = args.scenario or [str(SCENARIOS / f"{name}.yaml") for name in CHECKED]
    if not args.scenario and not args.json:
        left = sorted(p.stem for p in SCENARIOS.glob("*.yaml") if p.stem not in CHECKED)
        print(f"the standard set: {len(files)} scenarios; left out (millions of states, name")
        print(f"them to check them under bounds): {', '.join(left) or 'none'}")
    scenarios = [load_scenario(f) for f in files]  # every scenario loads before any runs
    if args.mutant:
        scenarios = [dataclasses.replace(s, mutant=args.mutant) for s in scenarios]
    named: dict[str, str] = {}
    for file, scenario in zip(files, scenarios, strict=True):
        if scenario.name in named:  # their counterexamples would overwrite each other
            raise UsageError(
                f"{file}: scenario {scenario.name} again (as in {named[scenario.name]}):"
                " expected each scenario once"
            )
        named[scenario.name] = file
    if not args.out:  # Path("") would be the current folder
        raise UsageError("--out '': expected a folder name, found an empty one")
    out = Path(args.out)
    # All of it now, not after an hour of exploring; the folder is made last, so that a
    # refusal leaves none behind.
    there = next(p for p in (out, *out.absolute().parents) if p.is_dir())
    longest = os.pathconf(there, "PC_NAME_MAX")
    for scenario in scenarios:
        for p in props:
            target = trace_path(out, scenario, p.name)
            found = _in_the_way(target, longest)
            if found is not None:
                raise UsageError(
                    f"--out {out}: expected a regular file or nothing at {target}, where a"
                    f" counterexample of {p.name} would go, found {found}"
                )
    _writable_folder(out, "--out")
    memory = args.max_memory or default_memory_mib()
    bounds = Bounds(args.max_states, args.max_depth, args.max_seconds, memory)
    watch = _progress if args.progress or sys.stderr.isatty() else None
    rows: list[dict[str, object]] = []
    statuses: list[str] = []
    for file, scenario in zip(files, scenarios, strict=True):
        findings = PythonEngine().run(scenario, props, bounds, watch)
        # Files first: a standard output that fails (a full disk) loses no counterexample.
        recorded = [_record(file, scenario, findings, v, out) for v in findings.verdicts]
        st = findings.stats
        how = "exhaustive" if findings.complete else f"stopped: {findings.stopped}"
        if not args.json:
            print(
                f"{scenario.name}{' [' + args.mutant + ']' if args.mutant else ''}: "
                f"{st.states} states, {st.transitions} transitions, "
                f"{st.seconds:.1f} s, {how}, hash-collision odds {st.collision_odds:.0e}"
            )
        for v, (row, states, steps) in zip(findings.verdicts, recorded, strict=True):
            statuses.append(v.status)
            rows.append(row)
            if not args.json:
                _report(args, scenario, v, row, states, steps)
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        print("\n".join(_summary(rows, props)))
    unwritten = [str(row["unwritten"]) for row in rows if "unwritten" in row]
    if unwritten:
        raise UsageError(
            f"{unwritten[0]}: {len(unwritten)} counterexample(s) not written (the verdicts"
            " printed stand)"
        )
    if VIOLATED in statuses:
        return 1
    return 2 if UNKNOWN in statuses else 0


def _writable_folder(folder: Path, flag: str) -> None:
    """Make ``folder`` if need be and try writing in it, or say why it cannot be written."""
    if folder.is_symlink() and not folder.exists():
        raise UsageError(f"{flag} {folder}: expected a folder, found a symbolic link to nothing")
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{flag} {folder}: expected a folder, found a file")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as e:
        raise UsageError(f"{flag} {folder}: cannot write there: {e.strerror or e}") from None


def _in_the_way(target: Path, longest: int) -> str | None:
    """What keeps a counterexample from being written to ``target`` after a long run, if
    anything: it is looked at before the run, so that no verdict is lost to it."""
    if len(os.fsencode(target.name)) > longest:
        return f"a name longer than the {longest} bytes a file name may have here"
    if target.is_symlink():
        return "a symbolic link"  # to a pipe, a device or nowhere: written through, not replaced
    if not target.exists() or target.is_file():
        return None
    return "a folder" if target.is_dir() else "a pipe, a device or a socket"


MARKS = {HOLDS: "+", VIOLATED: "X", UNKNOWN: "?", "n/a": "-"}


def _summary(rows: list[dict[str, object]], props: list[Property]) -> list[str]:
    """The verdict table: one line per scenario, one column per property."""
    lines = ["", "verdicts (+ holds, X violated, ? unknown, - not applicable):"]
    for n, p in enumerate(props, 1):
        lines.append(f"  {n:>2} {p.name}")
    head = " ".join(f"{n:>2}" for n in range(1, len(props) + 1))
    lines.append(f"  {'scenario':46} {head}   states  seconds")
    scenarios: dict[str, list[dict[str, object]]] = {}
    for row in rows:
        scenarios.setdefault(
            f"{row['scenario']}{' [' + str(row['mutant']) + ']' if row['mutant'] else ''}", []
        ).append(row)
    for name, group in scenarios.items():
        marks = " ".join(f"{MARKS[str(r['verdict'])]:>2}" for r in group)
        first = group[0]
        lines.append(f"  {name[:46]:46} {marks} {first['states']:>8} {first['seconds']:>8}")
    return lines


def _record(
    file: str, scenario: Scenario, findings: Findings, v: Verdict, out: Path
) -> tuple[dict[str, object], list[State], list[Choice]]:
    """The verdict's row, with its counterexample written to ``out`` (and its run)."""
    row: dict[str, object] = {
        "scenario": scenario.name,
        "mutant": scenario.mutant,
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
    if v.status != VIOLATED or v.counterexample is None:
        return row, [], []
    path = trace_path(out, scenario, v.prop.name)
    try:
        states, steps = write_counterexample(path, scenario, file, v.prop.name, v.counterexample)
    except OSError as e:  # a disk that fills up on the way: the verdicts still stand
        row["unwritten"] = f"{e.filename or path}: {e.strerror or e}"
        return row, [], []
    loop = v.counterexample.loop
    row["counterexample"] = str(path)
    row["steps"] = len(steps) + (1 if loop is not None else 0)
    row["loop"] = loop
    return row, states, steps


def _report(
    args: argparse.Namespace,
    scenario: Scenario,
    v: Verdict,
    row: dict[str, object],
    states: list[State],
    steps: list[Choice],
) -> None:
    mark = {HOLDS: "holds", VIOLATED: "VIOLATED", UNKNOWN: "unknown"}.get(v.status, v.status)
    print(f"  {v.prop.name:36} {v.prop.kind:11} {mark:9} {v.detail}")
    if "counterexample" in row:
        lasso = "" if row["loop"] is None else f", loops back to state {row['loop']}"
        print(f"    counterexample: {row['counterexample']} ({row['steps']} steps{lasso})")
        if not args.quiet:
            for line in print_path(scenario, states, steps):
                print("    " + line)
    if "unwritten" in row:
        print(f"    counterexample not written: {row['unwritten']}")
