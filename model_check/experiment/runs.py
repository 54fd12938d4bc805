"""Mission ``i`` under every condition, as rows of ``runs.csv`` (spec/experiment.md 1, 3, 5.2).

:func:`run_mission` is the one job of the experiment: a module-level function of the seed, the
conditions and the mission's index, so any executor can run it (``model_check.batch``) and
its rows are the same wherever it ran.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from typing import NamedTuple

from model_check import batch
from model_check.experiment.metrics import Metrics, measure
from model_check.experiment.missions import mission
from reference.model import MESSAGE_KINDS
from reference.scenario import Scenario


class Mission(NamedTuple):
    """What a mission was drawn as: the fields its slices and ``runs.csv`` name."""

    number: int
    team: int
    boxes: int
    heavy: int  # boxes heavy for the team at the start (spec/world.md 1.3)
    faults: str  # none, partial or crash
    delay_max: int
    loss_budget: int
    seed: int  # the simulation's

    @property
    def heavy_share(self) -> str:
        """none, some or all of the boxes heavy."""
        return "none" if self.heavy == 0 else "all" if self.heavy == self.boxes else "some"


class Run(NamedTuple):
    mission: Mission
    condition: str
    metrics: Metrics


def describe(index: int, scenario: Scenario, seed: int) -> Mission:
    strongest = sorted((r.strength for r in scenario.robots), reverse=True)
    return Mission(
        number=index,
        team=scenario.n,
        boxes=scenario.m,
        heavy=sum(b.weight > strongest[0] for b in scenario.boxes),
        faults=scenario.faults[0].kind if scenario.faults else "none",
        delay_max=scenario.channel.delay_max,
        loss_budget=scenario.channel.loss_budget,
        seed=seed,
    )


def run_mission(seed: int, conditions: Sequence[str], index: int) -> list[Run]:
    """Mission ``index`` of ``seed`` under each condition, with the same simulation seed."""
    scenario, sim_seed = mission(seed, index)
    described = describe(index, scenario, sim_seed)
    return [
        Run(described, c, measure(dataclasses.replace(scenario, variant=c), sim_seed))
        for c in conditions
    ]


HEADER = (
    "mission",
    "condition",
    "team",
    "boxes",
    "heavy",
    "faults",
    "delay_max",
    "loss_budget",
    "seed",
    "completed",
    "makespan",
    "box_ticks",
    "ticks",
    "fault_tick",
    "help_requests",
    "request_to_accept",
    "accept_to_joint",
    "messages",
    *(f"messages_{kind}" for kind in MESSAGE_KINDS),
    "give_ups",
    "disturbed",
    "idle",
)


def csv_lines(runs: Sequence[Run]) -> list[str]:
    """``runs.csv``: its header, then one line per run, in mission then condition order."""
    lines = [",".join(HEADER)]
    for run in runs:
        m, x = run.mission, run.metrics
        cells = (
            m.number,
            run.condition,
            m.team,
            m.boxes,
            m.heavy,
            m.faults,
            m.delay_max,
            m.loss_budget,
            m.seed,
            int(x.completed),
            x.makespan,
            " ".join("-" if t is None else str(t) for t in x.box_ticks),
            x.ticks,
            x.fault_tick,
            x.help_requests,
            x.request_to_accept,
            x.accept_to_joint,
            sum(x.messages),
            *x.messages,
            x.give_ups,
            x.disturbed,
            x.idle,
        )
        lines.append(",".join("" if c is None else str(c) for c in cells))
    return lines


def experiment(
    seed: int,
    missions: int,
    conditions: Sequence[str],
    jobs: int = 1,
    dask: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[Run]:
    """Missions ``0 .. missions - 1`` of ``seed`` under every condition, in that order,
    wherever they ran (``model_check.batch``); ``progress(done)`` counts missions done."""
    job = functools.partial(run_mission, seed, tuple(conditions))
    done = batch.mapped(job, range(missions), jobs, dask, progress)
    return [run for rows in done for run in rows]
