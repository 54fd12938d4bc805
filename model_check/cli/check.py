"""``help-alliance check``: explore scenarios and judge every property; write counterexamples."""

from __future__ import annotations

import argparse
import functools
import sys

from model_check import commands, render
from model_check.bfs.export import MAX_GRAPH_STATES
from model_check.cli.arguments import Parser, add_bounds, add_progress, epilog, natural, positive
from model_check.cli.report import reports_beside
from model_check.engine import Bounds, Snapshot
from model_check.properties import CATALOGUE
from model_check.report import check_exit_code
from model_check.spin import cli as spin_cli


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    chk = sub.add_parser(
        "check",
        help="explore scenarios exhaustively and judge every property",
        description="Explore each scenario breadth-first and say for each property: holds "
        "(exhaustively; 'vacuous' when what it is about never happens), violated (with a "
        "shortest counterexample written to --out), unknown (which bound was hit, and how far "
        "the search got), or n/a (why the scenario breaks its assumption). With --simulate N, "
        "judge N random runs instead: a violation, or no violation in N random runs.",
        usage="help-alliance check [SCENARIO ...] [--property NAME [NAME ...]]"
        " [--mutant NAME | --variant NAME] [options]",
        epilog=epilog(
            [
                (
                    0,
                    "every property holds, is n/a or has no witness (--simulate: or has no"
                    " violation)",
                ),
                (
                    1,
                    "a property is violated (with --strict, also: one is n/a, holds vacuously "
                    "or has no witness)",
                ),
                (2, "a bound was hit (spec/checking.md section 2), or bad input"),
            ],
            "check --variant replace spec/scenarios/two-robots-one-heavy.yaml",
            "check spec/scenarios/four-robots-two-heavy-lossy.yaml --simulate 200 --seed 7"
            " --property mission-completes no-deadlock",
        ),
    )
    chk.add_argument(
        "scenario",
        nargs="*",
        metavar="SCENARIO",
        help="scenario YAML files (default: the standard set); before --property, whose names"
        " run to the next flag, or after --",
    )
    chk.add_argument(
        "--property",
        nargs="+",
        action="extend",
        metavar="NAME",
        help="check only these properties (default: all of --list-properties); names after"
        " one --property, or one each, alike",
    )
    chk.add_argument("--mutant", metavar="NAME", help="check a named mutant of the rules")
    chk.add_argument(
        "--variant",
        metavar="NAME",
        help="check a variant of the model (default help, the model; --list-variants)",
    )
    chk.add_argument("--json", action="store_true", help="print the verdicts as JSON, not as text")
    chk.add_argument(
        "--strict",
        action="store_true",
        help="exit 1 when a property is n/a, holds vacuously or has no witness: the scenarios "
        "must exercise every property checked",
    )
    add_bounds(chk, "distinct states to store")
    chk.add_argument(
        "--max-depth", type=positive, metavar="N", help="explore no deeper than N steps"
    )
    add_progress(chk)
    chk.add_argument(
        "--out",
        default="traces",
        metavar="DIR",
        help="folder for counterexamples, made when there is one to write (default: traces)",
    )
    chk.add_argument(
        "--worst-case",
        action="store_true",
        help="also write, for each scenario on which mission-completes holds, a run that takes"
        " the worst-case mission time to --out as SCENARIO.worst-case.itf.json"
        " (spec/checking.md section 9)",
    )
    chk.add_argument(
        "--simulate",
        type=positive,
        metavar="N",
        help="instead of exploring, judge N random runs (spec/checking.md section 8): a"
        " violation is a counterexample as ever; none is 'no violation in N random runs',"
        " never holds",
    )
    chk.add_argument(
        "--depth",
        type=positive,
        metavar="D",
        help="with --simulate: at most D ticks a run (default: the scenario's simulation ticks)",
    )
    chk.add_argument(
        "--seed",
        type=natural,
        metavar="S",
        help="with --simulate: run r has seed S+r-1, as simulate --seed (default: drawn at"
        " random, and printed)",
    )
    chk.add_argument("--quiet", action="store_true", help="do not print counterexample steps")
    chk.add_argument(
        "--verbose",
        action="store_true",
        help="print every property's verdict line (default: those other than holds and no"
        " violation)",
    )
    chk.add_argument(
        "--full",
        action="store_true",
        help="print every robot at every tick of a counterexample (default: what changed)",
    )
    chk.add_argument(
        "--report", action="store_true", help="write an HTML report beside each counterexample"
    )
    chk.add_argument(
        "--graph",
        metavar="FILE",
        help="export the explored state graph of one scenario to FILE, GraphML (.graphml) or"
        " DOT (.dot, .gv): each state with its key, depth and the invariants it breaks, each"
        " transition with its choice and the step properties it breaks; refused above"
        f" {MAX_GRAPH_STATES} states and with --engine spin",
    )
    chk.add_argument("--list-properties", action="store_true", help="print the catalogue")
    chk.add_argument("--list-mutants", action="store_true", help="print the mutants")
    chk.add_argument("--list-variants", action="store_true", help="print the variants")
    spin_cli.add_engine_argument(chk)


