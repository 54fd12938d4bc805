"""``help-alliance sweep``: a scenario's verdicts over a grid of its parameters (spec/sweep.md)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from model_check import batch, commands, sweep
from model_check.cli.arguments import Parser, add_bounds, add_executor, add_scenario, epilog
from model_check.engine import rss_mib
from model_check.figures import pyplot
from reference.errors import ScenarioError
from reference.io import read_input
from reference.scenario import PARAM_FIELDS
from reference.scenario_yaml import MAX_SCENARIO_BYTES


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    swp = sub.add_parser(
        "sweep",
        help="explore a scenario over a grid of its parameters; print and plot the verdict map",
        description="Explore SCENARIO at every point of a grid of its parameters, each set"
        " for the whole team, and print for each property the verdict per cell: holds,"
        " violated, unknown, n/a, or invalid (values the scenario's rules refuse, with the"
        " reason). Each violated cell's scenario and counterexamples go to --out.",
        usage="help-alliance sweep [SCENARIO] --param NAME=LO:HI[:STEP] [--param ...]"
        " [--property NAME ...] [options]",
        epilog=epilog(
            [
                (0, "every cell's verdict holds, is n/a, has no witness, or the cell is invalid"),
                (1, "a property is violated in a cell"),
                (2, "a bound was hit in a cell (its verdict is unknown), or bad input"),
            ],
            "sweep spec/scenarios/two-robots-one-heavy.yaml --param lambda=4:12 --param psi=0:4",
            "sweep --param help_interval=2:8 --param reset_period=1:10:3 --jobs 2 --plot map.png",
        ),
    )
    add_scenario(swp)
    swp.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=LO:HI[:STEP]",
        help="a parameter and its values, LO to HI by STEP (default 1); integers, or decimals"
        f" with a point; at most {sweep.MAX_CELLS} cells in all. NAME is one of:"
        f" {', '.join(PARAM_FIELDS)}. The first --param gives the rows, the second the"
        " columns; each value of the rest, a grid of its own",
    )
    swp.add_argument(
        "--property",
        nargs="+",
        action="extend",
        metavar="NAME",
        help=f"judge these properties (default: {' '.join(sweep.DEFAULT_PROPERTIES)})",
    )
    swp.add_argument("--mutant", metavar="NAME", help="sweep a named mutant of the rules")
    swp.add_argument(
        "--variant", metavar="NAME", help="sweep a variant of the model (default help, the model)"
    )
    add_bounds(
        swp,
        "distinct states to store, per cell",
        "per cell, the size at start plus its share (1/N with --jobs N) of 80%%"
        " of the memory available; with --dask, none",
    )
    add_executor(swp, "the cells")
    swp.add_argument(
        "--out",
        default="sweep",
        metavar="DIR",
        help="folder for each violated cell's scenario and counterexamples, made when there is"
        " one to write (default: sweep)",
    )
    swp.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw the map to a PNG, one panel per property (one or two --param; needs matplotlib)",
    )


def run(args: argparse.Namespace) -> int:
    axes = sweep.parse_axes(args.param)
    props = commands.check_properties(
        args.property or list(sweep.DEFAULT_PROPERTIES), args.mutant, args.variant
    )
    if args.plot is not None:
        if len(axes) > 2:
            raise commands.UsageError(
                f"--plot {args.plot}: expected one or two --param, found {len(axes)}"
            )
        pyplot()  # no sweep without the figure it was asked for
    [(_, scenario)] = commands.load_scenarios([args.scenario], args.mutant, args.variant)
    text = read_input(args.scenario, "the scenario", ScenarioError, MAX_SCENARIO_BYTES).decode(
        "utf-8-sig"
    )
    out = Path(args.out)
    commands.writable_folder(out, "--out")
    batch.refuse_both(args.jobs, args.dask)
    bounds = commands.bounds(args.max_states, None, args.max_seconds, args.max_memory)
    if args.max_memory is None and args.dask is not None:
        # This machine's memory says nothing of the cluster's workers, which have their own.
        bounds = dataclasses.replace(bounds, max_memory_mib=None)
    elif args.max_memory is None and bounds.max_memory_mib is not None:
        # N cells at once share what the machine has: each process gets its share of the
        # default's headroom above the size at start.
        start = rss_mib()
        share = start + (bounds.max_memory_mib - start) / args.jobs
        bounds = dataclasses.replace(bounds, max_memory_mib=int(share))
    started = time.monotonic()
    result = sweep.sweep(
        args.scenario, text, scenario, axes, [p.name for p in props], bounds, args.jobs, args.dask
    )
    where = f"--dask {args.dask}" if args.dask is not None else f"--jobs {args.jobs}"
    print(
        f"help-alliance sweep: {len(result.cells)} cells in {time.monotonic() - started:.1f} s"
        f" with {where}",
        file=sys.stderr,
    )
    written = sweep.write_counterexamples(result, out)  # files first, as check
    if args.plot is not None:
        sweep.plot_map(result, args.plot)
    shape = " x ".join(f"{len(a.values)} {a.name}" for a in axes)
    print(f"sweep {scenario.name} ({args.scenario}): {len(result.cells)} cells ({shape})")
    print("\n".join(sweep.map_lines(result)))
    print("\n".join(sweep.detail_lines(result, written)))
    if args.plot is not None:
        print(f"plot: {args.plot}")
    return sweep.exit_code(result)
