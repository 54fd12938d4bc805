"""``help-alliance bench``: how fast and how far the explorer gets (``model_check.bench``)."""

from __future__ import annotations

import argparse

from model_check.bench import run_bench as run
from model_check.cli.arguments import Parser, epilog, positive, seconds

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    bench = sub.add_parser(
        "bench",
        help="time the explorer on standard and generated scenarios",
        description="Explore the standard scenarios and a ladder of generated ones, each with a "
        "time limit; print states, rates and memory per rung, an SCC timing comparison "
        "and its targets as reached or not: at most 200 bytes per stored state on the "
        "rungs of 100,000 states or more, a ten-million-state rung finished (with --engine "
        "spin or both: SPIN ten times sooner, 64 bytes per state, that rung in 5 minutes).",
        epilog="columns: robots, boxes, delay (d_max), loss (budget) of the rung's scenario; "
        "states and transitions found; seconds of wall clock (for spin including spin -a and "
        "the C compiler); states/s and trans/s; peak MiB, the resident peak; B/state, the "
        "rung's growth in resident memory per state (python, given from 10,000 states) or "
        "pan's state store per state (spin); status: exhaustive, or the bound that ended it."
        + "\n\n"
        + epilog(
            [
                (0, "the bench ran (a target missed is told, not an exit code)"),
                (2, "bad input"),
                (130, "stopped by Ctrl-C, the rungs done printed"),
            ],
            "bench --only standard --rung-seconds 10",
            "bench --engine both --max-rungs 3 --json",
        ),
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
