"""``help-alliance conform``: judge another implementation's event log against the model."""

from __future__ import annotations

import argparse
import json

from model_check.cli.arguments import Parser, add_bounds
from model_check.conformance.oracle import conform, conform_trace
from model_check.engine import Bounds, default_memory_mib
from reference.events import open_log
from reference.scenario import load_scenario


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
