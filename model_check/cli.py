"""The ``help-alliance`` command line (README.md, section "Command line").

Exit codes: ``simulate``: 0 the mission completed, 1 it did not within the tick budget;
``check``: 0 every property holds, 1 a property is violated, 2 a bound was hit; ``replay``:
0 every step confirmed, 1 the trace leaves the model; ``conform``: 0 the log conforms, 1 it
diverges, 2 a bound was hit. 2 is also bad input (a scenario, a trace, a log, a flag, an
output path): one line on stderr, no traceback.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import dataclasses
import json
import os
import signal
import stat
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import NoReturn, TextIO

from model_check import bench, counterexample
from model_check.arguments import natural, positive, seconds
from model_check.check import HOLDS, UNKNOWN, VIOLATED
from model_check.counterexample import (
    TraceError,
    confirm,
    load_trace,
    portable,
    print_path,
    read_run,
    trace_path,
    write_counterexample,
)
from model_check.engine import Bounds, Findings, Stats, Verdict
from model_check.explore import default_memory_mib
from model_check.oracle import conform, conform_trace
from model_check.properties import BY_NAME, CATALOGUE, Property
from model_check.spin import cli as spin_cli
from reference import events
from reference.errors import HelpAllianceError
from reference.events import (
    COMPLETABLE,
    LogError,
    dumps,
    end_line,
    header,
    observe,
    open_log,
    tick_lines,
)
from reference.model import MUTANTS, Choice, State, initial
from reference.scenario import Scenario, ScenarioError, load_scenario, size_text
from reference.simulate import run, timeline
from reference.trace import Output, TooLarge, trace_text, trace_to_itf

SCENARIOS = Path(__file__).resolve().parent.parent / "spec" / "scenarios"
DEFAULT_SCENARIO = SCENARIOS / "three-robots-one-heavy.yaml"
CHECKED = (
    "two-robots-one-heavy",
    "two-robots-one-heavy-lossy",
    "two-robots-two-heavy",
    "two-robots-two-heavy-lossy",
    "two-robots-one-heavy-crash",
    "two-robots-urgent-help",
    "three-robots-one-heavy",
    "three-robots-partial-fault",
    "four-robots-two-heavy",
    "four-robots-one-heavy",
    "three-robots-priority-crash",
)
"""The standard scenarios ``check`` explores by default: every one whose state space this
explorer covers exhaustively in seconds. The three- and four-robot ``-lossy`` scenarios have
millions of states (per-receiver delays multiply); name them to check them under bounds."""


class UsageError(Exception):
    """Bad input that is not a scenario: exit 2 with this message."""


class _Parser(argparse.ArgumentParser):
    """argparse, with a bad argument told in one line like every other bad input (exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="help-alliance",
        description="Formal model and reference implementation of help-supporting ALLIANCE.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sim = sub.add_parser(
        "simulate",
        help="run one scenario, print a timeline, write an ITF trace",
        description="Run a scenario with a seeded environment; print a timeline; "
        "optionally write the trace as ITF JSON.",
    )
    sim.add_argument(
        "scenario",
        nargs="?",
        default=str(DEFAULT_SCENARIO),
        help=f"scenario YAML (default: {DEFAULT_SCENARIO.relative_to(SCENARIOS.parent.parent)})",
    )
    sim.add_argument("--seed", type=natural, default=1, help="RNG seed >= 0 (default 1)")
    sim.add_argument("--ticks", type=positive, help="tick budget (default: the scenario's)")
    sim.add_argument("--out", help="write the trace here as ITF JSON (.itf.json)")
    sim.add_argument("--log", help="write the run here as an event log (JSON Lines, .jsonl)")
    sim.add_argument("--quiet", action="store_true", help="print only the outcome")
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
    _add_bounds(chk, "distinct states to store")
    chk.add_argument("--max-depth", type=positive, metavar="N")
    chk.add_argument("--progress", action="store_true", help="report progress on stderr")
    chk.add_argument("--out", default="traces", help="folder for counterexamples (traces)")
    chk.add_argument("--quiet", action="store_true", help="do not print counterexample steps")
    chk.add_argument("--list-properties", action="store_true", help="print the catalogue")
    chk.add_argument("--list-mutants", action="store_true", help="print the mutants")
    spin_cli.add_engine_argument(chk)
    rep_ = sub.add_parser(
        "replay",
        help="run a trace back through the model and confirm each step",
        description="Read an ITF trace, replay every recorded choice through the model, and "
        "confirm that each step reaches the recorded state (and that a lasso closes).",
    )
    rep_.add_argument("trace", help="an .itf.json trace")
    rep_.add_argument("--scenario", help="the scenario (default: the one the trace names)")
    rep_.add_argument("--quiet", action="store_true", help="do not print the steps")
    con = sub.add_parser(
        "conform",
        help="judge another implementation's event log against the model",
        description="Read an event log (JSON Lines, spec/event-log.md) or an ITF trace of a "
        "run of SCENARIO and say whether the model allows it: conforms (exit 0), diverges at "
        "a line, with what the model allows there and why (exit 1), or unknown when a bound "
        "is hit (exit 2). What the log leaves out is searched.",
    )
    con.add_argument("scenario", help="the scenario YAML the run used")
    con.add_argument("log", help="an event log (JSON Lines), or an ITF trace named *.itf.json")
    con.add_argument("--json", action="store_true", help="print the verdict as JSON")
    _add_bounds(con, "model steps to try")
    bench.add_parser(sub)
    spin_cli.add_promela_parser(sub)
    return parser


