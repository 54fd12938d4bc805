"""``help-alliance simulate``: one seeded run of a scenario, its timeline, its trace and log."""

from __future__ import annotations

import argparse
import collections
from collections.abc import Iterator
from pathlib import Path

from model_check import commands, counterexample, render
from model_check.cli.arguments import Parser, add_scenario, epilog, natural, positive
from model_check.commands import UsageError
from model_check.counterexample import portable
from model_check.figures import pyplot
from model_check.motivation_plot import MotivationChart, draw
from reference.errors import TooLarge
from reference.formats import event_log
from reference.formats.event_log import COMPLETABLE, dumps, end_line, header, tick_lines
from reference.formats.itf import trace_text, trace_to_itf
from reference.io import Output, size_text
from reference.model import Choice, State, initial
from reference.observe import observe
from reference.scenario_yaml import load_scenario
from reference.simulate import run as simulate
from reference.timeline import timeline


def add_parser(sub: argparse._SubParsersAction[Parser]) -> None:
    sim = sub.add_parser(
        "simulate",
        help="run one scenario, print a timeline, write an ITF trace",
        description="Run a scenario with a seeded environment; print a timeline; "
        "optionally write the trace as ITF JSON.",
        epilog=epilog(
            [
                (0, "the mission completed"),
                (1, "it did not complete within the tick budget"),
                (2, "bad input (a scenario, a flag, an output path)"),
            ],
            "simulate spec/scenarios/three-robots-partial-fault.yaml --variant replace --seed 7",
            "simulate --quiet --out run.itf.json --log run.jsonl --plot run.png",
        ),
    )
    add_scenario(sim)
    sim.add_argument("--seed", type=natural, default=1, help="RNG seed >= 0 (default 1)")
    sim.add_argument("--ticks", type=positive, help="tick budget (default: the scenario's)")
    sim.add_argument("--out", help="write the trace here as ITF JSON (.itf.json)")
    sim.add_argument("--log", help="write the run here as an event log (JSON Lines, .jsonl)")
    sim.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw each robot's motivations over the run, with theta and the activations,"
        " help requests, acceptances and impatience resets, to a PNG (needs matplotlib)",
    )
    sim.add_argument("--quiet", action="store_true", help="print only the outcome")
    sim.add_argument(
        "--variant",
        metavar="NAME",
        help="run a variant of the model (default help, the model; spec/variants.md)",
    )
    sim.add_argument("--list-variants", action="store_true", help="print the variants")


def run(args: argparse.Namespace) -> int:
    if args.list_variants:
        print("\n".join(render.variants()))
        return 0
    commands.known_rules(None, args.variant)
    scenario = commands.with_rules(load_scenario(args.scenario), None, args.variant)
    commands.simulate_outputs(args.scenario, args.out, args.log, args.plot)
    if args.plot is not None:
        pyplot()  # no run without the figure it was asked for
    ticks = args.ticks or scenario.simulation.ticks
    final = initial(scenario)
    chart = MotivationChart(scenario, final) if args.plot is not None else None
    taken = 0
    source = f"help-alliance simulate, seed {args.seed}"
    # Both files are opened before the run, so a target that cannot be written costs no run,
    # and both are written as the run goes, so a run of any length needs no memory per tick;
    # both are finished before either is put in place.
    outputs: list[Output] = []
    try:
        trace_out = log_out = None
        if args.out is not None:
            trace_out = Output(args.out, counterexample.MAX_TRACE_BYTES)
            outputs.append(trace_out)
        if args.log is not None:
            log_out = Output(args.log, event_log.MAX_LOG_BYTES)
            outputs.append(log_out)
            log_out.write(dumps(header(scenario, COMPLETABLE, (), source)))
        rules = f" [{scenario.rules_name}]" if scenario.rules_name else ""
        print(
            f"scenario {scenario.name}{rules} ({scenario.source}), seed {args.seed}, {ticks} ticks"
        )

        def played() -> Iterator[tuple[Choice, State]]:
            nonlocal final, taken
            for tick in simulate(scenario, args.seed, ticks):
                if not args.quiet:
                    print("\n".join(timeline(scenario, final, tick)))
                if log_out is not None:
                    seen = observe(scenario, final, tick.choice, tick.state, tick.sent, True)
                    for line in tick_lines(scenario, tick.tick, seen):
                        log_out.write(line)
                if chart is not None:
                    chart.add(final, tick)
                final, taken = tick.state, tick.tick
                yield tick.choice, tick.state

        if trace_out is None:
            collections.deque(played(), maxlen=0)
        else:
            trace = trace_to_itf(scenario, initial(scenario), played(), source)
            trace["#meta"]["scenario-file"] = portable(args.scenario, args.out)
            for piece in trace_text(trace):
                trace_out.write(piece)
        if log_out is not None:
            log_out.write(end_line(taken))
        for output in outputs:
            output.finish()
        for output in outputs:
            output.place()
    except TooLarge as e:
        log = args.log is not None and e.target == Path(args.log)
        what = "the event log for --log" if log else "the trace for --out"
        reader = "conform" if log else "replay"
        raise UsageError(
            f"--ticks {ticks}: stopped at tick {taken}, {what} would be larger than"
            f" {size_text(e.limit)}, the most {reader} reads: expected fewer ticks"
        ) from None
    finally:
        for output in outputs:
            output.discard()
    if args.log is not None:
        print(f"event log: {args.log} ({taken} ticks)")
    left = [b.name for j, b in enumerate(scenario.boxes) if final.remaining[j]]
    if args.out is not None:
        print(f"trace: {args.out} ({taken + 1} states)")
    if chart is not None:
        draw(chart, args.plot, f"{scenario.name}, seed {args.seed}")
        print(f"plot: {args.plot}")
    if not left:
        print(f"mission complete at tick {taken}")
        return 0
    print(f"mission not complete after {taken} ticks; boxes left: {', '.join(left)}")
    return 1
