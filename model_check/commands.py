"""What ``check``, ``conform`` and ``replay`` do, as functions: plain values in, report records
(``model_check.report``) out.

The command line (``model_check.cli``) parses its arguments into these calls, in order, and
renders what they return; the decisions are made here: which properties and scenarios, what
``--out`` must be before a long run, which engine runs, what is written, and the exit code.
Bad input is refused with an ``InputError`` (exit 2) before anything long runs.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import errno
import functools
import os
import random
import stat
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from model_check.bfs import export
from model_check.bfs.times import MISSION
from model_check.conformance.oracle import Reading, conform, conform_trace
from model_check.counterexample import (
    confirm,
    load_trace,
    read_run,
    trace_path,
    write_counterexample,
)
from model_check.engine import (
    Bounds,
    Engine,
    Lasso,
    Progress,
    Status,
    Verdict,
    default_memory_mib,
)
from model_check.properties import BY_NAME, CATALOGUE, Property
from model_check.report import CheckReport, ConformReport, Judged, ReplayReport, Written
from model_check.simulation import SimulationEngine
from model_check.standard import SCENARIOS, checked
from reference.errors import InputError
from reference.formats.event_log import open_log
from reference.formats.kind import ITF, file_kind
from reference.model import MUTANTS, VARIANTS
from reference.scenario import Scenario
from reference.scenario_yaml import load_scenario


class UsageError(InputError):
    """Bad input that is not a scenario, a trace or a log: a flag, an output path."""


def bounds(
    max_states: int | None,
    max_depth: int | None,
    max_seconds: float | None,
    max_memory_mib: int | None,
) -> Bounds:
    """The bounds asked for; without a memory bound, the one the machine can afford."""
    return Bounds(max_states, max_depth, max_seconds, max_memory_mib or default_memory_mib())


# --- simulate ------------------------------------------------------------------------------
def simulate_outputs(
    scenario_file: str, out: str | None, log: str | None, plot: str | None = None
) -> None:
    """Refuse an output of ``simulate`` that would replace the scenario, the other output or
    the standard output, where the timeline and the outcome go. Files are told apart by what
    they are (device and inode, through links and hard links)."""
    written = {_identity(scenario_file): "the scenario"}
    with contextlib.suppress(OSError):  # no standard output to tell apart
        shown = os.fstat(1)
        if stat.S_ISREG(shown.st_mode) or stat.S_ISFIFO(shown.st_mode):  # not /dev/null
            written[shown.st_dev, shown.st_ino] = "the standard output"
    for flag, value in (("--out", out), ("--log", log), ("--plot", plot)):
        if value is None:
            continue
        if Path(value).is_dir() or not Path(os.path.realpath(value)).parent.is_dir():
            raise UsageError(f"{flag} {value}: expected a file path in an existing folder")
        target = _identity(value)
        if target in written:
            raise UsageError(f"{flag} {value}: expected a file other than {written[target]}")
        written[target] = flag


def _identity(path: str) -> tuple[int, int] | str:
    """What a path names: its device and inode when it exists, else its real path."""
    try:
        info = os.stat(path)
    except OSError:  # nothing there yet (or a loop of links: opening it names that)
        return os.path.realpath(path)
    return info.st_dev, info.st_ino


# --- check ---------------------------------------------------------------------------------
def check_properties(
    names: Sequence[str] | None, mutant: str | None, variant: str | None
) -> list[Property]:
    """The properties named (default: the catalogue), once the rules are known to exist."""
    known_rules(mutant, variant)
    names = names or [p.name for p in CATALOGUE]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown and unknown[0].endswith((".yaml", ".yml")):  # --property takes every name after it
        raise UsageError(
            f"--property {unknown[0]}: expected a property, found a scenario file: name the"
            " scenarios before --property, or end its names with --"
        )
    if unknown:
        raise unknown_name("--property", unknown[0], BY_NAME, "check --list-properties")
    return [BY_NAME[n] for n in names]


def known_mutant(mutant: str | None) -> None:
    """Refuse a ``--mutant`` that names no mutant (``check`` and ``promela``)."""
    if mutant is not None and mutant not in MUTANTS:
        raise unknown_name("--mutant", mutant, MUTANTS, "check --list-mutants")


def known_rules(mutant: str | None, variant: str | None) -> None:
    """Refuse a ``--mutant`` or ``--variant`` that names none, and a mutant of any variant but
    the model (spec/variants.md section 4): a mutant breaks one rule of the model."""
    known_mutant(mutant)
    if variant is not None and variant not in VARIANTS:
        raise unknown_name("--variant", variant, VARIANTS, "check --list-variants")
    if mutant is not None and variant not in (None, "help"):
        raise UsageError(
            f"--mutant {mutant} --variant {variant}: expected one of the two: a mutant breaks"
            " a rule of the model (variant help), not of another variant"
        )


def with_rules(scenario: Scenario, mutant: str | None, variant: str | None) -> Scenario:
    """``scenario`` running the mutant or the variant named (neither: the model)."""
    return dataclasses.replace(scenario, mutant=mutant or "", variant=variant or "help")


def unknown_name(flag: str, name: str, known: Iterable[str], listing: str) -> UsageError:
    """A name that is none of ``known``, with the nearest ones (a typo is the likely cause)
    and the command that lists them all (issue 16 section 4)."""
    near = difflib.get_close_matches(name, list(known), n=3)
    guess = f"did you mean {' or '.join(near)}? " if near else ""
    return UsageError(
        f"{flag} {name}: {guess}expected one of {', '.join(known)}"
        f" (help-alliance {listing} lists them)"
    )


def check_files(files: Sequence[str]) -> list[str]:
    """The scenario files to check: those given, or the standard set."""
    return list(files) or [str(SCENARIOS / f"{name}.yaml") for name in checked()]


def left_out() -> list[str]:
    """The standard scenarios the standard set leaves out (millions of states)."""
    return sorted(p.stem for p in SCENARIOS.glob("*.yaml") if p.stem not in checked())


def load_scenarios(
    files: Sequence[str], mutant: str | None, variant: str | None = None
) -> list[tuple[str, Scenario]]:
    """Every scenario, loaded before any runs, with the mutant or variant; each scenario once,
    since their counterexamples would overwrite each other."""
    loaded = [with_rules(load_scenario(f), mutant, variant) for f in files]
    named: dict[str, str] = {}
    for file, scenario in zip(files, loaded, strict=True):
        if scenario.name in named:
            raise UsageError(
                f"{file}: scenario {scenario.name} again (as in {named[scenario.name]}):"
                " expected each scenario once"
            )
        named[scenario.name] = file
    return list(zip(files, loaded, strict=True))


def prepare_out(
    out: str,
    scenarios: Sequence[tuple[str, Scenario]],
    props: Sequence[Property],
    worst_case: bool = False,
    simulated: bool = False,
) -> Path:
    """The counterexample folder, made once every file that could go in it has been looked
    at (with ``worst_case``, each scenario's worst-case run too): all of it now, not after
    an hour of exploring, and a refusal leaves no folder."""
    if not out:  # Path("") would be the current folder
        raise UsageError("--out '': expected a folder name, found an empty one")
    folder = Path(out)
    there = next(p for p in (folder, *folder.absolute().parents) if p.is_dir())
    longest = os.pathconf(there, "PC_NAME_MAX")
    files = [(p.name, f"a counterexample of {p.name}") for p in props]
    if worst_case:
        files.append((WORST_CASE, "the worst-case run"))
    for _, scenario in scenarios:
        for name, what in files:
            target = trace_path(folder, scenario, name, simulated=simulated)
            found = in_the_way(target, longest)
            if found is not None:
                raise UsageError(
                    f"--out {folder}: expected a regular file or nothing at {target}, where"
                    f" {what} would go, found {found}"
                )
    writable_folder(folder, "--out")
    return folder


def writable_folder(folder: Path, flag: str) -> None:
    """Say why ``folder`` cannot be written, if it cannot: tried in it, or where it would be
    made, in the nearest folder above it. Nothing is made here: the folder is made with its
    first counterexample, so a run with none leaves none (issue 16 section 4)."""
    if folder.is_symlink() and not folder.exists():
        raise UsageError(f"{flag} {folder}: expected a folder, found a symbolic link to nothing")
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{flag} {folder}: expected a folder, found a file")
    above = next(p for p in (folder, *folder.absolute().parents) if p.exists())
    try:
        if not above.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, f"{above} is a file")
        with tempfile.TemporaryFile(dir=above):
            pass
    except OSError as e:
        raise UsageError(f"{flag} {folder}: cannot write there: {e.strerror or e}") from None


def in_the_way(target: Path, longest: int) -> str | None:
    """What keeps a counterexample from being written to ``target`` after a long run, if
    anything: it is looked at before the run, so that no verdict is lost to it."""
    if len(os.fsencode(target.name)) > longest:
        return f"a name longer than the {longest} bytes a file name may have here"
    if target.is_symlink():
        return "a symbolic link"  # to a pipe, a device or nowhere: written through, not replaced
    if not target.exists() or target.is_file():
        return None
    return "a folder" if target.is_dir() else "a pipe, a device or a socket"


def simulation(
    runs: int | None, depth: int | None, seed: int | None, others: dict[str, object]
) -> SimulationEngine | None:
    """The engine of ``check --simulate`` (None without it), its seed drawn at random when
    none is given, as TLC and Quint do (it is printed); ``others`` are the flags given that
    a random simulation has no use for, refused rather than ignored."""
    if runs is None:
        given = [flag for flag in ("--depth", "--seed") if others.get(flag) is not None]
        if given:
            raise UsageError(f"{given[0]}: expected it with --simulate N, which it shapes")
        return None
    given = [flag for flag, value in others.items() if value not in (None, False)]
    given = [flag for flag in given if flag not in ("--depth", "--seed")]
    if given:
        raise UsageError(
            f"--simulate {runs} with {given[0]}: expected one or the other (a random"
            " simulation is bounded by --depth, --simulate and --max-seconds)"
        )
    if seed is None:
        seed = random.SystemRandom().randrange(2**31)
    return SimulationEngine(runs, depth, seed)


def graph_file(path: str, scenarios: Sequence[tuple[str, Scenario]], engine: str) -> None:
    """Refuse ``--graph`` before anything runs: it exports the Python explorer's graph of
    one scenario, to a file that can be written."""
    if engine != "python":
        raise UsageError(f"--graph {path}: expected --engine python (SPIN keeps no graph)")
    if len(scenarios) != 1:
        raise UsageError(f"--graph {path}: expected one scenario, found {len(scenarios)}")
    export.writable(path)


def export_graph(
    path: str, scenario: Scenario, props: Sequence[Property], bounds: Bounds
) -> export.Exported:
    """Explore ``scenario`` and write its graph to ``path``, or refuse a graph too big."""
    exported = export.explore_graph(scenario, props, bounds)
    export.write_graph(path, scenario, exported)
    return exported


def worst_case_engine(engine: str) -> None:
    """Refuse ``--worst-case`` before anything runs with an engine that computes no times."""
    if engine != "python":
        raise UsageError(
            f"--worst-case: expected --engine python (the {engine} engine computes no times)"
        )


WORST_CASE = "worst-case"
"""The trace of the run that takes the worst mission time is named as a counterexample of
this (spec/checking.md section 9)."""


def check_scenario(
    engine: Engine,
    file: str,
    scenario: Scenario,
    props: Sequence[Property],
    bounds: Bounds,
    out: Path,
    progress: Progress | None = None,
    worst_case: bool = False,
) -> CheckReport:
    """Run ``engine`` on one scenario and write each violation's counterexample to ``out``;
    with ``worst_case``, the run that takes the worst mission time too, where it has one."""
    findings = engine.run(scenario, props, bounds, progress)
    simulated = findings.runs is not None
    judged = tuple(_judge(file, scenario, v, out, simulated) for v in findings.verdicts)
    report = CheckReport(file, scenario, findings, judged)
    times = findings.times
    if not worst_case or times.worst_run is None or times.mission is None:
        return report
    path = trace_path(out, scenario, WORST_CASE)
    run = Lasso(times.worst_run, [])
    attains = f"the worst-case mission time, {times.mission.worst} ticks (spec/checking.md 9)"
    try:
        out.mkdir(parents=True, exist_ok=True)
        states, steps = write_counterexample(
            path, scenario, file, MISSION, run, {"worst-case": attains}
        )
    except OSError as e:
        return dataclasses.replace(
            report, worst_case_unwritten=f"{e.filename or path}: {e.strerror or e}"
        )
    return dataclasses.replace(report, worst_case=Written(path, states, steps, None))


def _judge(file: str, scenario: Scenario, v: Verdict, out: Path, simulated: bool) -> Judged:
    if v.status != Status.VIOLATED or v.counterexample is None:
        return Judged(v)
    path = trace_path(out, scenario, v.prop.name, simulated=simulated)
    try:
        out.mkdir(parents=True, exist_ok=True)
        states, steps = write_counterexample(path, scenario, file, v.prop.name, v.counterexample)
    except OSError as e:  # a disk that fills up on the way: the verdicts still stand
        return Judged(v, unwritten=f"{e.filename or path}: {e.strerror or e}")
    return Judged(v, Written(path, states, steps, v.counterexample.loop))


def unwritten(reports: Sequence[CheckReport]) -> UsageError | None:
    """The error to end with when a counterexample could not be written (exit 2)."""
    missing = [j.unwritten for r in reports for j in r.judged if j.unwritten is not None]
    missing += [r.worst_case_unwritten for r in reports if r.worst_case_unwritten is not None]
    if not missing:
        return None
    return UsageError(
        f"{missing[0]}: {len(missing)} counterexample(s) not written (the verdicts printed stand)"
    )


# --- conform and replay ----------------------------------------------------------------------
def conform_file(
    scenario_file: str,
    log: str,
    bounds: Bounds,
    progress: Callable[[str, int | None, Reading], None] | None = None,
) -> ConformReport:
    """Judge an event log, or an ITF trace, of a run: told by its content (issue 16 section
    4), or where that cannot be looked at (a pipe), by a name ending in ``.itf.json``.
    ``progress`` is told the scenario's name, the log's event lines (when it is a file), and
    how far the oracle is."""
    scenario = load_scenario(scenario_file)
    kind = file_kind(log)
    if kind == ITF or (kind is None and log.endswith(".itf.json")):
        verdict = conform_trace(scenario, log)
    else:
        watch = None
        if progress is not None:
            watch = functools.partial(progress, scenario.name, _event_lines(log))
        with open_log(log, scenario) as reader:  # judged as it is read, within the bounds
            verdict = conform(scenario, reader, bounds, watch)
    return ConformReport(log, scenario.name, verdict)


def _event_lines(log: str) -> int | None:
    """The event lines of a log file, its header and end line left out (None for a pipe)."""
    if not Path(log).is_file():
        return None
    with open(log, "rb") as f:
        lines = sum(chunk.count(b"\n") for chunk in iter(lambda: f.read(1 << 20), b""))
    return max(lines - 2, 0)


def replay_file(trace: str, scenario_file: str | None) -> ReplayReport:
    """Replay a trace through the model of the scenario it names (or ``scenario_file``)."""
    scenario, data = load_trace(trace, scenario_file)
    problems = confirm(scenario, data, trace)
    return ReplayReport(trace, scenario, read_run(scenario, data, trace), problems)