def run(args: argparse.Namespace) -> int:
    if args.list_properties:
        _show(render.catalogue(CATALOGUE))
        return 0
    if args.list_mutants:
        _show(render.mutants())
        return 0
    if args.list_variants:
        _show(render.variants())
        return 0
    props = commands.check_properties(args.property, args.mutant, args.variant)
    files = commands.check_files(args.scenario)
    if not args.scenario and not args.json:
        _show(render.standard_set(len(files), commands.left_out()))
    simulated = commands.simulation(
        args.simulate,
        args.depth,
        args.seed,
        {
            "--depth": args.depth,
            "--seed": args.seed,
            "--engine spin": args.engine == "spin",
            "--graph": args.graph,
            "--worst-case": args.worst_case,
            "--max-states": args.max_states,
            "--max-depth": args.max_depth,
            "--max-memory": args.max_memory,
        },
    )
    scenarios = commands.load_scenarios(files, args.mutant, args.variant)
    if args.graph is not None:
        commands.graph_file(args.graph, scenarios, args.engine)
    if args.worst_case:
        commands.worst_case_engine(args.engine)
    out = commands.prepare_out(args.out, scenarios, props, args.worst_case, bool(simulated))
    engine = simulated or spin_cli.engine_for(args)
    bounds = commands.bounds(args.max_states, args.max_depth, args.max_seconds, args.max_memory)
    shown = args.progress or sys.stderr.isatty()
    if args.graph is not None:  # before the check: a graph too big is refused at once
        graph = commands.export_graph(args.graph, scenarios[0][1], props, bounds).graph
        assert graph is not None
        if not args.json:
            print(f"graph: {graph.states} states, {graph.transitions} transitions in {args.graph}")
    reports = []
    for file, scenario in scenarios:
        # Files first: a standard output that fails (a full disk) loses no counterexample.
        watch = functools.partial(_progress, render.title(scenario), bounds) if shown else None
        report = commands.check_scenario(
            engine, file, scenario, props, bounds, out, watch, args.worst_case
        )
        reports.append(report)
        if args.report:
            reports_beside(report)
        if not args.json:
            _show(render.check_text(report, args.quiet, args.full, args.verbose))
    if args.json:
        print(render.check_json(reports, bounds))
    else:
        print("\n".join(render.check_table(reports, props)))
    error = commands.unwritten(reports)
    if error is not None:
        raise error
    return check_exit_code(reports, args.strict)


def _progress(title: str, bounds: Bounds, snap: Snapshot) -> None:
    print(render.progress(title, snap, bounds), file=sys.stderr, flush=True)


def _show(lines: list[str]) -> None:
    for line in lines:
        print(line)
