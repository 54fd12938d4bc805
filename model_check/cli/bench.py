"""``help-alliance bench``: how fast and how far the explorer gets (``model_check.bench``)."""

from __future__ import annotations

import argparse

from model_check.bench import run_bench as run
from model_check.cli.arguments import Parser, positive, seconds

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    bench = sub.add_parser(
        "bench",
        help="time the explorer on standard and generated scenarios",
        description="Explore the standard scenarios and a ladder of generated ones, each with a "
        "time limit; print states, rates and memory per rung, an SCC timing comparison "
        "and the issue's targets as reached or not.",
    )
    bench.add_argument(
        "--rung-seconds",
        type=seconds,
        default=20.0,
        metavar="S",
        help="time limit of one rung (default 20)",
    )
    bench.add_argument("--max-rungs", type=positive, metavar="N", help="run only the first N rungs")
    bench.add_argument(
        "--rung",
        action="append",
        metavar="NAME",
        help="run only the rungs of these names (a standard scenario, or ladder-rN-bM-dD-lL "
        "within the ladder's ranges); repeatable",
    )
    bench.add_argument(
        "--only", choices=("standard", "ladder"), help="run only these rungs (default both)"
    )
    bench.add_argument(
        "--json",
        action="store_true",
        help="print the rows as a JSON list on stdout (the rest goes to stderr)",
    )
    bench.add_argument(
        "--engine",
        choices=("python", "spin", "both"),
        default="python",
        help="the Python explorer (default), SPIN over the Promela twin, or both, with the"
        " ratio of their times",
    )
