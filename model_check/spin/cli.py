"""The command line's SPIN parts: ``promela`` and ``check --engine`` (README, "SPIN").

model_check.cli calls these; they hold what the two commands need of SPIN, so that the CLI
itself only names them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from model_check.bfs.check import PythonEngine
from model_check.cli.arguments import epilog
from model_check.commands import known_rules, with_rules
from model_check.engine import Engine
from model_check.spin.engine import NO_MAX_STATES, SpinEngine
from model_check.spin.generate import TwinError, render, renders
from model_check.spin.run import tools
from reference.scenario_yaml import load_scenario

ENGINES = ("python", "spin")


def add_engine_argument(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--engine",
        choices=ENGINES,
        default="python",
        help="python: the reference explorer (default); spin: the Promela twin, searched by"
        " SPIN (needs spin and a C compiler)",
    )
    command.add_argument(
        "--spin-storage",
        choices=("exhaustive", "bitstate"),
        default="exhaustive",
        help="with --engine spin: exhaustive (default), or bitstate, a bug hunt that may miss"
        " states: what it does not find stays unknown",
    )


def engine_for(args: argparse.Namespace) -> Engine:
    """The engine ``check --engine`` names; for spin, refused at once (exit 2) when SPIN or a
    compiler is missing, or for a bound pan does not have, rather than after other runs."""
    if args.engine == "python":
        return PythonEngine()
    tools()
    if args.max_states is not None:
        raise NO_MAX_STATES
    renders(args.mutant or "", args.variant or "help")
    return SpinEngine(storage=args.spin_storage)


def add_promela_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    pml = sub.add_parser(
        "promela",
        help="write the Promela twin of a scenario (the model SPIN checks)",
        description="Write a self-contained Promela model of SCENARIO: the state of "
        "reference.model, one stored SPIN state per tick, the rules of spec/model.md in their "
        "order, the properties as assertions and a never claim (spec/spin.md).",
        epilog=epilog(
            [(0, "the model is written"), (2, "bad input (a scenario, a mutant, an output path)")],
            "promela spec/scenarios/two-robots-one-heavy.yaml --out two.pml",
            "promela spec/scenarios/two-robots-one-heavy.yaml --mutant no-help | less",
        ),
    )
    pml.add_argument("scenario", help="scenario YAML")
    pml.add_argument("--mutant", metavar="NAME", help="render a named mutant of the rules")
    pml.add_argument(
        "--variant", metavar="NAME", help="a variant of the model: the twin renders only help"
    )
    pml.add_argument("--out", metavar="FILE.pml", help="write here (default: standard output)")


def run_promela(args: argparse.Namespace) -> int:
    known_rules(args.mutant, args.variant)
    renders(args.mutant or "", args.variant or "help")  # before the scenario is read
    scenario = with_rules(load_scenario(args.scenario), args.mutant, args.variant)
    text = render(scenario).text
    if args.out is None:
        sys.stdout.write(text)
        return 0
    if not args.out or Path(args.out).is_dir():
        raise TwinError(f"--out {args.out!r}: expected a file path")
    Path(args.out).write_text(text, encoding="utf-8")
    print(
        f"promela: {args.out} (scenario {scenario.name}"
        f"{' [' + scenario.rules_name + ']' if scenario.rules_name else ''})"
    )
    return 0
