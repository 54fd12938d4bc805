"""The ``help-alliance`` command line (README.md, section "Command line").

Exit codes: 0 success (the mission completed), 1 the run ended without completing the mission,
2 bad input (a scenario, a flag, an output path); errors are one line on stderr, no traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from reference.model import initial
from reference.scenario import ScenarioError, load_scenario
from reference.simulate import run, timeline
from reference.trace import trace_to_itf, write_json

SCENARIOS = Path(__file__).resolve().parent.parent / "spec" / "scenarios"
DEFAULT_SCENARIO = SCENARIOS / "three-robots-one-heavy.yaml"


class UsageError(Exception):
    """Bad input that is not a scenario: exit 2 with this message."""


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, found {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number >= 1, found {value}")
    return value


def _seed(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, found {text!r}") from None


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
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
    sim.add_argument("--seed", type=_seed, default=1, help="RNG seed (default 1)")
    sim.add_argument("--ticks", type=_positive, help="tick budget (default: the scenario's)")
    sim.add_argument("--out", help="write the trace here as ITF JSON (.itf.json)")
    sim.add_argument("--quiet", action="store_true", help="print only the outcome")
    return parser


def _simulate(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.out is not None:
        out = Path(args.out)
        if out.is_dir() or not out.parent.resolve().is_dir():
            raise UsageError(f"--out {args.out}: expected a file path in an existing folder")
    ticks = args.ticks or scenario.simulation.ticks
    states = [initial(scenario)]
    steps = []
    print(f"scenario {scenario.name} ({scenario.source}), seed {args.seed}, {ticks} ticks")
    for tick in run(scenario, args.seed, ticks):
        if not args.quiet:
            print("\n".join(timeline(scenario, states[-1], tick)))
        states.append(tick.state)
        steps.append(tick.choice)
    final = states[-1]
    left = [b.name for j, b in enumerate(scenario.boxes) if final.remaining[j]]
    if args.out is not None:
        trace = trace_to_itf(
            scenario, states, steps, source=f"help-alliance simulate, seed {args.seed}"
        )
        write_json(args.out, trace)
        print(f"trace: {args.out} ({len(states)} states)")
    if not left:
        print(f"mission complete at tick {len(states) - 1}")
        return 0
    print(f"mission not complete after {len(states) - 1} ticks; boxes left: {', '.join(left)}")
    return 1


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return _simulate(args)
    except (ScenarioError, UsageError) as e:
        print(f"help-alliance: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader stopped reading (``| head``): not an error; silence the final flush.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as e:
        print(f"help-alliance: error: {e.filename or ''}: {e.strerror}", file=sys.stderr)
        return 2
