"""``help-alliance conform``: judge another implementation's event log against the model."""

from __future__ import annotations

import argparse

from model_check import commands, render
from model_check.cli.arguments import Parser, add_bounds


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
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
    add_bounds(con, "model steps to try")


def run(args: argparse.Namespace) -> int:
    bounds = commands.bounds(args.max_states, None, args.max_seconds, args.max_memory)
    report = commands.conform_file(args.scenario, args.log, bounds)
    print(render.conform_json(report) if args.json else "\n".join(render.conform_text(report)))
    return report.exit_code
