"""``help-alliance replay``: run a trace back through the model and confirm each step."""

from __future__ import annotations

import argparse

from model_check.cli.arguments import Parser
from model_check.counterexample import confirm, load_trace, print_path, read_run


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