def _add_bounds(command: argparse.ArgumentParser, states: str) -> None:
    """The explorer's bounds, shared by check and conform (spec/checking.md section 1)."""
    command.add_argument("--max-states", type=positive, metavar="N", help=states)
    command.add_argument("--max-seconds", type=seconds, metavar="S")
    command.add_argument(
        "--max-memory",
        type=positive,
        metavar="MIB",
        help="resident size bound (default: the size at start plus 80%% of the memory available)",
    )


def _simulate(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    # Files are told apart by what they are (device and inode, through links and hard
    # links), so no output replaces the scenario, the other output or the standard output,
    # where the timeline and the outcome go.
    written = {_identity(args.scenario): "the scenario"}
    with contextlib.suppress(OSError):  # no standard output to tell apart
        shown = os.fstat(1)
        if stat.S_ISREG(shown.st_mode) or stat.S_ISFIFO(shown.st_mode):  # not /dev/null
            written[shown.st_dev, shown.st_ino] = "the standard output"
    for flag, value in (("--out", args.out), ("--log", args.log)):
        if value is None:
            continue
        if Path(value).is_dir() or not Path(os.path.realpath(value)).parent.is_dir():
            raise UsageError(f"{flag} {value}: expected a file path in an existing folder")
        target = _identity(value)
        if target in written:
            raise UsageError(f"{flag} {value}: expected a file other than {written[target]}")
        written[target] = flag
    ticks = args.ticks or scenario.simulation.ticks
    final = initial(scenario)
    taken = 0
    source = f"help-alliance simulate, seed {args.seed}"
    # Both files are opened before the run, so a target that cannot be written costs no run,
    # and both are written as the run goes, so a run of any length needs no memory per tick;
    # both are finished before either is put in place.
    outputs: list[Output] = []
    try:
        trace_out = log_out = None
        if args.out is not None:
            trace_out = Output(args.out, counterexample.MAX_TRACE_BYTES)
            outputs.append(trace_out)
        if args.log is not None:
            log_out = Output(args.log, events.MAX_LOG_BYTES)
            outputs.append(log_out)
            log_out.write(dumps(header(scenario, COMPLETABLE, (), source)))
        print(f"scenario {scenario.name} ({scenario.source}), seed {args.seed}, {ticks} ticks")

        def played() -> Iterator[tuple[Choice, State]]:
            nonlocal final, taken
            for tick in run(scenario, args.seed, ticks):
                if not args.quiet:
                    print("\n".join(timeline(scenario, final, tick)))
                if log_out is not None:
                    seen = observe(scenario, final, tick.choice, tick.state, tick.sent, True)
                    for line in tick_lines(scenario, tick.tick, seen):
                        log_out.write(line)
                final, taken = tick.state, tick.tick
                yield tick.choice, tick.state

        if trace_out is None:
            collections.deque(played(), maxlen=0)
        else:
            trace = trace_to_itf(scenario, initial(scenario), played(), source)
            trace["#meta"]["scenario-file"] = portable(args.scenario, args.out)
            for piece in trace_text(trace):
                trace_out.write(piece)
        if log_out is not None:
            log_out.write(end_line(taken))
        for output in outputs:
            output.finish()
        for output in outputs:
            output.place()
    except TooLarge as e:
        log = args.log is not None and e.target == Path(args.log)
        what = "the event log for --log" if log else "the trace for --out"
        reader = "conform" if log else "replay"
        raise UsageError(
            f"--ticks {ticks}: stopped at tick {taken}, {what} would be larger than"
            f" {size_text(e.limit)}, the most {reader} reads: expected fewer ticks"
        ) from None
    finally:
        for output in outputs:
            output.discard()
    if args.log is not None:
        print(f"event log: {args.log} ({taken} ticks)")
    left = [b.name for j, b in enumerate(scenario.boxes) if final.remaining[j]]
    if args.out is not None:
        print(f"trace: {args.out} ({taken + 1} states)")
    if not left:
        print(f"mission complete at tick {taken}")
        return 0
    print(f"mission not complete after {taken} ticks; boxes left: {', '.join(left)}")
    return 1


def _identity(path: str) -> tuple[int, int] | str:
    """What a path names: its device and inode when it exists, else its real path."""
    try:
        info = os.stat(path)
    except OSError:  # nothing there yet (or a loop of links: opening it names that)
        return os.path.realpath(path)
    return info.st_dev, info.st_ino


def _progress(stats: Stats, queue: int) -> None:
    rate = stats.states / stats.seconds if stats.seconds else 0.0
    print(
        f"  ... {stats.states} distinct states, {queue} queued, depth {stats.depth}, "
        f"{rate:.0f} states/s, {stats.peak_rss_mib:.0f} MiB",
        file=sys.stderr,
    )


def _check(args: argparse.Namespace) -> int:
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
    engine = spin_cli.engine_for(args)
    _writable_folder(out, "--out")
    memory = args.max_memory or default_memory_mib()
    bounds = Bounds(args.max_states, args.max_depth, args.max_seconds, memory)
    watch = _progress if args.progress or sys.stderr.isatty() else None
    rows: list[dict[str, object]] = []
    statuses: list[str] = []
    for file, scenario in zip(files, scenarios, strict=True):
        findings = engine.run(scenario, props, bounds, watch)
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


def _replay(args: argparse.Namespace) -> int:
    scenario, trace = load_trace(args.trace, args.scenario)
    problems = confirm(scenario, trace, args.trace)
    states = trace["states"]
    if not args.quiet and not problems:
        run = read_run(scenario, trace, args.trace)
        print("\n".join(print_path(scenario, run.states, run.steps)))
    if problems:
        print(f"{args.trace}: diverges: {problems[0]}")
        return 1
    loop = trace.get("loop")
    closes = "" if loop is None else f", and the loop back to state {loop}"
    print(f"{args.trace}: confirmed: {len(states) - 1} steps{closes} (scenario {scenario.name})")
    return 0


def _conform(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    memory = args.max_memory or default_memory_mib()
    bounds = Bounds(args.max_states, None, args.max_seconds, memory)
    if args.log.endswith(".itf.json"):
        verdict = conform_trace(scenario, args.log)
    else:
        with open_log(args.log, scenario) as log:  # judged as it is read, within the bounds
            verdict = conform(scenario, log, bounds)
    if args.json:
        print(json.dumps({"log": args.log, "scenario": scenario.name, **verdict.to_json()}))
    else:
        print("\n".join(verdict.report(args.log)))
    return verdict.exit_code


class _Stdout:
    """Standard output that goes quiet once its reader has gone (``check | head``): the
    command still runs to its end, writes every file it was asked for, and exits with its
    own code, not with whatever the last print left."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.gone = False

    def write(self, text: str) -> int:
        if not self.gone:
            try:
                return self.stream.write(text)
            except BrokenPipeError:
                self._go()
        return len(text)

    def flush(self) -> None:
        if not self.gone:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self._go()

    def _go(self) -> None:
        self.gone = True
        # The interpreter flushes the stream once more at exit; let that land nowhere.
        os.dup2(os.open(os.devnull, os.O_WRONLY), self.stream.fileno())

    def __getattr__(self, name: str) -> object:
        return getattr(self.stream, name)


def main(argv: list[str] | None = None) -> int:
    if sys.stdout is None:  # started with standard output closed (``>&-``)
        print("help-alliance: error: the standard output is closed", file=sys.stderr)
        return 2
    args = _parser().parse_args(argv)
    commands = {
        "simulate": _simulate,
        "check": _check,
        "replay": _replay,
        "bench": bench.run_bench,
        "conform": _conform,
        "promela": spin_cli.run_promela,
    }
    stdout, sys.stdout = sys.stdout, _Stdout(sys.stdout)
    # SIGTERM (what timeout sends) and SIGHUP end the run as an exception, so every file
    # being written is left out, as after Ctrl-C, instead of leaving its temporary file.
    handlers = {sig: signal.signal(sig, _ended) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        code = commands[args.command](args)
        sys.stdout.flush()
        return code
    except (ScenarioError, UsageError, TraceError, LogError, HelpAllianceError) as e:
        print(f"help-alliance: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # check, conform and bench report Ctrl-C as a bound themselves
        print("help-alliance: interrupted", file=sys.stderr)
        return 130
    except OSError as e:
        where = e.filename or "the standard output"
        print(f"help-alliance: error: {where}: {e.strerror or e}", file=sys.stderr)
        return 2
    finally:
        sys.stdout = stdout
        for sig, handler in handlers.items():
            signal.signal(sig, handler)


def _ended(signum: int, _: object) -> None:
    print(f"help-alliance: {signal.Signals(signum).name}: stopped", file=sys.stderr)
    raise SystemExit(128 + signum)
