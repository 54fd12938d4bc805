"""``help-alliance conform``: judge another implementation's event log against the model."""

from __future__ import annotations

import argparse
import functools
import sys

from model_check import commands, render
from model_check.cli.arguments import Parser, add_bounds, epilog
from model_check.conformance.oracle import Reading
from model_check.engine import Bounds, default_memory_mib

MEMORY_MIB = 1024
"""conform's default memory bound, lower than check's (80% of the memory available): judged
as it is read, a log takes the oracle some 45 MiB, however long (spec/conformance.md section
2, "Reading and memory"); only a search through what a log leaves out grows, and one that
outgrows this is better ended as unknown than left to take the machine a CI job shares."""


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    con = sub.add_parser(
        "conform",
        help="judge another implementation's event log against the model",
        description="Read an event log (JSON Lines, spec/event-log.md) or an ITF trace of a "
        "run of SCENARIO and say whether the model allows it: conforms (exit 0), diverges at "
        "a line, with what the model allows there and why (exit 1), or unknown when a bound "
        "is hit (exit 2). What the log leaves out is searched.",
        epilog=epilog(
            [
                (0, "the log conforms"),
                (1, "it diverges"),
                (2, "a bound was hit, or bad input (a scenario, a log, a flag)"),
            ],
            "conform spec/scenarios/two-robots-one-heavy.yaml run.jsonl",
            "conform spec/scenarios/two-robots-one-heavy.yaml run.itf.json --json",
        ),
    )
    con.add_argument("scenario", help="the scenario YAML the run used")
    con.add_argument(
        "log",
        help="an event log (JSON Lines) or an ITF trace, told apart by their content",
    )
    con.add_argument("--json", action="store_true", help="print the verdict as JSON")
    con.add_argument(
        "--progress",
        action="store_true",
        help="report progress on stderr (on by itself when stderr is a terminal)",
    )
    add_bounds(
        con,
        "model steps to try",
        f"{MEMORY_MIB} MiB, or the size at start plus 80%% of the memory available if less",
    )


def run(args: argparse.Namespace) -> int:
    memory = args.max_memory or min(m for m in (MEMORY_MIB, default_memory_mib()) if m)
    bounds = commands.bounds(args.max_states, None, args.max_seconds, memory)
    watch = None
    if args.progress or sys.stderr.isatty():
        watch = functools.partial(_progress, args.log, bounds)
    report = commands.conform_file(args.scenario, args.log, bounds, watch)
    print(render.conform_json(report) if args.json else "\n".join(render.conform_text(report)))
    return report.exit_code


def _progress(log: str, bounds: Bounds, scenario: str, total: int | None, r: Reading) -> None:
    title = f"conform {log} ({scenario})"
    print(render.conform_progress(title, r, total, bounds), file=sys.stderr, flush=True)
