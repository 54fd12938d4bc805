"""``help-alliance replay``: run a trace back through the model and confirm each step."""

from __future__ import annotations

import argparse

from model_check import commands, render
from model_check.cli.arguments import Parser


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    rep = sub.add_parser(
        "replay",
        help="run a trace back through the model and confirm each step",
        description="Read an ITF trace, replay every recorded choice through the model, and "
        "confirm that each step reaches the recorded state (and that a lasso closes).",
    )
    rep.add_argument("trace", help="an .itf.json trace")
    rep.add_argument("--scenario", help="the scenario (default: the one the trace names)")
    rep.add_argument("--quiet", action="store_true", help="do not print the steps")


def run(args: argparse.Namespace) -> int:
    report = commands.replay_file(args.trace, args.scenario)
    print("\n".join(render.replay_text(report, args.quiet)))
    return report.exit_code
