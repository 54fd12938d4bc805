"""``help-alliance replay``: run a trace back through the model and confirm each step."""

from __future__ import annotations

import argparse

from model_check import commands, render
from model_check.cli.arguments import Parser, epilog


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    rep = sub.add_parser(
        "replay",
        help="run a trace back through the model and confirm each step",
        description="Read an ITF trace, replay every recorded choice through the model, and "
        "confirm that each step reaches the recorded state (and that a lasso closes).",
        epilog=epilog(
            [
                (0, "every step confirmed"),
                (1, "the trace leaves the model"),
                (2, "bad input (not a trace, an event log: conform takes those; a scenario)"),
            ],
            "replay traces/two-robots-one-heavy.mission-completes.no-help.itf.json",
            "replay run.itf.json --scenario mine.yaml --quiet",
        ),
    )
    rep.add_argument("trace", help="an .itf.json trace")
    rep.add_argument("--scenario", help="the scenario (default: the one the trace names)")
    rep.add_argument("--quiet", action="store_true", help="do not print the steps")


def run(args: argparse.Namespace) -> int:
    report = commands.replay_file(args.trace, args.scenario)
    print("\n".join(render.replay_text(report, args.quiet)))
    return report.exit_code
